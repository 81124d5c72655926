//! Where plugins and templates are looked for, in order.
//!
//! 1. the folders in the environment variable (`RESTYLE_PLUGIN_PATH` or
//!    `RESTYLE_TEMPLATE_PATH`, separated like `PATH`);
//! 2. a folder next to the executable (`plugins/`, `templates/`);
//! 3. the user's data folder (`~/.local/share/restyle/plugins` on Linux).
//!
//! Earlier folders win when two hold the same filter or template id.

use std::path::PathBuf;

/// What is being searched for.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// Plugin libraries.
    Plugins,
    /// Product templates.
    Templates,
}

impl Kind {
    fn env_var(self) -> &'static str {
        match self {
            Kind::Plugins => "RESTYLE_PLUGIN_PATH",
            Kind::Templates => "RESTYLE_TEMPLATE_PATH",
        }
    }

    fn folder(self) -> &'static str {
        match self {
            Kind::Plugins => "plugins",
            Kind::Templates => "templates",
        }
    }
}

/// The folders to search, in priority order (existing or not).
pub fn search_path(kind: Kind) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(v) = std::env::var_os(kind.env_var()) {
        dirs.extend(std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()));
    }
    if let Some(exe_dir) = std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(|d| d.to_owned()))
    {
        dirs.push(exe_dir.join(kind.folder()));
    }
    if let Some(data) = dirs::data_dir() {
        dirs.push(data.join("restyle").join(kind.folder()));
    }
    dirs
}

/// Files in `dir` whose name ends with `suffix`, sorted by name.
pub fn files_with_suffix(dir: &std::path::Path, suffix: &str) -> Vec<PathBuf> {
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
