//! Labelled curves and the curves file (`--curves`, `--save-curves`).
//!
//! The JSON shape is the interchange format of DESIGN.md. Fields this version
//! does not know are kept in `extra` maps and written back out, so a newer
//! tool's data survives a round trip through an older one.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::geometry::{BezierChain, ChainError};

/// One labelled curve: where it is (`source`) and where the user wants it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Stable identifier, unique within a document.
    pub id: String,
    /// Semantic label from a template (`roof_line`, ...); may be empty.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub label: String,
    /// The curve where it is in the image now.
    pub source: BezierChain,
    /// Where it should go; `None` means unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<BezierChain>,
    /// Pinned: the warp keeps it where it is.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub fixed: bool,
    /// Fields this version does not know, passed on unchanged.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

impl Curve {
    /// A curve with a source shape only.
    pub fn new(id: impl Into<String>, source: BezierChain) -> Self {
        Self {
            id: id.into(),
            label: String::new(),
            source,
            target: None,
            fixed: false,
            extra: Map::new(),
        }
    }

    /// The target shape, or the source when the curve is unchanged.
    pub fn target_or_source(&self) -> &BezierChain {
        self.target.as_ref().unwrap_or(&self.source)
    }

    /// Check both shapes; the error names this curve.
    pub fn validate(&self) -> Result<(), CurveError> {
        self.source
            .validate()
            .map_err(|e| CurveError::new(&self.id, "source", e))?;
        if let Some(t) = &self.target {
            t.validate()
                .map_err(|e| CurveError::new(&self.id, "target", e))?;
        }
        Ok(())
    }
}

/// A curve whose shape is not a valid chain.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("curve \"{id}\", field \"{field}\": {problem}")]
pub struct CurveError {
    /// The curve's id.
    pub id: String,
    /// `source` or `target`.
    pub field: &'static str,
    /// What is wrong.
    pub problem: ChainError,
}

impl CurveError {
    fn new(id: &str, field: &'static str, problem: ChainError) -> Self {
        Self {
            id: id.to_owned(),
            field,
            problem,
        }
    }
}

/// Validate every curve and check ids are unique.
pub fn validate_curves(curves: &[Curve]) -> Result<(), String> {
    let mut seen = std::collections::HashSet::new();
    for c in curves {
        c.validate().map_err(|e| e.to_string())?;
        if !seen.insert(c.id.as_str()) {
            return Err(format!("curve id \"{}\" appears more than once", c.id));
        }
    }
    Ok(())
}

/// How far beyond its image's edges a control point may lie, in image
/// sizes (the larger side): far enough for any edit that drags a line off
/// the picture, near enough that no file can ask the warp for a mesh of
/// astronomical size.
pub const MAX_OUTSIDE: f64 = 16.0;

/// Most curves a document may hold (a detected car has about a dozen).
pub const MAX_CURVES: usize = 5_000;

/// Most Bézier segments over all of a document's curves (source and target).
pub const MAX_SEGMENTS: usize = 50_000;

/// Check curves against what the tools can work on for a `width × height`
/// image: every control point within [`MAX_OUTSIDE`] image sizes of the
/// image, at most [`MAX_CURVES`] curves and [`MAX_SEGMENTS`] segments. The
/// error names the curve, the field, the point and the limit, so a file
/// that would make hours of work is refused in milliseconds.
pub fn check_limits(curves: &[Curve], width: u32, height: u32) -> Result<(), String> {
    if curves.len() > MAX_CURVES {
        return Err(format!(
            "{} curves; at most {MAX_CURVES} are accepted",
            curves.len()
        ));
    }
    let size = width.max(height).max(1) as f64;
    let reach = MAX_OUTSIDE * size;
    let (lo_x, hi_x) = (-reach, width as f64 + reach);
    let (lo_y, hi_y) = (-reach, height as f64 + reach);
    let mut segments = 0;
    for c in curves {
        for (field, chain) in [("source", Some(&c.source)), ("target", c.target.as_ref())] {
            let Some(chain) = chain else { continue };
            segments += chain.segment_count();
            if let Some((i, p)) = chain
                .points()
                .iter()
                .enumerate()
                .find(|(_, p)| !(lo_x..=hi_x).contains(&p.x) || !(lo_y..=hi_y).contains(&p.y))
            {
                return Err(format!(
                    "curve \"{}\", field \"{field}\": control point {i} at [{}, {}] lies too far \
                     outside the {width}×{height} image (at most {MAX_OUTSIDE} × {size} px \
                     beyond its edges)",
                    c.id, p.x, p.y
                ));
            }
        }
    }
    if segments > MAX_SEGMENTS {
        return Err(format!(
            "{segments} Bézier segments over all curves; at most {MAX_SEGMENTS} are accepted"
        ));
    }
    Ok(())
}

/// The curves file: curves, filter reports in `meta`, and unknown fields.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CurvesFile {
    /// The curves.
    #[serde(default)]
    pub curves: Vec<Curve>,
    /// What filters report besides curves (`keypoints`, `wheels`, `folds`...).
    #[serde(default, skip_serializing_if = "Map::is_empty")]
    pub meta: Map<String, Value>,
    /// Top-level fields this version does not know.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

impl CurvesFile {
    /// Parse and validate. Syntax errors carry line and column; shape errors
    /// name the curve and field.
    pub fn from_json(text: &str) -> Result<Self, String> {
        // A UTF-8 byte-order mark (Windows editors write one) is not JSON.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let file: CurvesFile = serde_json::from_str(text).map_err(|e| {
            match curve_before(text, e.line(), e.column()) {
                Some(id) => format!("{e} (in curve \"{id}\")"),
                None => e.to_string(),
            }
        })?;
        validate_curves(&file.curves)?;
        Ok(file)
    }

    /// Pretty JSON, ending in a newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("curves always serialise");
        s.push('\n');
        s
    }
}

