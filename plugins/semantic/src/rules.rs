//! Editing rules as data: `templates/<name>.rules.json`.
//!
//! A rules file says, for the templates it names, which labels each
//! character touches, by which measure, in which direction and how
//! strongly (format in `docs/semantic-rules.md`, schema in
//! `docs/rules.schema.json`). Reading checks every name against the
//! templates' labels and the known measures, and errors name the file and
//! the field, so a template author's typo is caught before anything moves.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use restyle_sdk::template::Template;
use serde::Deserialize;
use serde_json::Value;

/// The rules format this plugin reads.
pub const RULES_FORMAT: u32 = 1;

/// The bundled car rules, compiled in so `semantic` works where no
/// template folder is installed (a file of the same id on the path wins).
pub const BUILTIN_CAR_RULES: &str = include_str!("../../../templates/car-side.rules.json");

/// The bundled car templates, for checking labels where none is installed.
pub const BUILTIN_TEMPLATES: [&str; 2] = [
    include_str!("../../../templates/car-side.json"),
    include_str!("../../../templates/car-pickup.json"),
];

/// What a rule measures, and so which edit it makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// [`crate::measure::tension`].
    Tension,
    /// [`crate::measure::sharpness`].
    Sharpness,
    /// [`crate::measure::crown`].
    Crown,
    /// [`crate::measure::convexity`].
    Convexity,
    /// [`crate::measure::acceleration`].
    Acceleration,
    /// [`crate::measure::roundness`].
    Roundness,
    /// [`crate::measure::slope`].
    Slope,
    /// [`crate::measure::wedge`].
    Wedge,
    /// [`crate::measure::back_turning`].
    BackTurning,
    /// [`crate::measure::gap_below`] (needs `to`).
    GapBelow,
    /// [`crate::measure::joint_jump`] at the smooth joints among `labels`.
    CurvatureJump,
    /// Rear wheel centre to the body's back end, % of wheelbase.
    RearOverhang,
    /// Front wheel centre to the body's front end, % of wheelbase.
    FrontOverhang,
    /// The roof's height above the ground, % of the car's height.
    RoofHeight,
}

/// Every measure, as written in rules files.
pub const MEASURES: [(&str, Measure); 14] = [
    ("tension", Measure::Tension),
    ("sharpness", Measure::Sharpness),
    ("crown", Measure::Crown),
    ("convexity", Measure::Convexity),
    ("acceleration", Measure::Acceleration),
    ("roundness", Measure::Roundness),
    ("slope", Measure::Slope),
    ("wedge", Measure::Wedge),
    ("back_turning", Measure::BackTurning),
    ("gap_below", Measure::GapBelow),
    ("curvature_jump", Measure::CurvatureJump),
    ("rear_overhang", Measure::RearOverhang),
    ("front_overhang", Measure::FrontOverhang),
    ("roof_height", Measure::RoofHeight),
];

impl Measure {
    /// The name used in rules files and reports.
    pub fn name(self) -> &'static str {
        MEASURES.iter().find(|(_, m)| *m == self).expect("listed").0
    }

    /// The unit its values are in.
    pub fn unit(self) -> &'static str {
        match self {
            Measure::Tension | Measure::Acceleration => "share of turning",
            Measure::Sharpness => "peak ÷ mean curvature",
            Measure::Crown | Measure::Convexity | Measure::GapBelow => "of chord",
            Measure::Roundness => "1 − RMS ÷ radius",
            Measure::Slope | Measure::Wedge | Measure::BackTurning => "°",
            Measure::CurvatureJump => "Δκ × chord",
            Measure::RearOverhang | Measure::FrontOverhang => "% of wheelbase",
            Measure::RoofHeight => "% of car height",
        }
    }

    /// Measured per curve of `labels` (the others: per joint, or once for
    /// the whole car).
    pub fn per_curve(self) -> bool {
        !matches!(
            self,
            Measure::CurvatureJump
                | Measure::RearOverhang
                | Measure::FrontOverhang
                | Measure::RoofHeight
        )
    }

    /// The range a value can take; targets are held inside it.
    pub fn bounds(self) -> (f64, f64) {
        match self {
            Measure::Tension | Measure::Acceleration => (0.0, 1.0),
            Measure::Roundness => (f64::NEG_INFINITY, 1.0),
            Measure::Slope => (0.0, 90.0),
            Measure::Wedge => (-90.0, 90.0),
            Measure::Convexity => (-1.0, f64::INFINITY),
            Measure::Crown
            | Measure::Sharpness
            | Measure::BackTurning
            | Measure::CurvatureJump
            | Measure::GapBelow
            | Measure::RearOverhang
            | Measure::FrontOverhang
            | Measure::RoofHeight => (0.0, f64::INFINITY),
        }
    }
}

