//! Safe output: atomic writes and the rule that an input is never overwritten.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Write `bytes` to `path` atomically: a temp file in the same folder (a
/// random name, created exclusively), then a rename, so a crash or error
/// never leaves a half-written output behind. The output gets the
/// permissions any new file gets under the user's umask.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".restyle-").suffix(".tmp");
    // The mode a normal new file gets (0666 less the umask), not the
    // temp file's private 0600: the rename keeps it.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(|e| Error::io(path, e))?;
    {
        let mut buf = std::io::BufWriter::new(tmp.as_file_mut());
        write(&mut buf)?;
        buf.flush().map_err(|e| Error::io(path, e))?;
    }
    // The temp file is removed on drop if anything above failed.
    tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}

/// The absolute, symlink-free form of a path that may not exist yet.
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match (parent.canonicalize(), path.file_name()) {
        (Ok(p), Some(name)) => p.join(name),
        _ => path.to_owned(),
    }
}

/// Whether two paths name the same file (also through symlinks).
pub fn same_file(a: &Path, b: &Path) -> bool {
    resolved(a) == resolved(b)
}

/// Refuse an output path that is one of the inputs.
pub fn refuse_overwriting_inputs(output: &Path, inputs: &[&Path]) -> Result<()> {
    for input in inputs {
        if same_file(output, input) {
            return Err(Error::Usage(format!(
                "{}: refusing to write the output over an input file; choose another output path",
                output.display()
            )));
        }
    }
    Ok(())
}

/// Create the parent folder of an output if it is missing.
pub fn ensure_parent(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
        && !dir.exists()
    {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.png");
        let r = write_atomic(&out, |_| Err(Error::Usage("boom".into())));
        assert!(r.is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn atomic_write_replaces_whole_file() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.txt");
        std::fs::write(&out, "old old old").unwrap();
        write_atomic(&out, |w| {
            w.write_all(b"new").map_err(|e| Error::io(&out, e))
        })
        .unwrap();
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "new");
    }

    #[test]
    fn same_file_through_dot_segments() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("x.png");
        std::fs::write(&a, "x").unwrap();
        let b = dir.path().join(".").join("x.png");
        assert!(same_file(&a, &b));
        assert!(refuse_overwriting_inputs(&b, &[&a]).is_err());
        assert!(!same_file(&a, &dir.path().join("y.png")));
    }
}
