//! Pipelines: an ordered list of filter steps, checked against the filters'
//! descriptors before any work starts.
//!
//! ```toml
//! [[step]]
//! filter = "overlay"
//! line_width = 3.0
//! ```
//!
//! A filter's declared inputs are given in its step by the same keys as on
//! the command line (`sketch = "sketch.png"`, `sketch_curves = "..."`),
//! paths relative to the pipeline file.
//!
//! A step with `enabled = false` is kept (the window toggles steps) but not
//! run. [`Plan::to_toml`] writes a plan back; reading what it wrote gives
//! the same plan, so a chain saved from the window runs unchanged with
//! `restyle run` and `restyle batch`.

use std::path::Path;

use restyle_sdk::descriptor::GivenValue;
use restyle_sdk::{AuxInput, Document, Params};
use serde_json::Value;

use crate::error::{Error, Result};
use crate::inputs::{GivenInputs, give};
use crate::registry::Registry;
use crate::services::Services;

/// One checked step.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// Filter id.
    pub filter: String,
    /// Every parameter, checked and defaulted.
    pub params: Params,
    /// Whether the step runs (`enabled = false` in a file skips it).
    pub enabled: bool,
    /// The files given for the filter's declared inputs.
    pub inputs: GivenInputs,
}

/// A checked pipeline, ready to run on any number of documents.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plan {
    /// The file's `name`, if any.
    pub name: Option<String>,
    /// The file's `description`, if any.
    pub description: Option<String>,
    /// The steps in order.
    pub steps: Vec<Step>,
    /// The pipeline file this plan was read from, if any.
    pub source: Option<std::path::PathBuf>,
    /// A file whose result has no curves fails (`require_curves = true`
    /// in the file, or `--require-curves`): a batch then counts "found
    /// nothing" as failed and writes nothing for it.
    pub require_curves: bool,
}

/// Keys allowed at the top of a pipeline file besides `step`.
const TOP_LEVEL: &[&str] = &["step", "name", "description", "require_curves"];

/// The key of a step that turns it off; no filter may take a parameter so
/// named.
pub const ENABLED: &str = "enabled";

/// Parse `key=value` arguments of `restyle apply` against a filter.
pub fn single_step(registry: &Registry, filter: &str, args: &[String]) -> Result<Plan> {
    let (_, desc) = registry.find(filter)?;
    let mut given = Vec::new();
    let mut inputs = GivenInputs::new();
    for a in args {
        let (k, v) = a.split_once('=').ok_or_else(|| {
            Error::Param(format!(
                "expected a parameter as key=value, found \"{a}\"\n{}",
                desc.valid_keys()
            ))
        })?;
        if !give(desc, &mut inputs, k.trim(), Path::new(v)) {
            given.push((k.trim(), GivenValue::Text(v)));
        }
    }
    let params = desc
        .resolve(given)
        .map_err(|e| Error::Param(format!("filter \"{filter}\": {e}")))?;
    Ok(Plan {
        name: None,
        description: None,
        source: None,
        require_curves: false,
        steps: vec![Step {
            filter: filter.to_owned(),
            params,
            enabled: true,
            inputs,
        }],
    })
}

fn toml_to_json(v: &toml::Value) -> Option<Value> {
    Some(match v {
        toml::Value::String(s) => Value::from(s.as_str()),
        toml::Value::Integer(i) => Value::from(*i),
        toml::Value::Float(f) => Value::from(*f),
        toml::Value::Boolean(b) => Value::from(*b),
        _ => return None,
    })
}

fn json_to_toml(v: &Value) -> Option<toml::Value> {
    Some(match v {
        Value::String(s) => toml::Value::String(s.clone()),
        Value::Bool(b) => toml::Value::Boolean(*b),
        Value::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => toml::Value::Float(n.as_f64()?),
        },
        _ => return None,
    })
}

