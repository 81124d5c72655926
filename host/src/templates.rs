//! Finding product templates (data files, no code) on the template path.
//!
//! This module only lists them; their full format and use belong to the
//! detection plugin and `docs/template-guide.md`.

use std::path::PathBuf;

use serde::Serialize;

use crate::search_path::{Kind, files_with_suffix, search_path};

/// A template file found on the search path.
#[derive(Clone, Debug, Serialize)]
pub struct TemplateEntry {
    /// Reverse-DNS id (`org.restyle.car-side`).
    pub id: String,
    /// Its version.
    pub version: String,
    /// Product kind (`car`, `bottle`, ...).
    pub kind: String,
    /// Human name, may be empty.
    pub label: String,
    /// The file.
    pub path: PathBuf,
}

/// Templates found, and warnings about files that are not templates.
#[derive(Debug, Default, Serialize)]
pub struct TemplateList {
    /// Folders searched, in order.
    pub search_path: Vec<PathBuf>,
    /// Templates, first id wins.
    pub templates: Vec<TemplateEntry>,
    /// Files skipped and why.
    pub warnings: Vec<String>,
}

fn field(v: &serde_json::Value, key: &str) -> Option<String> {
    match v.get(key)? {
        serde_json::Value::String(s) => Some(s.clone()),
        serde_json::Value::Number(n) => Some(n.to_string()),
        _ => None,
    }
}

/// List every template on the standard search path.
pub fn discover() -> TemplateList {
    list_in(search_path(Kind::Templates))
}

/// List the templates in these folders.
pub fn list_in(dirs: Vec<PathBuf>) -> TemplateList {
    let mut out = TemplateList {
        search_path: dirs.clone(),
        ..Default::default()
    };
    for dir in &dirs {
        for path in files_with_suffix(dir, ".json") {
            let parsed: Result<serde_json::Value, String> = std::fs::read_to_string(&path)
                .map_err(|e| e.to_string())
                .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()));
            let v = match parsed {
                Ok(v) => v,
                Err(e) => {
                    out.warnings
                        .push(format!("skipped {}: {e}", path.display()));
                    continue;
                }
            };
            let Some(id) = field(&v, "id") else {
                out.warnings.push(format!(
                    "skipped {}: not a template (missing string field \"id\")",
                    path.display()
                ));
                continue;
            };
            if let Some(first) = out.templates.iter().find(|t| t.id == id) {
                out.warnings.push(format!(
                    "{}: template \"{id}\" is hidden by {}",
                    path.display(),
                    first.path.display()
                ));
                continue;
            }
            out.templates.push(TemplateEntry {
                id,
                version: field(&v, "version").unwrap_or_default(),
                kind: field(&v, "kind").unwrap_or_default(),
                label: field(&v, "label").unwrap_or_default(),
                path,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_templates_and_skips_others() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(
            d.path().join("car.json"),
            r#"{"id":"org.restyle.car-side","version":"1.0","kind":"car"}"#,
        )
        .unwrap();
        std::fs::write(d.path().join("junk.json"), "{not json").unwrap();
        std::fs::write(d.path().join("other.json"), r#"{"name":"x"}"#).unwrap();
        let l = list_in(vec![d.path().to_owned()]);
        assert_eq!(l.templates.len(), 1);
        assert_eq!(l.templates[0].kind, "car");
        assert_eq!(l.warnings.len(), 2);
        assert!(l.warnings.iter().any(|w| w.contains("junk.json")));
    }
}
