//! Filter descriptors: a filter described as data.
//!
//! One descriptor drives everything a user sees of a filter: the CLI's
//! `key=value` parsing and validation, `restyle plugins --json`, the
//! generated `--help`, and later the GUI's panels and presets. It crosses the
//! ABI as JSON, so a newer plugin can add fields an older host ignores.
//!
//! Ids (filter and parameter keys, choice ids) are stable forever; labels
//! and docs may change.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// What a filter is and which parameters it takes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilterDescriptor {
    /// Stable id (`overlay`, `acme.bottle`): never renamed.
    pub id: String,
    /// Short human name.
    pub label: String,
    /// What it does, for `--help` and tooltips.
    #[serde(default)]
    pub doc: String,
    /// Parameters, in display order.
    #[serde(default)]
    pub params: Vec<ParamSpec>,
    /// Extra inputs besides the main document (a second image and its
    /// curves), in display order. Absent in older plugins' JSON: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inputs: Vec<InputSpec>,
}

/// An extra input a filter takes, as OpenFX declares input clips: the host
/// reads the file (with the main input's limits and checks) and hands it to
/// the filter in `doc.aux` under this id; plugins never open files.
///
/// On the command line it is given as `ID=PATH` and its curves as
/// `ID_curves=PATH`; in a pipeline step by the same keys, relative to the
/// pipeline file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputSpec {
    /// Stable id (`sketch`): the CLI and pipeline key, and the name in
    /// `doc.aux`. Never renamed.
    pub id: String,
    /// Human name.
    pub label: String,
    /// What it is for.
    #[serde(default)]
    pub doc: String,
    /// A run without it is refused before any work.
    #[serde(default)]
    pub required: bool,
    /// Whether the filter wants curves with the image (`ID_curves=FILE`).
    #[serde(default)]
    pub curves: Requirement,
}

/// Whether something may, must or must not be given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Requirement {
    /// Not taken: giving it is an error.
    #[default]
    None,
    /// Taken when given.
    Optional,
    /// Must be given.
    Required,
}

impl InputSpec {
    /// A required image input without curves.
    pub fn new(id: impl Into<String>, label: impl Into<String>) -> Self {
        Self {
            id: id.into(),
            label: label.into(),
            doc: String::new(),
            required: true,
            curves: Requirement::None,
        }
    }

    /// Set the doc text.
    pub fn doc(mut self, doc: impl Into<String>) -> Self {
        self.doc = doc.into();
        self
    }

    /// Make the input optional.
    pub fn optional(mut self) -> Self {
        self.required = false;
        self
    }

    /// Say whether curves come with the image.
    pub fn curves(mut self, r: Requirement) -> Self {
        self.curves = r;
        self
    }

    /// The key its curves file is given by: `ID_curves`.
    pub fn curves_key(&self) -> String {
        format!("{}{CURVES_SUFFIX}", self.id)
    }
}

/// What an input's curves key ends with (`sketch_curves`).
pub const CURVES_SUFFIX: &str = "_curves";

impl FilterDescriptor {
    /// A descriptor with no parameters yet.
    pub fn new(id: impl Into<String>, label: impl Into<String>, doc: impl Into<String>) -> Self {
        Self {
            id: id.into(),
            label: label.into(),
            doc: doc.into(),
            params: Vec::new(),
            inputs: Vec::new(),
        }
    }

    /// Add a parameter (builder style).
    pub fn param(mut self, p: ParamSpec) -> Self {
        self.params.push(p);
        self
    }

    /// Add an extra input (builder style).
    pub fn input(mut self, i: InputSpec) -> Self {
        self.inputs.push(i);
        self
    }

    /// The input this key names: its id (`sketch`, the image) or its
    /// curves key (`sketch_curves`). The bool is true for the curves.
    pub fn find_input(&self, key: &str) -> Option<(&InputSpec, bool)> {
        self.inputs.iter().find_map(|i| {
            if i.id == key {
                Some((i, false))
            } else if i.curves != Requirement::None && i.curves_key() == key {
                Some((i, true))
            } else {
                None
            }
        })
    }

    /// The parameter with this key.
    pub fn find(&self, key: &str) -> Option<&ParamSpec> {
        self.params.iter().find(|p| p.key == key)
    }

