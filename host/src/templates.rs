//! Finding product templates (data files, no code) on the template path.
//!
//! Each file is read and checked with the sdk's [`restyle_sdk::Template`],
//! so a broken template is reported here, naming its file and field, before
//! detection ever needs it. Format: `docs/template-guide.md`.

use std::path::PathBuf;

use serde::Serialize;

use crate::search_path::{Kind, search_path};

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
    // The sdk's messages already name the file and field.
    let (all, skipped) = restyle_sdk::paths::read_templates(&dirs);
    out.warnings.extend(skipped);
    for (t, path) in all {
        if let Some(first) = out.templates.iter().find(|e| e.id == t.id) {
            out.warnings.push(format!(
                "{}: template \"{}\" is hidden by {}",
                path.display(),
                t.id,
                first.path.display()
            ));
            continue;
        }
        out.templates.push(TemplateEntry {
            id: t.id,
            version: t.version,
            kind: t.kind,
            label: t.label,
            path,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_templates_and_skips_others() {
        let d = tempfile::tempdir().unwrap();
        let car =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../templates/car-side.json");
        std::fs::copy(car, d.path().join("car.json")).unwrap();
        std::fs::write(d.path().join("junk.json"), "{not json").unwrap();
        std::fs::write(d.path().join("other.json"), r#"{"name":"x"}"#).unwrap();
        let l = list_in(vec![d.path().to_owned()]);
        assert_eq!(l.templates.len(), 1);
        assert_eq!(l.templates[0].kind, "car");
        assert_eq!(l.warnings.len(), 2);
        assert!(l.warnings.iter().any(|w| w.contains("junk.json")));
        assert!(
            l.warnings
                .iter()
                .any(|w| w.contains("other.json") && w.contains("format"))
        );
    }
}