/// Which way a rule moves its measure as `amount` grows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Larger.
    Increase,
    /// Smaller.
    Decrease,
}

impl Direction {
    /// +1 or −1.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Increase => 1.0,
            Direction::Decrease => -1.0,
        }
    }
}

/// What convexity is measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outward {
    /// Away from the body's centre.
    Body,
    /// Away from the nearest wheel's centre (wheel arches).
    Wheel,
}

/// One row of a character: a measure moved on some labels.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    /// What the paper's Table 2 says, for reports (`roof line tensed`).
    pub row: String,
    /// The labels it edits (per curve), or whose joints it softens.
    pub labels: Vec<String>,
    /// What it measures.
    pub measure: Measure,
    /// Which way `amount` > 0 moves the measure.
    pub direction: Direction,
    /// The change of the measure at `amount` = 1, in its unit.
    pub strength: f64,
    /// For `gap_below`: the label of the line above.
    pub to: Option<String>,
    /// For `convexity`: what counts as inside.
    pub outward_from: Outward,
    /// No control point moves more than this % of the car's length.
    pub max_move: f64,
}

/// One character: its rules, applied in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Character {
    /// Human name.
    pub label: String,
    /// What it does.
    pub doc: String,
    /// The rows.
    pub rules: Vec<Rule>,
}

/// Which labels play the parts the proportion edits need.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Roles {
    /// The roof line (roof height).
    pub roof: Option<String>,
    /// The belt line: the greenhouse stretches above it.
    pub belt: Option<String>,
    /// The windshield (its slope).
    pub windshield: Option<String>,
    /// The body's ground line: keeps its height unless a rule names it.
    pub ground: Option<String>,
    /// The wheel arches: the overhang edits leave them in place.
    pub wheel_arches: Vec<String>,
    /// The key lines whose angle to the wheelbase line `wheelbase_angle` sets.
    pub key_lines: Vec<String>,
}

/// A rules file, read and checked.
#[derive(Clone, Debug, PartialEq)]
pub struct RulesFile {
    /// Reverse-DNS id; the first file of an id on the path wins.
    pub id: String,
    /// Where it was read from (for reports and errors).
    pub origin: String,
    /// The template ids it applies to.
    pub templates: Vec<String>,
    /// Default `max_move` of its rules (% of the car's length).
    pub max_move: f64,
    /// Label roles.
    pub roles: Roles,
    /// Characters by id, in file order.
    pub characters: Vec<(String, Character)>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(rename = "$schema", default)]
    _schema: Option<String>,
    format: u32,
    id: String,
    templates: Vec<String>,
    #[serde(rename = "doc", default)]
    _doc: Option<String>,
    #[serde(default = "default_max_move")]
    max_move: f64,
    #[serde(default)]
    roles: RawRoles,
    characters: serde_json::Map<String, Value>,
}