    /// Whether the declared inputs can be told apart from the parameters:
    /// ids non-empty (letters, digits, `_`, `.`, `-`), unique, and no input
    /// key (`ID`, `ID_curves`) equal to a parameter key or to the pipeline
    /// step's own `filter` and `enabled`.
    pub fn check_inputs(&self) -> Result<(), String> {
        let mut keys: Vec<String> = Vec::new();
        for i in &self.inputs {
            let ok = !i.id.is_empty()
                && i.id
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c));
            if !ok {
                return Err(format!(
                    "filter \"{}\": input id \"{}\" must be letters, digits, _ . or -",
                    self.id, i.id
                ));
            }
            let mut own = vec![i.id.clone()];
            if i.curves != Requirement::None {
                own.push(i.curves_key());
            }
            for k in own {
                if keys.contains(&k) || self.find(&k).is_some() || k == "filter" || k == "enabled" {
                    return Err(format!(
                        "filter \"{}\": input key \"{k}\" is also a parameter, another \
                         input or a pipeline key",
                        self.id
                    ));
                }
                keys.push(k);
            }
        }
        Ok(())
    }

    /// One line per parameter: `key (type range, default ...)`.
    pub fn valid_keys(&self) -> String {
        if self.params.is_empty() {
            return format!("filter \"{}\" takes no parameters", self.id);
        }
        let lines: Vec<String> = self
            .params
            .iter()
            .map(|p| format!("  {}", p.summary()))
            .collect();
        format!("valid parameters of \"{}\":\n{}", self.id, lines.join("\n"))
    }

    /// Check given values and fill in defaults for the rest.
    ///
    /// Each given value is either text from the command line or a typed
    /// JSON value (from a pipeline file or the GUI).
    pub fn resolve<'a>(
        &self,
        given: impl IntoIterator<Item = (&'a str, GivenValue<'a>)>,
    ) -> Result<Params, ParamError> {
        let mut out = Map::new();
        for (key, value) in given {
            let spec = self.find(key).ok_or_else(|| ParamError {
                key: key.to_owned(),
                problem: format!("unknown parameter \"{key}\""),
                valid: self.valid_keys(),
            })?;
            let v = match value {
                GivenValue::Text(t) => spec.kind.parse_text(t),
                GivenValue::Json(v) => spec.kind.check(v),
            }
            .map_err(|problem| ParamError {
                key: key.to_owned(),
                problem: format!("parameter \"{key}\": {problem}"),
                valid: self.valid_keys(),
            })?;
            out.insert(key.to_owned(), v);
        }
        for p in &self.params {
            if !out.contains_key(&p.key) {
                out.insert(p.key.clone(), p.kind.default_value());
            }
        }
        Ok(Params(out))
    }
}

/// A parameter value as given, before validation.
#[derive(Clone, Copy, Debug)]
pub enum GivenValue<'a> {
    /// Text, as typed after `key=` on the command line.
    Text(&'a str),
    /// A typed value (pipeline files, presets, the GUI).
    Json(&'a Value),
}

/// A parameter that could not be accepted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{problem}\n{valid}")]
pub struct ParamError {
    /// The key at fault.
    pub key: String,
    /// What was wrong and what was expected.
    pub problem: String,
    /// The list of valid keys and their ranges.
    pub valid: String,
}

/// One parameter of a filter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamSpec {
    /// Stable key used in `key=value` and pipeline files.
    pub key: String,
    /// Human name.
    pub label: String,
    /// What it does.
    #[serde(default)]
    pub doc: String,
    /// Type, default and ranges.
    #[serde(flatten)]
    pub kind: ParamKind,
}

/// Type, default and ranges of a parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ParamKind {
    /// A real number.
    Float {
        /// Default value.
        default: f64,
        /// Hard range: values outside are refused.
        min: f64,
        /// Hard range upper end.
        max: f64,
        /// Range a slider shows (within the hard range).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        ui_range: Option<[f64; 2]>,
        /// Unit (`px`, `%`, ...), may be empty.
        #[serde(default, skip_serializing_if = "String::is_empty")]
        unit: String,
    },
    /// An integer.
    Int {
        /// Default value.
        default: i64,
        /// Hard range lower end.
        min: i64,
        /// Hard range upper end.
        max: i64,
        /// Range a slider shows.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        ui_range: Option<[i64; 2]>,
        /// Unit, may be empty.
        #[serde(default, skip_serializing_if = "String::is_empty")]
        unit: String,
    },
    /// On or off.
    Bool {
        /// Default value.
        default: bool,
    },
    /// One of a fixed list. Choice ids and their order are stable.
    Choice {
        /// Default choice id.
        default: String,
        /// The choices.
        choices: Vec<Choice>,
    },
    /// A curve label (`roof_line`); empty means all curves.
    CurveLabel {
        /// Default label.
        #[serde(default)]
        default: String,
    },
    /// A file path.
    File {
        /// Default path, may be empty.
        #[serde(default)]
        default: String,
    },
    /// Free text.
    Text {
        /// Default text.
        #[serde(default)]
        default: String,
    },
    /// A kind this host does not know (from a newer sdk): taken as text.
    #[serde(other)]
    Unknown,
}

