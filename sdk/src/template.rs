//! Product templates: the data a third party writes to teach detection a
//! new product (format in `docs/template-guide.md`, schema in
//! `docs/template.schema.json`).
//!
//! A template names key points and key curves (cubic Béziers) in a
//! normalised frame, and says how that frame anchors to an image: two wheel
//! circles for cars, the object's silhouette box otherwise. Reading checks
//! everything detection relies on, and errors name the file and the field.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::geometry::{BezierChain, Point};

/// The template format this sdk reads.
pub const TEMPLATE_FORMAT: u32 = 1;

/// How the template's frame is placed on an image.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Anchor {
    /// Two wheel circles: key point `front` at (0, 0), `rear` at (1, 0),
    /// y down, unit = wheelbase.
    Wheels {
        /// Key point that is the front wheel's centre.
        front: String,
        /// Key point that is the rear wheel's centre.
        rear: String,
        /// Typical tyre radius in wheelbases.
        radius: f64,
        /// Smallest and largest plausible tyre radius in wheelbases.
        radius_range: [f64; 2],
        /// Whether the body runs on past both wheels (a car's overhangs):
        /// then a wheel pair needs edges beyond each wheel, which keeps
        /// round corners and feet from passing for wheels. A motorcycle's
        /// wheels are its ends: `false`, and then a pair with body edges
        /// beyond both wheels is not its (a car's).
        #[serde(default = "default_true")]
        overhangs: bool,
        /// Largest height difference of the two wheel centres, as a
        /// fraction of their horizontal distance (a smaller front wheel,
        /// a picture a little off level).
        #[serde(default = "default_tilt")]
        tilt: f64,
        /// Frame y (above the wheel centres, so negative) above which the
        /// upper part — a car's glasshouse — may be stretched in height on
        /// its own, 1 to 2.6 times the part below it: a van's tall
        /// windows over a car-like body. A waist lower than the arches'
        /// tops (1.25 tyre radii above the centres) is taken there.
        /// Absent: one stretch for everything above the arches.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        waist: Option<f64>,
    },
    /// The object's silhouette box maps to the unit square, y down.
    Box,
}

/// What detection may assume about one curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraints {
    /// Direction of the edges that may form the curve.
    #[serde(default)]
    pub orientation: Orientation,
    /// How far (frame units) from its registered place the curve may lie.
    #[serde(default = "default_search")]
    pub search: f64,
    /// Trace the curve again between the ends of its found neighbours (the
    /// curves sharing its two key points) when it misses them: a rocker
    /// between its wheel arches, not on the ground shadow below.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub meet_neighbours: bool,
    /// The curve lies at least this far below another one: traced closer
    /// (a bus's tall side windows put their top edge in the belt line's
    /// band), it is traced again lower down.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub below: Option<Below>,
    /// The curve is the top of the product's outline (a roof): an edge
    /// alongside its trace and up to this far (frame units) above it is
    /// taken instead where it backs enough of the trace's length. A van's
    /// or an SUV's side windows end a little under the roof, and their top
    /// edge is often the stronger one (pale paint on a pale sky). On a
    /// plain background the height search also holds these curves to the
    /// silhouette's top.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub topmost: Option<f64>,
}

/// A curve's least distance below another curve of the template
/// ([`Constraints::below`]), in frame units along the frame's y axis,
/// between the mean heights of the two traced curves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Below {
    /// The label of the curve above.
    pub curve: String,
    /// The least distance below it.
    pub gap: f64,
    /// How far past `gap` the second trace looks.
    #[serde(default = "default_reach")]
    pub reach: f64,
}

fn default_reach() -> f64 {
    0.25
}

fn default_true() -> bool {
    true
}

fn default_tilt() -> f64 {
    0.12
}

fn default_search() -> f64 {
    0.06
}

impl Default for Constraints {
    fn default() -> Self {
        Self {
            orientation: Orientation::Any,
            search: default_search(),
            meet_neighbours: false,
            below: None,
            topmost: None,
        }
    }
}

/// Edge direction a curve accepts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Orientation {
    /// Follow the template curve's own tangent.
    #[default]
    Any,
    /// Mostly horizontal in the frame.
    Horizontal,
    /// Mostly vertical in the frame.
    Vertical,
}

/// One key curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TemplateCurve {
    /// Semantic label (`roof_line`); also the detected curve's id.
    pub label: String,
    /// Key point it starts at.
    pub from: String,
    /// Key point it ends at.
    pub to: String,
    /// Cubic Bézier chain in the frame: 3n + 1 points.
    pub points: Vec<[f64; 2]>,
    /// What detection may assume.
    #[serde(default)]
    pub constraints: Constraints,
    /// A curve detection does not look for (yet): it names a label that
    /// editing rules and hand-made curves files may use (light contours).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub optional: bool,
}

