//! Where plugins and templates are looked for, in order (the order itself
//! lives in [`restyle_sdk::paths`], which plugins share).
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
    restyle_sdk::paths::search_path(kind.env_var(), kind.folder())
}

pub use restyle_sdk::paths::files_with_suffix;