/// Largest pipeline file read.
pub const MAX_PIPELINE_FILE: u64 = 1 << 20;

/// Read a pipeline file and check every step against the loaded filters.
pub fn read_pipeline(path: &Path, registry: &Registry) -> Result<Plan> {
    let text = crate::files::read_text_capped(path, MAX_PIPELINE_FILE, "pipeline file")?;
    let base = path.parent().unwrap_or(Path::new(""));
    let mut plan = parse_pipeline_in(&text, registry, base).map_err(|message| Error::Pipeline {
        path: path.to_owned(),
        message,
    })?;
    plan.source = Some(path.to_owned());
    Ok(plan)
}

/// Check pipeline text; errors name the step number (from 1) and the key.
/// Input paths in it are taken as given (relative to the working folder).
pub fn parse_pipeline(text: &str, registry: &Registry) -> std::result::Result<Plan, String> {
    parse_pipeline_in(text, registry, Path::new(""))
}

/// [`parse_pipeline`] with relative input paths taken from `base` (the
/// pipeline file's folder).
pub fn parse_pipeline_in(
    text: &str,
    registry: &Registry,
    base: &Path,
) -> std::result::Result<Plan, String> {
    // Editors on Windows start UTF-8 files with a byte-order mark.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let table: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
    for key in table.keys() {
        if !TOP_LEVEL.contains(&key.as_str()) {
            return Err(format!(
                "unknown top-level key \"{key}\": expected [[step]] tables (and optional name, description, require_curves)"
            ));
        }
    }
    let steps = match table.get("step") {
        None => return Err("no steps: add at least one [[step]] with a filter".to_owned()),
        Some(toml::Value::Array(a)) => a,
        Some(_) => return Err("\"step\" must be written as [[step]] tables".to_owned()),
    };
    if steps.is_empty() {
        return Err("no steps: add at least one [[step]] with a filter".to_owned());
    }
    let mut plan = Plan {
        name: table
            .get("name")
            .and_then(|v| v.as_str())
            .map(str::to_owned),
        description: table
            .get("description")
            .and_then(|v| v.as_str())
            .map(str::to_owned),
        steps: Vec::new(),
        source: None,
        require_curves: match table.get("require_curves") {
            None => false,
            Some(toml::Value::Boolean(b)) => *b,
            Some(_) => return Err("\"require_curves\" must be true or false".to_owned()),
        },
    };
    for (i, step) in steps.iter().enumerate() {
        let n = i + 1;
        let t = step
            .as_table()
            .ok_or_else(|| format!("step {n}: expected a table of filter and parameters"))?;
        let filter = match t.get("filter") {
            Some(toml::Value::String(s)) => s.as_str(),
            Some(_) => return Err(format!("step {n}: key \"filter\" must be a string")),
            None => return Err(format!("step {n}: missing key \"filter\"")),
        };
        let (_, desc) = registry
            .find(filter)
            .map_err(|e| format!("step {n}: {e}"))?;
        let enabled = match t.get(ENABLED) {
            None => true,
            Some(toml::Value::Boolean(b)) => *b,
            Some(_) => {
                return Err(format!(
                    "step {n} ({filter}), key \"{ENABLED}\": expected true or false"
                ));
            }
        };
        let mut values = Vec::new();
        let mut inputs = GivenInputs::new();
        for (k, v) in t
            .iter()
            .filter(|(k, _)| k.as_str() != "filter" && k.as_str() != ENABLED)
        {
            if desc.find_input(k).is_some() {
                let toml::Value::String(p) = v else {
                    return Err(format!(
                        "step {n} ({filter}), key \"{k}\": expected a file path (a string)"
                    ));
                };
                give(desc, &mut inputs, k, &base.join(p));
                continue;
            }
            let json = toml_to_json(v).ok_or_else(|| {
                format!("step {n} ({filter}), key \"{k}\": expected a number, bool or string")
            })?;
            values.push((k.as_str(), json));
        }
        let params = desc
            .resolve(values.iter().map(|(k, v)| (*k, GivenValue::Json(v))))
            .map_err(|e| format!("step {n} ({filter}), key \"{}\": {e}", e.key))?;
        plan.steps.push(Step {
            filter: filter.to_owned(),
            params,
            enabled,
            inputs,
        });
    }
    Ok(plan)
}

