//! Reading and writing curves files (`--curves`, `--save-curves`).

use std::io::Write;
use std::path::Path;

use restyle_sdk::CurvesFile;

use crate::error::{Error, Result};
use crate::files::{Pending, prepare_atomic};

/// Largest curves file read (the curve limits, 50 000 segments, fit in a
/// tenth of it).
pub const MAX_CURVES_FILE: u64 = 64 << 20;

/// Read and validate a curves file. Syntax errors carry line and column;
/// shape errors name the curve.
pub fn read_curves(path: &Path) -> Result<CurvesFile> {
    let text = crate::files::read_text_capped(path, MAX_CURVES_FILE, "curves file")?;
    CurvesFile::from_json(&text).map_err(|message| Error::Curves {
        path: path.to_owned(),
        message,
    })
}

/// Write a curves file atomically.
pub fn write_curves(path: &Path, file: &CurvesFile) -> Result<()> {
    prepare_curves(path, file)?.commit()
}

/// [`write_curves`] up to its temp file (commit it with the job's other
/// outputs).
pub fn prepare_curves(path: &Path, file: &CurvesFile) -> Result<Pending> {
    let text = file.to_json();
    prepare_atomic(path, |w: &mut dyn Write| {
        w.write_all(text.as_bytes()).map_err(|e| Error::io(path, e))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn an_endless_file_is_refused_at_the_cap() {
        let e = read_curves(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("/dev/zero") && e.contains("64 MiB"), "{e}");
    }

    #[test]
    fn truncated_file_names_file_and_position() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.json");
        std::fs::write(&p, "{\"curves\": [{\"id\": \"roof\", \"source\": [[1, 2],").unwrap();
        let e = read_curves(&p).unwrap_err().to_string();
        assert!(e.contains("c.json") && e.contains("line 1 column"), "{e}");
    }
}