fn default_max_move() -> f64 {
    3.0
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawRoles {
    roof: Option<String>,
    belt: Option<String>,
    windshield: Option<String>,
    ground: Option<String>,
    #[serde(default)]
    wheel_arches: Vec<String>,
    #[serde(default)]
    key_lines: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCharacter {
    label: String,
    #[serde(default)]
    doc: String,
    rules: Vec<Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRule {
    row: String,
    #[serde(default)]
    labels: Vec<String>,
    measure: String,
    direction: String,
    strength: f64,
    #[serde(default)]
    to: Option<String>,
    #[serde(default)]
    outward_from: Option<String>,
    #[serde(default)]
    max_move: Option<f64>,
}

/// A serde error with the JSON path it happened under.
fn at(origin: &str, path: &str, e: impl std::fmt::Display) -> String {
    format!("{origin}: field `{path}`: {e}")
}

impl RulesFile {
    /// Parse and check a rules file. `origin` names it in errors; labels
    /// are checked against `templates` (every label a rule names must be a
    /// curve label of each template the file applies to that it finds).
    pub fn from_json(text: &str, origin: &str, templates: &[Template]) -> Result<Self, String> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let raw: RawFile = serde_json::from_str(text)
            .map_err(|e| format!("{origin}: line {}, column {}: {e}", e.line(), e.column()))?;
        if raw.format != RULES_FORMAT {
            return Err(at(
                origin,
                "format",
                format!(
                    "this Restyle reads rules format {RULES_FORMAT}, the file is format {}",
                    raw.format
                ),
            ));
        }
        if raw.templates.is_empty() {
            return Err(at(origin, "templates", "name at least one template id"));
        }
        let mut labels: Vec<String> = Vec::new();
        for (i, id) in raw.templates.iter().enumerate() {
            let t = templates.iter().find(|t| &t.id == id).ok_or_else(|| {
                at(
                    origin,
                    &format!("templates[{i}]"),
                    format!("no template with id `{id}` (see `restyle templates`)"),
                )
            })?;
            for c in &t.curves {
                if !labels.contains(&c.label) {
                    labels.push(c.label.clone());
                }
            }
        }
        let known = |path: &str, l: &str| -> Result<String, String> {
            if labels.iter().any(|k| k == l) {
                Ok(l.to_owned())
            } else {
                Err(at(
                    origin,
                    path,
                    format!(
                        "unknown label `{l}`: the templates {:?} have {}",
                        raw.templates,
                        labels.join(", ")
                    ),
                ))
            }
        };
        let positive = |path: &str, v: f64| -> Result<f64, String> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(at(
                    origin,
                    path,
                    format!("expected a positive number, got {v}"),
                ))
            }
        };
        let max_move = positive("max_move", raw.max_move)?;
        let r = &raw.roles;
        let one = |name: &str, v: &Option<String>| -> Result<Option<String>, String> {
            v.as_deref()
                .map(|l| known(&format!("roles.{name}"), l))
                .transpose()
        };
        let many = |name: &str, v: &[String]| -> Result<Vec<String>, String> {
            v.iter()
                .enumerate()
                .map(|(i, l)| known(&format!("roles.{name}[{i}]"), l))
                .collect()
        };
        let roles = Roles {
            roof: one("roof", &r.roof)?,
            belt: one("belt", &r.belt)?,
            windshield: one("windshield", &r.windshield)?,
            ground: one("ground", &r.ground)?,
            wheel_arches: many("wheel_arches", &r.wheel_arches)?,
            key_lines: many("key_lines", &r.key_lines)?,
        };
        let mut characters = Vec::new();
        for (name, v) in &raw.characters {
            let cpath = format!("characters.{name}");
            if name.is_empty()
                || !name
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
            {
                return Err(at(
                    origin,
                    &cpath,
                    "a character id is lower-case letters, digits and `_`",
                ));
            }
            let rc: RawCharacter =
                serde_json::from_value(v.clone()).map_err(|e| at(origin, &cpath, e))?;
            let mut rules = Vec::new();
            for (i, rv) in rc.rules.iter().enumerate() {
                let rpath = format!("{cpath}.rules[{i}]");
                let rr: RawRule =
                    serde_json::from_value(rv.clone()).map_err(|e| at(origin, &rpath, e))?;
                let measure = MEASURES
                    .iter()
                    .find(|(n, _)| *n == rr.measure)
                    .map(|(_, m)| *m)
                    .ok_or_else(|| {
                        at(
                            origin,
                            &format!("{rpath}.measure"),
                            format!(
                                "unknown measure `{}`: expected one of {}",
                                rr.measure,
                                MEASURES.map(|(n, _)| n).join(", ")
                            ),
                        )
                    })?;
                let direction = match rr.direction.as_str() {
                    "increase" => Direction::Increase,
                    "decrease" => Direction::Decrease,
                    other => {
                        return Err(at(
                            origin,
                            &format!("{rpath}.direction"),
                            format!("expected `increase` or `decrease`, got `{other}`"),
                        ));
                    }
                };
                let labels = rr
                    .labels
                    .iter()
                    .enumerate()
                    .map(|(j, l)| known(&format!("{rpath}.labels[{j}]"), l))
                    .collect::<Result<Vec<_>, _>>()?;
                let needs_labels = measure.per_curve() || measure == Measure::CurvatureJump;
                if needs_labels && labels.is_empty() {
                    return Err(at(
                        origin,
                        &format!("{rpath}.labels"),
                        format!("measure `{}` needs the labels it acts on", rr.measure),
                    ));
                }
                let to = match (measure, &rr.to) {
                    (Measure::GapBelow, Some(l)) => Some(known(&format!("{rpath}.to"), l)?),
                    (Measure::GapBelow, None) => {
                        return Err(at(
                            origin,
                            &format!("{rpath}.to"),
                            "measure `gap_below` needs `to`: the label of the line above",
                        ));
                    }
                    (_, Some(_)) => {
                        return Err(at(
                            origin,
                            &format!("{rpath}.to"),
                            "only measure `gap_below` takes `to`",
                        ));
                    }
                    (_, None) => None,
                };
                let outward_from = match rr.outward_from.as_deref() {
                    None | Some("body") => Outward::Body,
                    Some("wheel") => Outward::Wheel,
                    Some(other) => {
                        return Err(at(
                            origin,
                            &format!("{rpath}.outward_from"),
                            format!("expected `body` or `wheel`, got `{other}`"),
                        ));
                    }
                };
                rules.push(Rule {
                    row: rr.row,
                    labels,
                    measure,
                    direction,
                    strength: positive(&format!("{rpath}.strength"), rr.strength)?,
                    to,
                    outward_from,
                    max_move: match rr.max_move {
                        Some(m) => positive(&format!("{rpath}.max_move"), m)?,
                        None => max_move,
                    },
                });
            }
            if rules.is_empty() {
                return Err(at(
                    origin,
                    &format!("{cpath}.rules"),
                    "a character needs a rule",
                ));
            }
            characters.push((
                name.clone(),
                Character {
                    label: rc.label,
                    doc: rc.doc,
                    rules,
                },
            ));
        }
        Ok(RulesFile {
            id: raw.id,
            origin: origin.to_owned(),
            templates: raw.templates,
            max_move,
            roles,
            characters,
        })
    }

    /// The character with this id.
    pub fn character(&self, id: &str) -> Option<&Character> {
        self.characters
            .iter()
            .find(|(n, _)| n == id)
            .map(|(_, c)| c)
    }
}