impl Plan {
    /// Every file this plan reads besides the image and curves: the
    /// pipeline file, and each parameter value (or comma-separated part of
    /// one, as `detect`'s template list) that names an existing file. No
    /// output may be written over any of them.
    pub fn files_read(&self) -> Vec<std::path::PathBuf> {
        let mut out: Vec<std::path::PathBuf> = self.source.iter().cloned().collect();
        for step in &self.steps {
            out.extend(crate::inputs::paths(&step.inputs).map(Path::to_owned));
            for v in step.params.0.values() {
                if let Some(s) = v.as_str() {
                    out.extend(
                        s.split(',')
                            .map(|p| Path::new(p.trim()))
                            .filter(|p| !p.as_os_str().is_empty() && p.is_file())
                            .map(Path::to_owned),
                    );
                }
            }
        }
        out
    }

    /// The plan as a pipeline file: every parameter written (so the file
    /// does not change meaning when a filter's defaults do), disabled
    /// steps with `enabled = false`.
    pub fn to_toml(&self) -> String {
        let mut top = toml::Table::new();
        if let Some(n) = &self.name {
            top.insert("name".into(), n.clone().into());
        }
        if let Some(d) = &self.description {
            top.insert("description".into(), d.clone().into());
        }
        if self.require_curves {
            top.insert("require_curves".into(), true.into());
        }
        let steps: Vec<toml::Value> = self
            .steps
            .iter()
            .map(|s| {
                let mut t = toml::Table::new();
                t.insert("filter".into(), s.filter.clone().into());
                if !s.enabled {
                    t.insert(ENABLED.into(), false.into());
                }
                for (k, v) in &s.params.0 {
                    if let Some(v) = json_to_toml(v) {
                        t.insert(k.clone(), v);
                    }
                }
                for (id, f) in &s.inputs {
                    if let Some(p) = &f.image {
                        t.insert(id.clone(), p.display().to_string().into());
                    }
                    if let Some(p) = &f.curves {
                        let key = format!("{id}{}", restyle_sdk::descriptor::CURVES_SUFFIX);
                        t.insert(key, p.display().to_string().into());
                    }
                }
                toml::Value::Table(t)
            })
            .collect();
        top.insert("step".into(), toml::Value::Array(steps));
        toml::to_string(&top).expect("a table of plain values serialises")
    }

    /// Check every enabled step's inputs against its filter's descriptor
    /// (required inputs given, curves with their image); the error names
    /// the step when there are several.
    pub fn check_inputs(&self, registry: &Registry) -> Result<()> {
        let many = self.steps.len() > 1;
        for (i, step) in self.steps.iter().enumerate().filter(|(_, s)| s.enabled) {
            let (_, desc) = registry.find(&step.filter)?;
            crate::inputs::check(desc, &step.inputs).map_err(|m| {
                let message = if many {
                    format!("step {} ({}): {m}", i + 1, step.filter)
                } else {
                    m
                };
                match &self.source {
                    Some(path) => Error::Pipeline {
                        path: path.clone(),
                        message,
                    },
                    None => Error::Usage(message),
                }
            })?;
        }
        Ok(())
    }

    /// Give `ID=PATH` (or `ID_curves=PATH`) to every step whose filter
    /// declares that input, over what the pipeline file said (`run` and
    /// `batch --input`: one shared file for every image). Naming an input
    /// no step takes is an error.
    pub fn give_input(&mut self, registry: &Registry, key: &str, path: &Path) -> Result<()> {
        let mut taken = false;
        for step in &mut self.steps {
            let (_, desc) = registry.find(&step.filter)?;
            taken |= give(desc, &mut step.inputs, key, path);
        }
        if taken {
            Ok(())
        } else {
            Err(Error::Usage(format!(
                "--input {key}=...: no step of this pipeline takes an input \"{key}\""
            )))
        }
    }