impl TemplateCurve {
    /// The curve as a chain.
    pub fn chain(&self) -> BezierChain {
        BezierChain::new(self.points.iter().map(|p| Point::new(p[0], p[1])).collect())
            .expect("validated when read")
    }
}

/// A product template.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Template {
    /// Template format version (1).
    pub format: u32,
    /// Reverse-DNS id (`org.restyle.car-side`).
    pub id: String,
    /// The template's own version.
    pub version: String,
    /// Product kind (`car`, `gas cylinder`).
    pub kind: String,
    /// Human name.
    #[serde(default)]
    pub label: String,
    /// Notes for people.
    #[serde(default)]
    pub doc: String,
    /// How the frame anchors to an image.
    pub anchor: Anchor,
    /// Named points in the frame.
    pub keypoints: BTreeMap<String, [f64; 2]>,
    /// Key curves between key points.
    pub curves: Vec<TemplateCurve>,
}

impl Template {
    /// Parse and check a template; `origin` names the file in errors.
    pub fn from_json(text: &str, origin: &str) -> Result<Self, String> {
        let t: Template = serde_json::from_str(text)
            .map_err(|e| format!("{origin}: line {}, column {}: {e}", e.line(), e.column()))?;
        t.check().map_err(|e| format!("{origin}: {e}"))?;
        Ok(t)
    }

