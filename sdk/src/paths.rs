//! Where plugins and templates are looked for, in order — shared by the
//! host (which lists and loads them) and plugins (detection reads
//! templates by id).
//!
//! 1. the folders in the environment variable (`RESTYLE_PLUGIN_PATH` or
//!    `RESTYLE_TEMPLATE_PATH`, separated like `PATH`);
//! 2. a folder next to the executable (`plugins/`, `templates/`) — for a
//!    plugin that is the host's executable, since it runs in the host;
//! 3. the user's data folder (`~/.local/share/restyle/…` on Linux).
//!
//! Earlier folders win when two hold the same filter or template id.

use std::path::{Path, PathBuf};

use crate::template::Template;

/// The environment variable naming extra template folders.
pub const TEMPLATE_PATH_VAR: &str = "RESTYLE_TEMPLATE_PATH";

/// The folders to search, in priority order (existing or not).
pub fn search_path(env_var: &str, folder: &str) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(v) = std::env::var_os(env_var) {
        dirs.extend(std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()));
    }
    if let Some(exe_dir) = std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(|d| d.to_owned()))
    {
        dirs.push(exe_dir.join(folder));
    }
    if let Some(data) = dirs::data_dir() {
        dirs.push(data.join("restyle").join(folder));
    }
    dirs
}

/// Files in `dir` whose name ends with `suffix`, sorted by name.
pub fn files_with_suffix(dir: &Path, suffix: &str) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.ends_with(suffix) && !n.starts_with('.'))
        })
        .collect();
    files.sort();
    files
}

/// Suffix of the editing-rules files that sit beside templates
/// (`car-side.rules.json`); they are not templates.
pub const RULES_SUFFIX: &str = ".rules.json";

/// The template files in `dir`: `.json` files that are not rules files.
pub fn template_files(dir: &Path) -> Vec<PathBuf> {
    files_with_suffix(dir, ".json")
        .into_iter()
        .filter(|p| {
            !p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.ends_with(RULES_SUFFIX))
        })
        .collect()
}

/// Every editing-rules file on the template path, in search order.
pub fn rules_files() -> Vec<PathBuf> {
    search_path(TEMPLATE_PATH_VAR, "templates")
        .iter()
        .flat_map(|d| files_with_suffix(d, RULES_SUFFIX))
        .collect()
}

/// Every readable template file in `dirs`, in search order (an id may
/// come twice: the first wins), and one message per file that is not a
/// template, naming the file and the field.
pub fn read_templates(dirs: &[PathBuf]) -> (Vec<(Template, PathBuf)>, Vec<String>) {
    let (mut found, mut skipped): (Vec<(Template, PathBuf)>, Vec<String>) = Default::default();
    for dir in dirs {
        for path in template_files(dir) {
            match Template::from_path(&path) {
                Ok(t) => found.push((t, path)),
                Err(e) => skipped.push(format!("skipped {e}")),
            }
        }
    }
    (found, skipped)
}

/// Every readable template of product `kind` on the template path (the
/// first file of an id wins), and one message per file skipped as broken.
pub fn templates_of_kind(kind: &str) -> (Vec<(Template, PathBuf)>, Vec<String>) {
    let (all, skipped) = read_templates(&search_path(TEMPLATE_PATH_VAR, "templates"));
    let mut found: Vec<(Template, PathBuf)> = Vec::new();
    for (t, path) in all {
        if t.kind == kind && !found.iter().any(|(f, _)| f.id == t.id) {
            found.push((t, path));
        }
    }
    (found, skipped)
}

/// The template with this id on the template path; a path to a `.json`
/// file is read directly. Errors list where it looked.
pub fn find_template(id_or_path: &str) -> Result<(Template, PathBuf), String> {
    let direct = Path::new(id_or_path);
    if id_or_path.ends_with(".json") {
        return Template::from_path(direct).map(|t| (t, direct.to_owned()));
    }
    let dirs = search_path(TEMPLATE_PATH_VAR, "templates");
    for dir in &dirs {
        for path in template_files(dir) {
            // Cheap pre-check so an unrelated broken file does not hide the
            // one asked for; the matching file is then read in full.
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            let id = serde_json::from_str::<serde_json::Value>(&text)
                .ok()
                .and_then(|v| v.get("id").and_then(|i| i.as_str()).map(str::to_owned));
            if id.as_deref() == Some(id_or_path) {
                let t = Template::from_json(&text, &path.display().to_string())?;
                return Ok((t, path));
            }
        }
    }
    Err(format!(
        "no template with id `{id_or_path}` in {} (set {TEMPLATE_PATH_VAR} or pass a .json path)",
        dirs.iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    ))
}