/// One entry of a choice parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Choice {
    /// Stable id.
    pub id: String,
    /// Human name.
    pub label: String,
}

impl ParamSpec {
    fn with(key: &str, label: &str, kind: ParamKind) -> Self {
        Self {
            key: key.to_owned(),
            label: label.to_owned(),
            doc: String::new(),
            kind,
        }
    }

    /// A float parameter with hard range `min..=max`.
    pub fn float(key: &str, label: &str, default: f64, min: f64, max: f64) -> Self {
        Self::with(
            key,
            label,
            ParamKind::Float {
                default,
                min,
                max,
                ui_range: None,
                unit: String::new(),
            },
        )
    }

    /// An integer parameter with hard range `min..=max`.
    pub fn int(key: &str, label: &str, default: i64, min: i64, max: i64) -> Self {
        Self::with(
            key,
            label,
            ParamKind::Int {
                default,
                min,
                max,
                ui_range: None,
                unit: String::new(),
            },
        )
    }

    /// A boolean parameter.
    pub fn bool(key: &str, label: &str, default: bool) -> Self {
        Self::with(key, label, ParamKind::Bool { default })
    }

    /// A choice among `(id, label)` pairs; `default` is an id.
    pub fn choice(key: &str, label: &str, default: &str, choices: &[(&str, &str)]) -> Self {
        let choices = choices
            .iter()
            .map(|(id, label)| Choice {
                id: (*id).to_owned(),
                label: (*label).to_owned(),
            })
            .collect();
        Self::with(
            key,
            label,
            ParamKind::Choice {
                default: default.to_owned(),
                choices,
            },
        )
    }

    /// A curve-label parameter (empty default: all curves).
    pub fn curve_label(key: &str, label: &str) -> Self {
        Self::with(
            key,
            label,
            ParamKind::CurveLabel {
                default: String::new(),
            },
        )
    }

    /// A file-path parameter.
    pub fn file(key: &str, label: &str) -> Self {
        Self::with(
            key,
            label,
            ParamKind::File {
                default: String::new(),
            },
        )
    }

    /// A free-text parameter.
    pub fn text(key: &str, label: &str, default: &str) -> Self {
        Self::with(
            key,
            label,
            ParamKind::Text {
                default: default.to_owned(),
            },
        )
    }

    /// Set the doc line.
    pub fn doc(mut self, doc: &str) -> Self {
        self.doc = doc.to_owned();
        self
    }

    /// Set the unit of a numeric parameter.
    pub fn unit(mut self, u: &str) -> Self {
        if let ParamKind::Float { unit, .. } | ParamKind::Int { unit, .. } = &mut self.kind {
            *unit = u.to_owned();
        }
        self
    }

    /// Set the slider range of a float parameter.
    pub fn ui_range(mut self, lo: f64, hi: f64) -> Self {
        match &mut self.kind {
            ParamKind::Float { ui_range, .. } => *ui_range = Some([lo, hi]),
            ParamKind::Int { ui_range, .. } => *ui_range = Some([lo as i64, hi as i64]),
            _ => {}
        }
        self
    }

    /// `key (type, range, default)`, for help and error messages.
    pub fn summary(&self) -> String {
        let what = match &self.kind {
            ParamKind::Float {
                default,
                min,
                max,
                unit,
                ..
            } => format!(
                "float {min} to {max}{}, default {default}",
                unit_suffix(unit)
            ),
            ParamKind::Int {
                default,
                min,
                max,
                unit,
                ..
            } => format!(
                "integer {min} to {max}{}, default {default}",
                unit_suffix(unit)
            ),
            ParamKind::Bool { default } => format!("true or false, default {default}"),
            ParamKind::Choice { default, choices } => {
                let ids: Vec<&str> = choices.iter().map(|c| c.id.as_str()).collect();
                format!("one of {}, default {default}", ids.join(" | "))
            }
            ParamKind::CurveLabel { default } => {
                format!("curve label, default {}", or_all(default))
            }
            ParamKind::File { default } => format!("file path, default {}", or_none(default)),
            ParamKind::Text { default } => format!("text, default {}", or_none(default)),
            ParamKind::Unknown => "value of a newer kind, given as text".to_owned(),
        };
        format!("{} ({what})", self.key)
    }
}

fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

fn or_all(s: &str) -> &str {
    if s.is_empty() { "all curves" } else { s }
}

fn or_none(s: &str) -> String {
    if s.is_empty() {
        "none".to_owned()
    } else {
        format!("\"{s}\"")
    }
}

impl ParamKind {
    /// The default, as a typed value.
    pub fn default_value(&self) -> Value {
        match self {
            ParamKind::Float { default, .. } => Value::from(*default),
            ParamKind::Int { default, .. } => Value::from(*default),
            ParamKind::Bool { default } => Value::from(*default),
            ParamKind::Choice { default, .. }
            | ParamKind::CurveLabel { default }
            | ParamKind::File { default }
            | ParamKind::Text { default } => Value::from(default.as_str()),
            ParamKind::Unknown => Value::Null,
        }
    }

    /// Parse command-line text into a checked value.
    pub fn parse_text(&self, text: &str) -> Result<Value, String> {
        let t = text.trim();
        let v = match self {
            ParamKind::Float { .. } => {
                let f: f64 = t
                    .parse()
                    .map_err(|_| format!("expected a number, found \"{text}\""))?;
                Value::from(f)
            }
            ParamKind::Int { .. } => {
                let i: i64 = t
                    .parse()
                    .map_err(|_| format!("expected an integer, found \"{text}\""))?;
                Value::from(i)
            }
            ParamKind::Bool { .. } => match t.to_ascii_lowercase().as_str() {
                "true" | "yes" | "on" | "1" => Value::from(true),
                "false" | "no" | "off" | "0" => Value::from(false),
                _ => return Err(format!("expected true or false, found \"{text}\"")),
            },
            _ => Value::from(text),
        };
        self.check(&v)
    }

    /// Check a typed value (ints are accepted for floats).
    pub fn check(&self, v: &Value) -> Result<Value, String> {
        match self {
            ParamKind::Float { min, max, unit, .. } => {
                let f = v
                    .as_f64()
                    .ok_or_else(|| format!("expected a number, found {v}"))?;
                if !f.is_finite() || f < *min || f > *max {
                    return Err(format!(
                        "{f} is out of range: expected {min} to {max}{}",
                        unit_suffix(unit)
                    ));
                }
                Ok(Value::from(f))
            }
            ParamKind::Int { min, max, unit, .. } => {
                let i = v
                    .as_i64()
                    .or_else(|| v.as_f64().filter(|f| f.fract() == 0.0).map(|f| f as i64))
                    .ok_or_else(|| format!("expected an integer, found {v}"))?;
                if i < *min || i > *max {
                    return Err(format!(
                        "{i} is out of range: expected {min} to {max}{}",
                        unit_suffix(unit)
                    ));
                }
                Ok(Value::from(i))
            }
            ParamKind::Bool { .. } => v
                .as_bool()
                .map(Value::from)
                .ok_or_else(|| format!("expected true or false, found {v}")),
            ParamKind::Choice { choices, .. } => {
                let s = v
                    .as_str()
                    .ok_or_else(|| format!("expected a choice id, found {v}"))?;
                if choices.iter().any(|c| c.id == s) {
                    Ok(Value::from(s))
                } else {
                    let ids: Vec<&str> = choices.iter().map(|c| c.id.as_str()).collect();
                    Err(format!(
                        "\"{s}\" is not a choice: expected one of {}",
                        ids.join(" | ")
                    ))
                }
            }
            ParamKind::CurveLabel { .. } | ParamKind::File { .. } | ParamKind::Text { .. } => v
                .as_str()
                .map(Value::from)
                .ok_or_else(|| format!("expected text, found {v}")),
            ParamKind::Unknown => Ok(v.clone()),
        }
    }
}

/// Resolved parameter values: every key of the descriptor, checked.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Params(pub Map<String, Value>);

impl Params {
    /// A float (or integer) value; `None` if absent or of another type.
    pub fn f64(&self, key: &str) -> Option<f64> {
        self.0.get(key).and_then(Value::as_f64)
    }

    /// An integer value.
    pub fn i64(&self, key: &str) -> Option<i64> {
        self.0.get(key).and_then(Value::as_i64)
    }