/// The id of the curve whose text holds position (line, column), if any:
/// so a syntax error (a `NaN` written by Python's json module, a number too
/// large for a double) names the curve it is in.
fn curve_before(text: &str, line: usize, column: usize) -> Option<String> {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    let end = (start + column).min(text.len());
    let before = text.get(..end)?;
    let key = before.rfind("\"id\"")?;
    let rest = before[key + 4..]
        .trim_start()
        .strip_prefix(':')?
        .trim_start();
    let rest = rest.strip_prefix('"')?;
    Some(rest[..rest.find('"')?].to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = r#"{
      "curves": [
        { "id": "roof", "label": "roof_line",
          "source": [[120.0, 80.5], [300.0, 40.0], [700.0, 38.0], [900.0, 90.0]],
          "target": [[120.0, 80.5], [300.0, 20.0], [700.0, 20.0], [900.0, 90.0]],
          "fixed": false, "stroke_hint": {"w": 3} }
      ],
      "meta": {"template": "org.restyle.car-side"},
      "generator": "future-tool 9.0"
    }"#;

    #[test]
    fn round_trip_keeps_unknown_fields() {
        let f = CurvesFile::from_json(SAMPLE).unwrap();
        assert_eq!(f.curves[0].extra["stroke_hint"]["w"], 3);
        assert_eq!(f.extra["generator"], "future-tool 9.0");
        let again = CurvesFile::from_json(&f.to_json()).unwrap();
        assert_eq!(again, f);
    }

    #[test]
    fn syntax_error_has_line_and_column() {
        let err = CurvesFile::from_json("{\n \"curves\": [ {\"id\": \"a\", ").unwrap_err();
        assert!(err.contains("line 2"), "{err}");
        assert!(err.contains("column"), "{err}");
    }

    #[test]
    fn bad_point_count_names_curve() {
        let err =
            CurvesFile::from_json(r#"{"curves":[{"id":"belt","source":[[0,0],[1,1],[2,2]]}]}"#)
                .unwrap_err();
        assert!(err.contains("\"belt\"") && err.contains("3n + 1"), "{err}");
    }

    #[test]
    fn overflowing_number_and_nan_name_position_and_curve() {
        let err = CurvesFile::from_json(
            r#"{"curves":[{"id":"arch","source":[[0,0],[1e999,1],[2,2],[3,3]]}]}"#,
        )
        .unwrap_err();
        assert!(
            err.contains("line 1 column") && err.contains("curve \"arch\""),
            "{err}"
        );
        // What Python's json.dump writes for float('nan').
        let err = CurvesFile::from_json(
            "{\"curves\": [\n {\"id\": \"a\", \"source\": [[0,0],[1,1],[2,2],[3,3]]},\n {\"id\": \"roof\", \"source\": [[0, NaN]]}]}",
        )
        .unwrap_err();
        assert!(
            err.contains("line 3") && err.contains("curve \"roof\""),
            "{err}"
        );
    }

    #[test]
    fn non_finite_target_names_curve() {
        // JSON has no NaN; plugins can still produce one.
        let mut f = CurvesFile::from_json(
            r#"{"curves":[{"id":"arch","source":[[0,0],[1,1],[2,2],[3,3]]}]}"#,
        )
        .unwrap();
        let mut t = f.curves[0].source.clone();
        t.points_mut()[1].x = f64::NAN;
        f.curves[0].target = Some(t);
        let err = validate_curves(&f.curves).unwrap_err();
        assert!(
            err.contains("\"arch\"") && err.contains("target") && err.contains("not finite"),
            "{err}"
        );
    }

    #[test]
    fn a_byte_order_mark_is_accepted() {
        let f = CurvesFile::from_json(&format!("\u{feff}{SAMPLE}")).unwrap();
        assert_eq!(f.curves[0].id, "roof");
        // Positions in errors still count from the file's first character.
        let err = CurvesFile::from_json("\u{feff}{\n \"curves\": [ {\"id\": \"a\", ").unwrap_err();
        assert!(err.contains("line 2"), "{err}");
    }

    #[test]
    fn limits_refuse_far_points_and_too_many_curves_naming_them() {
        let f = CurvesFile::from_json(SAMPLE).unwrap();
        check_limits(&f.curves, 1000, 500).unwrap();
        let mut far = f.curves.clone();
        far[0].target.as_mut().unwrap().points_mut()[1].y = 1e308;
        let e = check_limits(&far, 1000, 500).unwrap_err();
        assert!(
            e.contains("\"roof\"") && e.contains("target") && e.contains("control point 1"),
            "{e}"
        );
        // 16 image sizes out is still fine; just past it is not.
        far[0].target.as_mut().unwrap().points_mut()[1].y = -16.0 * 1000.0;
        check_limits(&far, 1000, 500).unwrap();
        far[0].target.as_mut().unwrap().points_mut()[1].y = -16.0 * 1000.0 - 1.0;
        assert!(check_limits(&far, 1000, 500).is_err());
        let many: Vec<Curve> = (0..=MAX_CURVES)
            .map(|i| Curve {
                id: format!("c{i}"),
                ..f.curves[0].clone()
            })
            .collect();
        assert!(
            check_limits(&many, 1000, 500)
                .unwrap_err()
                .contains("at most 5000")
        );
    }

    #[test]
    fn duplicate_ids_refused() {
        let c = r#"{"id":"a","source":[[0,0],[1,1],[2,2],[3,3]]}"#;
        let err = CurvesFile::from_json(&format!(r#"{{"curves":[{c},{c}]}}"#)).unwrap_err();
        assert!(err.contains("more than once"), "{err}");
    }
}
