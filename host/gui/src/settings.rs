//! What the window remembers between runs: recent files and its layout,
//! in `<config dir>/restyle/gui.json` (written atomically; a damaged file
//! is set aside, never fatal).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// How many recent files are kept.
pub const RECENT: usize = 10;

/// The remembered state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Recently opened images, newest first.
    pub recent: Vec<PathBuf>,
    /// Window size in points.
    pub window: Option<[f32; 2]>,
    /// Width of the side panel.
    pub panel_width: Option<f32>,
    /// Template last used for detection (empty = the detect plugin's
    /// default: every car and motorcycle template).
    pub template: String,
}

impl Settings {
    /// Where the settings live (`RESTYLE_GUI_SETTINGS` overrides, for tests).
    pub fn path() -> Option<PathBuf> {
        if let Some(p) = std::env::var_os("RESTYLE_GUI_SETTINGS") {
            return Some(PathBuf::from(p));
        }
        dirs::config_dir().map(|d| d.join("restyle").join("gui.json"))
    }

    /// Read them; a missing or unreadable file gives the defaults (and a
    /// note saying why, for the log).
    pub fn load(path: &Path) -> (Self, Option<String>) {
        match std::fs::read_to_string(path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => (Self::default(), None),
            Err(e) => (Self::default(), Some(format!("{}: {e}", path.display()))),
            Ok(text) => match serde_json::from_str(&text) {
                Ok(s) => (s, None),
                Err(e) => (
                    Self::default(),
                    Some(format!(
                        "{}: ignored, not valid settings: {e}",
                        path.display()
                    )),
                ),
            },
        }
    }

    /// Write them atomically.
    pub fn save(&self, path: &Path) -> Result<(), String> {
        let text = serde_json::to_string_pretty(self).expect("settings serialise");
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
        }
        restyle_host::files::write_atomic(path, |w| {
            w.write_all(text.as_bytes())
                .map_err(|e| restyle_host::Error::io(path, e))
        })
        .map_err(|e| e.to_string())
    }

    /// `path` was opened: first in the list, once.
    pub fn opened(&mut self, path: &Path) {
        let p = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
        self.recent.retain(|r| *r != p);
        self.recent.insert(0, p);
        self.recent.truncate(RECENT);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recent_files_are_kept_newest_first_and_survive_a_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/gui.json");
        let mut s = Settings::default();
        for k in 0..12 {
            s.opened(Path::new(&format!("/nonexistent/{k}.png")));
        }
        s.opened(Path::new("/nonexistent/3.png"));
        assert_eq!(s.recent.len(), RECENT);
        assert_eq!(s.recent[0], PathBuf::from("/nonexistent/3.png"));
        assert_eq!(s.recent.iter().filter(|p| p.ends_with("3.png")).count(), 1);
        s.save(&path).unwrap();
        assert_eq!(Settings::load(&path), (s, None));
        std::fs::write(&path, "{ not json").unwrap();
        let (d, note) = Settings::load(&path);
        assert_eq!(d, Settings::default());
        assert!(note.unwrap().contains("ignored"));
    }
}