    /// A boolean value.
    pub fn bool(&self, key: &str) -> Option<bool> {
        self.0.get(key).and_then(Value::as_bool)
    }

    /// A text, choice, label or path value.
    pub fn str(&self, key: &str) -> Option<&str> {
        self.0.get(key).and_then(Value::as_str)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_are_optional_in_json_and_clashes_are_refused() {
        // A descriptor from a plugin built before inputs existed.
        let old: FilterDescriptor =
            serde_json::from_str(r#"{"id":"old","label":"Old","params":[]}"#).unwrap();
        assert!(old.inputs.is_empty() && old.check_inputs().is_ok());
        assert!(!serde_json::to_string(&old).unwrap().contains("inputs"));
        // One from a newer sdk, with a field this one does not know.
        let new: FilterDescriptor = serde_json::from_str(
            r#"{"id":"n","label":"N","inputs":[{"id":"sketch","label":"S","required":true,
                "curves":"optional","colour_space":"srgb"}]}"#,
        )
        .unwrap();
        assert_eq!(
            new.find_input("sketch_curves")
                .map(|(i, c)| (i.id.as_str(), c)),
            Some(("sketch", true))
        );
        assert!(new.find_input("x_curves").is_none());
        let clash = FilterDescriptor::new("c", "C", "")
            .param(ParamSpec::float("sketch_curves", "X", 0.0, 0.0, 1.0))
            .input(InputSpec::new("sketch", "S").curves(Requirement::Optional));
        assert!(clash.check_inputs().unwrap_err().contains("sketch_curves"));
        let bad = FilterDescriptor::new("c", "C", "").input(InputSpec::new("a b", "S"));
        assert!(bad.check_inputs().is_err());
        let twice = FilterDescriptor::new("c", "C", "").input(InputSpec::new("enabled", "S"));
        assert!(twice.check_inputs().is_err());
    }

    fn desc() -> FilterDescriptor {
        FilterDescriptor::new("demo", "Demo", "")
            .param(ParamSpec::float("width", "Width", 2.0, 0.0, 50.0).unit("px"))
            .param(ParamSpec::int("count", "Count", 3, 1, 9))
            .param(ParamSpec::bool("polygon", "Polygon", true))
            .param(ParamSpec::choice(
                "show",
                "Show",
                "both",
                &[("both", "Both"), ("source", "Source")],
            ))
    }

    #[test]
    fn defaults_fill_in() {
        let p = desc()
            .resolve([("width", GivenValue::Text("4.5"))])
            .unwrap();
        assert_eq!(p.f64("width"), Some(4.5));
        assert_eq!(p.i64("count"), Some(3));
        assert_eq!(p.bool("polygon"), Some(true));
        assert_eq!(p.str("show"), Some("both"));
    }

    #[test]
    fn unknown_key_lists_valid_keys_and_ranges() {
        let e = desc()
            .resolve([("widht", GivenValue::Text("3"))])
            .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("unknown parameter \"widht\""), "{msg}");
        assert!(msg.contains("width (float 0 to 50 px, default 2)"), "{msg}");
        assert!(msg.contains("show (one of both | source"), "{msg}");
    }

    #[test]
    fn out_of_range_and_wrong_type() {
        let e = desc()
            .resolve([("width", GivenValue::Text("80"))])
            .unwrap_err();
        assert!(
            e.problem.contains("out of range: expected 0 to 50 px"),
            "{e}"
        );
        let e = desc()
            .resolve([("count", GivenValue::Text("2.5"))])
            .unwrap_err();
        assert!(e.problem.contains("expected an integer"), "{e}");
        let e = desc()
            .resolve([("show", GivenValue::Text("all"))])
            .unwrap_err();
        assert!(e.problem.contains("expected one of both | source"), "{e}");
        let nan = Value::from(f64::NAN);
        assert!(desc().resolve([("width", GivenValue::Json(&nan))]).is_err());
    }

    #[test]
    fn json_round_trip_and_unknown_kind() {
        let d = desc();
        let s = serde_json::to_string(&d).unwrap();
        let back: FilterDescriptor = serde_json::from_str(&s).unwrap();
        assert_eq!(back, d);
        let newer: ParamSpec =
            serde_json::from_str(r#"{"key":"c","label":"C","type":"color","default":"red"}"#)
                .unwrap();
        assert_eq!(newer.kind, ParamKind::Unknown);
    }
}