    /// Read a template file.
    pub fn from_path(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// A key point.
    pub fn keypoint(&self, name: &str) -> Option<Point> {
        self.keypoints.get(name).map(|p| Point::new(p[0], p[1]))
    }

    fn check(&self) -> Result<(), String> {
        if self.format != TEMPLATE_FORMAT {
            return Err(format!(
                "field `format`: this Restyle reads template format {TEMPLATE_FORMAT}, the file is format {}",
                self.format
            ));
        }
        let id_ok = self.id.split('.').count() >= 2
            && self.id.split('.').all(|p| {
                !p.is_empty()
                    && p.chars()
                        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
            });
        if !id_ok {
            return Err(format!(
                "field `id`: expected a reverse-DNS id such as `com.acme.bottle` (lower-case \
                 letters, digits, `-`, dot-separated), got `{}`",
                self.id
            ));
        }
        for (name, p) in &self.keypoints {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(format!(
                    "field `keypoints.{name}`: coordinates must be finite"
                ));
            }
        }
        if let Anchor::Wheels {
            front,
            rear,
            radius,
            radius_range,
            tilt,
            waist,
            ..
        } = &self.anchor
        {
            if !(tilt.is_finite() && (0.0..=0.5).contains(tilt)) {
                return Err(format!(
                    "field `anchor.tilt`: expected a number from 0 to 0.5, got {tilt}"
                ));
            }
            if let Some(w) = waist
                && !(w.is_finite() && (-2.0..0.0).contains(w))
            {
                return Err(format!(
                    "field `anchor.waist`: expected a frame y above the wheel centres, from -2 to 0 (exclusive), got {w}"
                ));
            }
            for (field, k) in [("front", front), ("rear", rear)] {
                if !self.keypoints.contains_key(k) {
                    return Err(format!(
                        "field `anchor.{field}`: key point `{k}` is not in `keypoints`"
                    ));
                }
            }
            if !(radius_range[0] > 0.0 && radius_range[0] <= *radius && *radius <= radius_range[1])
            {
                return Err(format!(
                    "field `anchor.radius_range`: expected 0 < min ≤ radius ({radius}) ≤ max, got {radius_range:?}"
                ));
            }
        }
        if self.curves.is_empty() {
            return Err("field `curves`: a template needs at least one curve".into());
        }
        let mut labels = std::collections::HashSet::new();
        for (i, c) in self.curves.iter().enumerate() {
            let at = format!("field `curves[{i}]` (`{}`)", c.label);
            if c.label.is_empty() || !labels.insert(c.label.as_str()) {
                return Err(format!("{at}: labels must be non-empty and unique"));
            }
            let n = c.points.len();
            if n < 4 || (n - 1) % 3 != 0 {
                return Err(format!(
                    "{at}.points: a cubic Bézier chain has 3n + 1 points (4, 7, 10, ...), got {n}"
                ));
            }
            if !c.points.iter().flatten().all(|v| v.is_finite()) {
                return Err(format!("{at}.points: coordinates must be finite"));
            }
            for (field, k, p) in [
                ("from", &c.from, c.points[0]),
                ("to", &c.to, c.points[n - 1]),
            ] {
                let Some(kp) = self.keypoints.get(k) else {
                    return Err(format!(
                        "{at}.{field}: key point `{k}` is not in `keypoints`"
                    ));
                };
                if (kp[0] - p[0]).hypot(kp[1] - p[1]) > 1e-6 {
                    return Err(format!(
                        "{at}.{field}: the curve must {} at key point `{k}` {kp:?}, its point is {p:?}",
                        if field == "from" { "start" } else { "end" }
                    ));
                }
            }
            if !(c.constraints.search > 0.0 && c.constraints.search.is_finite()) {
                return Err(format!(
                    "{at}.constraints.search: expected a positive number"
                ));
            }
            if let Some(b) = &c.constraints.below {
                if b.curve == c.label || !self.curves.iter().any(|o| o.label == b.curve) {
                    return Err(format!(
                        "{at}.constraints.below.curve: expected the label of another curve of this template, got `{}`",
                        b.curve
                    ));
                }
                for (field, v) in [("gap", b.gap), ("reach", b.reach)] {
                    if !(v > 0.0 && v.is_finite()) {
                        return Err(format!(
                            "{at}.constraints.below.{field}: expected a positive number, got {v}"
                        ));
                    }
                }
            }
            if let Some(v) = c.constraints.topmost
                && !(v > 0.0 && v.is_finite())
            {
                return Err(format!(
                    "{at}.constraints.topmost: expected a positive number (frame units), got {v}"
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINI: &str = r#"{
      "format": 1, "id": "com.acme.box", "version": "1", "kind": "box",
      "anchor": {"type": "box"},
      "keypoints": {"a": [0, 0], "b": [1, 0]},
      "curves": [{"label": "top", "from": "a", "to": "b",
                  "points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]]}]
    }"#;

    #[test]
    fn round_trip() {
        let t = Template::from_json(MINI, "mini.json").unwrap();
        let again = Template::from_json(&serde_json::to_string(&t).unwrap(), "again").unwrap();
        assert_eq!(t, again);
        assert_eq!(t.curves[0].constraints, Constraints::default());
    }

    #[test]
    fn errors_name_file_and_field() {
        let missing = MINI.replace(r#""kind": "box","#, "");
        let e = Template::from_json(&missing, "acme/box.json").unwrap_err();
        assert!(e.contains("acme/box.json") && e.contains("kind"), "{e}");

        let count = MINI.replace("[0.6, 0], ", "");
        let e = Template::from_json(&count, "acme/box.json").unwrap_err();
        assert!(
            e.contains("acme/box.json") && e.contains("curves[0]") && e.contains("3n + 1"),
            "{e}"
        );

        let key = MINI.replace(r#""to": "b""#, r#""to": "c""#);
        let e = Template::from_json(&key, "t.json").unwrap_err();
        assert!(e.contains("curves[0]") && e.contains("`c`"), "{e}");

        let id = MINI.replace("com.acme.box", "Box");
        let e = Template::from_json(&id, "t.json").unwrap_err();
        assert!(e.contains("field `id`"), "{e}");

        let below = |b: &str| {
            MINI.replace(
                r#""points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]]}"#,
                &format!(
                    r#""points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]], "constraints": {{"below": {b}}}}}"#
                ),
            )
        };
        let e =
            Template::from_json(&below(r#"{"curve": "top", "gap": 0.1}"#), "t.json").unwrap_err();
        assert!(
            e.contains("constraints.below.curve") && e.contains("`top`"),
            "{e}"
        );
        let e =
            Template::from_json(&below(r#"{"curve": "roof", "gap": 0.1}"#), "t.json").unwrap_err();
        assert!(e.contains("constraints.below.curve"), "{e}");
    }

    /// `below` names another curve and a positive gap; `reach` defaults.
    #[test]
    fn a_curve_below_another_reads_with_its_gap() {
        let two = MINI.replace(
            r#""points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]]}"#,
            r#""points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]]},
               {"label": "low", "from": "a", "to": "b", "points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]],
                "constraints": {"below": {"curve": "top", "gap": GAP}}}"#,
        );
        let t = Template::from_json(&two.replace("GAP", "0.08"), "t.json").unwrap();
        let b = t.curves[1].constraints.below.as_ref().unwrap();
        assert_eq!((b.curve.as_str(), b.gap, b.reach), ("top", 0.08, 0.25));
        let e = Template::from_json(&two.replace("GAP", "0"), "t.json").unwrap_err();
        assert!(e.contains("curves[1]") && e.contains("below.gap"), "{e}");
    }

    /// `topmost` is a positive reach; anything else names the field.
    #[test]
    fn a_topmost_curve_reads_with_its_reach() {
        let top = |v: &str| {
            MINI.replace(
                r#""points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]]}"#,
                &format!(
                    r#""points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]], "constraints": {{"topmost": {v}}}}}"#
                ),
            )
        };
        let t = Template::from_json(&top("0.05"), "t.json").unwrap();
        assert_eq!(t.curves[0].constraints.topmost, Some(0.05));
        for bad in ["0", "-0.1"] {
            let e = Template::from_json(&top(bad), "t.json").unwrap_err();
            assert!(
                e.contains("curves[0]") && e.contains("constraints.topmost"),
                "{e}"
            );
        }
    }

    #[test]
    fn bundled_templates_read() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../templates");
        let mut n = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_str().unwrap();
            if name.ends_with(".json") && !name.ends_with(crate::paths::RULES_SUFFIX) {
                Template::from_path(&p).unwrap();
                n += 1;
            }
        }
        assert!(n >= 2);
    }

    /// [`MINI`] with a wheel anchor, `extra` fields appended to it.
    fn wheels(extra: &str) -> String {
        MINI.replace(
            r#""anchor": {"type": "box"}"#,
            &format!(
                r#""anchor": {{"type": "wheels", "front": "a", "rear": "b", "radius": 0.1, "radius_range": [0.05, 0.2]{extra}}}"#
            ),
        )
    }

    #[test]
    fn a_wheel_anchor_defaults_to_overhangs_and_a_small_tilt() {
        let t = Template::from_json(&wheels(""), "car.json").unwrap();
        let Anchor::Wheels {
            overhangs, tilt, ..
        } = t.anchor
        else {
            panic!("{:?}", t.anchor)
        };
        assert!(overhangs);
        assert_eq!(tilt, 0.12);
        let bike = Template::from_json(&wheels(r#", "overhangs": false, "tilt": 0.2"#), "b.json");
        let Anchor::Wheels {
            overhangs, tilt, ..
        } = bike.unwrap().anchor
        else {
            panic!()
        };
        assert!(!overhangs);
        assert_eq!(tilt, 0.2);
        let e = Template::from_json(&wheels(r#", "tilt": 3"#), "steep.json").unwrap_err();
        assert!(e.contains("steep.json") && e.contains("anchor.tilt"), "{e}");
    }

    #[test]
    fn a_waist_is_optional_and_lies_above_the_wheels() {
        let waist = |t: &Template| match t.anchor {
            Anchor::Wheels { waist, .. } => waist,
            Anchor::Box => panic!("a wheel anchor"),
        };
        assert_eq!(
            waist(&Template::from_json(&wheels(""), "a.json").unwrap()),
            None
        );
        let van = Template::from_json(&wheels(r#", "waist": -0.3"#), "van.json").unwrap();
        assert_eq!(waist(&van), Some(-0.3));
        for bad in ["0.1", "0", "-5"] {
            let e = Template::from_json(&wheels(&format!(r#", "waist": {bad}"#)), "low.json")
                .unwrap_err();
            assert!(e.contains("low.json") && e.contains("anchor.waist"), "{e}");
        }
    }
}

#[cfg(test)]
mod schema {
    use super::*;

    /// The JSON Schema in docs/ and this reader require the same fields.
    #[test]
    fn schema_required_fields_match_the_reader() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/template.schema.json");
        let schema: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let mut required: Vec<&str> = schema["required"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        required.sort();
        let minimal = serde_json::json!({
            "format": 1, "id": "com.acme.x", "version": "1", "kind": "x",
            "anchor": {"type": "box"}, "keypoints": {"a": [0, 0], "b": [1, 0]},
            "curves": [{"label": "l", "from": "a", "to": "b", "points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]]}]
        });
        let mut needed = Vec::new();
        for key in minimal.as_object().unwrap().keys() {
            let mut v = minimal.clone();
            v.as_object_mut().unwrap().remove(key);
            if Template::from_json(&v.to_string(), "t").is_err() {
                needed.push(key.as_str());
            }
        }
        needed.sort();
        assert_eq!(required, needed);
        let curve_required: Vec<&str> = schema["properties"]["curves"]["items"]["required"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        assert_eq!(curve_required, ["label", "from", "to", "points"]);
    }
}

#[cfg(test)]
mod guide {
    use super::*;

    /// The example in docs/template-guide.md is a template that reads.
    #[test]
    fn guide_example_reads() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/template-guide.md");
        let text = std::fs::read_to_string(path).unwrap();
        let start = text.find("```json\n").expect("a json block") + 8;
        let end = start + text[start..].find("```").unwrap();
        let t = Template::from_json(&text[start..end], "template-guide.md").unwrap();
        assert_eq!(t.id, "com.acme.bottle");
    }
}