    /// Read every enabled step's inputs (images and curves, checked), once:
    /// a batch shares them over all its files.
    pub fn load_inputs(&self) -> Result<LoadedInputs> {
        let mut steps = Vec::new();
        for step in &self.steps {
            steps.push(if step.enabled {
                crate::inputs::load(&step.inputs)?
            } else {
                Vec::new()
            });
        }
        Ok(LoadedInputs(steps))
    }

    /// Run every step in order on a document, reading the steps' inputs
    /// first ([`Plan::run_with`] takes them read).
    pub fn run(
        &self,
        registry: &Registry,
        doc: Document,
        label: &str,
        make_services: &dyn Fn(&str) -> Services,
    ) -> Result<Document> {
        self.run_with(registry, doc, &self.load_inputs()?, label, make_services)
    }

    /// Run every step in order on a document; each step sees its own
    /// inputs in `doc.aux`.
    ///
    /// `label` names the document in log lines; `make_services` builds the
    /// services for each step (so the caller decides on progress display).
    pub fn run_with(
        &self,
        registry: &Registry,
        mut doc: Document,
        inputs: &LoadedInputs,
        label: &str,
        make_services: &dyn Fn(&str) -> Services,
    ) -> Result<Document> {
        let many = self.steps.len() > 1;
        // Images steps asked the host to write (debug images): kept to the
        // end, written with the job's outputs.
        let mut outputs = Vec::new();
        for (i, step) in self.steps.iter().enumerate().filter(|(_, s)| s.enabled) {
            let tag = if many {
                format!("{label}: step {} ({})", i + 1, step.filter)
            } else {
                format!("{label}: {}", step.filter)
            };
            let services = make_services(&tag);
            if services.is_cancelled() {
                return Err(Error::Cancelled);
            }
            doc.aux = inputs.0.get(i).cloned().unwrap_or_default();
            doc = registry
                .apply(&step.filter, doc, &step.params, &services)
                .map_err(|e| match e {
                    // A filter stopped on request fails with whatever it
                    // says; the user asked, so say that.
                    _ if services.is_cancelled() => Error::Cancelled,
                    Error::Filter {
                        filter,
                        plugin,
                        message,
                    } if many => Error::Filter {
                        filter,
                        plugin,
                        message: format!("at step {}: {message}", i + 1),
                    },
                    other => other,
                })?;
            outputs.extend(
                doc.aux
                    .drain(..)
                    .filter(|(n, _)| n.starts_with(restyle_sdk::document::OUTPUT_PREFIX)),
            );
        }
        doc.aux = outputs;
        Ok(doc)
    }
}

/// Every step's inputs, read ([`Plan::load_inputs`]).
#[derive(Clone, Debug, Default)]
pub struct LoadedInputs(pub Vec<Vec<(String, AuxInput)>>);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn broken_pipeline_files_never_panic() {
        // No plugins: every step's filter is unknown, so what is fuzzed is
        // the TOML layer and the checks before the filters' own.
        let reg = Registry::load_from(Vec::new());
        let seeds = vec![
            include_str!("../../docs/samples/sportier.toml").to_owned(),
            "name = \"x\"\nrequire_curves = true\n[[step]]\nfilter = \"warp\"\nenabled = false\nmesh_step = 4.0\n".to_owned(),
        ];
        assert!(
            parse_pipeline(&seeds[0], &reg)
                .unwrap_err()
                .contains("step 1")
        );
        restyle_sdk::mutate::fuzz("pipeline", &seeds, |t| {
            let _ = parse_pipeline(t, &reg);
        });
    }
}