/// The templates rules are checked against: those on the template path,
/// then the bundled car templates for ids not found there.
pub fn known_templates() -> Vec<Template> {
    let (mut found, _) = restyle_sdk::paths::read_templates(&restyle_sdk::paths::search_path(
        restyle_sdk::paths::TEMPLATE_PATH_VAR,
        "templates",
    ));
    let mut out: Vec<Template> = Vec::new();
    for (t, _) in found.drain(..) {
        if !out.iter().any(|o| o.id == t.id) {
            out.push(t);
        }
    }
    for json in BUILTIN_TEMPLATES {
        let t = Template::from_json(json, "built-in template").expect("bundled templates read");
        if !out.iter().any(|o| o.id == t.id) {
            out.push(t);
        }
    }
    out
}

/// Read a rules file from disk.
pub fn read(path: &Path, templates: &[Template]) -> Result<RulesFile, String> {
    let meta =
        std::fs::metadata(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    // Rules are a few kilobytes; anything huge is not a rules file.
    if meta.len() > MAX_RULES_BYTES {
        return Err(format!(
            "{}: {} bytes; a rules file may hold at most {MAX_RULES_BYTES}",
            path.display(),
            meta.len()
        ));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    RulesFile::from_json(&text, &path.display().to_string(), templates)
}

/// Largest rules file read.
pub const MAX_RULES_BYTES: u64 = 1 << 20;

/// Every rules file: those on the template path in search order, then the
/// bundled car rules (unless a file of its id came first). Files that do
/// not read are returned as errors, in order.
pub fn discover() -> (Vec<RulesFile>, Vec<String>) {
    discover_in(&restyle_sdk::paths::rules_files(), &known_templates())
}

/// [`discover`] over these files.
pub fn discover_in(files: &[PathBuf], templates: &[Template]) -> (Vec<RulesFile>, Vec<String>) {
    let mut ok: Vec<RulesFile> = Vec::new();
    let mut bad = Vec::new();
    for f in files {
        match read(f, templates) {
            Ok(r) if ok.iter().any(|o| o.id == r.id) => {}
            Ok(r) => ok.push(r),
            Err(e) => bad.push(e),
        }
    }
    let builtin = RulesFile::from_json(BUILTIN_CAR_RULES, "built-in car rules", templates)
        .expect("bundled rules are checked by tests");
    if !ok.iter().any(|o| o.id == builtin.id) {
        ok.push(builtin);
    }
    (ok, bad)
}

/// Every character id the files offer, first appearance first.
pub fn character_ids(files: &[RulesFile]) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    for f in files {
        for (id, c) in &f.characters {
            if !out.iter().any(|(o, _)| o == id) {
                out.push((id.clone(), c.label.clone()));
            }
        }
    }
    out
}

/// The rules file and character to use for a document made with template
/// `template` (if known): the first file that applies to it and defines the
/// character; without a template, the first file that defines it.
pub fn pick<'a>(
    files: &'a [RulesFile],
    character: &str,
    template: Option<&str>,
) -> Result<(&'a RulesFile, &'a Character), String> {
    let defining: Vec<&RulesFile> = files
        .iter()
        .filter(|f| f.character(character).is_some())
        .collect();
    let chosen = match template {
        Some(t) => defining
            .iter()
            .find(|f| f.templates.iter().any(|x| x == t))
            .copied(),
        None => defining.first().copied(),
    };
    match chosen {
        Some(f) => Ok((f, f.character(character).expect("filtered"))),
        None if defining.is_empty() => Err(format!(
            "no rules file defines character `{character}` (characters: {})",
            character_ids(files)
                .into_iter()
                .map(|(i, _)| i)
                .collect::<Vec<_>>()
                .join(", ")
        )),
        None => Err(format!(
            "character `{character}` is defined for templates {} ({}), not for this document's \
             template `{}`",
            defining
                .iter()
                .flat_map(|f| f.templates.iter().cloned())
                .collect::<Vec<_>>()
                .join(", "),
            defining
                .iter()
                .map(|f| f.origin.clone())
                .collect::<Vec<_>>()
                .join(", "),
            template.unwrap_or_default()
        )),
    }
}

/// Rules-independent label roles when no file gives them (a document whose
/// template has no rules file still takes proportion edits).
pub fn default_roles(files: &[RulesFile], template: Option<&str>) -> Roles {
    template
        .and_then(|t| files.iter().find(|f| f.templates.iter().any(|x| x == t)))
        .or_else(|| files.last())
        .map(|f| f.roles.clone())
        .unwrap_or_default()
}

/// Characters indexed by id, for tests and listings.
pub fn by_id(files: &[RulesFile]) -> BTreeMap<String, &Character> {
    let mut out = BTreeMap::new();
    for f in files {
        for (id, c) in &f.characters {
            out.entry(id.clone()).or_insert(c);
        }
    }
    out
}
