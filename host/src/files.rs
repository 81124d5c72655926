//! Safe output: atomic writes and the rule that an input is never overwritten.
//!
//! Temp files are named `.restyle-<pid>-<random>.tmp`, created exclusively
//! next to their target. The ones being written are listed, so a second
//! Ctrl-C (or SIGTERM) can remove them before the process quits; the ones a
//! killed run left behind are removed by the next write in that folder —
//! only ours (by name), only when the process that made them is gone.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, SystemTime};

use crate::error::{Error, Result};

/// Write to `path` atomically: a temp file in the same folder (a random
/// name, created exclusively), then a rename, so a crash or error never
/// leaves a half-written output behind. The output gets the permissions any
/// new file gets under the user's umask.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    prepare_atomic(path, write)?.commit()
}

/// An output written in full to its temp file, not yet renamed into place:
/// a job prepares all its outputs, then commits them together, so a failing
/// second output leaves no first one behind. Dropped uncommitted, the temp
/// file is removed.
pub struct Pending {
    tmp: tempfile::NamedTempFile,
    path: PathBuf,
    _live: LiveTemp,
}

impl Pending {
    /// Rename it into place.
    pub fn commit(self) -> Result<()> {
        let Pending { tmp, path, _live } = self;
        tmp.persist(&path).map_err(|e| Error::io(&path, e.error))?;
        Ok(())
    }
}

/// Commit outputs that were all prepared (none is renamed unless every one
/// was written in full).
pub fn commit_all(outputs: Vec<Pending>) -> Result<()> {
    for p in outputs {
        p.commit()?;
    }
    Ok(())
}

/// Write the temp file of an output ([`Pending`]); nothing is in place yet.
pub fn prepare_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<Pending> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    clean_stale_temps(dir);
    let prefix = format!("{TEMP_PREFIX}{}-", std::process::id());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // The mode a normal new file gets (0666 less the umask), not the
    // temp file's private 0600: the rename keeps it.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(|e| Error::io(path, e))?;
    let live = LiveTemp::new(tmp.path());
    {
        let mut buf = std::io::BufWriter::new(tmp.as_file_mut());
        write(&mut buf)?;
        buf.flush().map_err(|e| Error::io(path, e))?;
    }
    Ok(Pending {
        tmp,
        path: path.to_owned(),
        _live: live,
    })
}

/// How temp file names start.
pub const TEMP_PREFIX: &str = ".restyle-";

/// A stale temp file younger than this is left alone even when its process
/// is gone (a pid can be reused; a write takes seconds).
const STALE_AGE: Duration = Duration::from_secs(60);

/// Temp files this process is writing now.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Listed in [`LIVE`] while it exists.
struct LiveTemp(PathBuf);

impl LiveTemp {
    fn new(path: &Path) -> Self {
        if let Ok(mut l) = LIVE.lock() {
            l.push(path.to_owned());
        }
        Self(path.to_owned())
    }
}

impl Drop for LiveTemp {
    fn drop(&mut self) {
        if let Ok(mut l) = LIVE.lock() {
            l.retain(|p| *p != self.0);
        }
    }
}

/// Remove the temp files this process is writing (the process is about to
/// quit on a second interrupt: nothing half-written may stay behind).
pub fn remove_live_temps() {
    remove_live_temps_where(|_| true);
}

/// [`remove_live_temps`] for those `which` accepts.
fn remove_live_temps_where(which: impl Fn(&Path) -> bool) {
    // try_lock: a signal arriving while a write holds the lock must not
    // wait for it; that write's temp file is then left to the next run.
    if let Ok(l) = LIVE.try_lock() {
        for p in l.iter().filter(|p| which(p)) {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// The pid in a temp file name of ours, `.restyle-<pid>-<random>.tmp`.
fn temp_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(TEMP_PREFIX)?.strip_suffix(".tmp")?;
    rest.split_once('-')?.0.parse().ok()
}

/// Whether process `pid` is running (where the system tells; elsewhere
/// assume it is, and only age decides).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc = Path::new("/proc");
    !proc.join("self").exists() || proc.join(pid.to_string()).exists()
}

/// Remove our temp files in `dir` that a dead run left behind.
pub fn clean_stale_temps(dir: &Path) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let now = SystemTime::now();
    for e in rd.filter_map(|e| e.ok()) {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(temp_owner) else {
            continue;
        };
        let old = e
            .metadata()
            .ok()
            .filter(|m| m.is_file())
            .and_then(|m| m.modified().ok())
            .and_then(|t| now.duration_since(t).ok())
            .is_some_and(|age| age > STALE_AGE);
        if old && !alive(pid) {
            let _ = std::fs::remove_file(e.path());
        }
    }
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

/// Read a text file of at most `cap` bytes: a bigger one (or an endless
/// one, `/dev/zero`) is refused after reading `cap + 1` bytes, naming the
/// file and the limit, instead of filling memory.
pub fn read_text_capped(path: &Path, cap: u64, what: &str) -> Result<String> {
    use std::io::Read;
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::new();
    f.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    // A bad file, not a bad command: exit status 1, like other I/O.
    let bad = |m: String| {
        Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidData, m),
        )
    };
    if bytes.len() as u64 > cap {
        return Err(bad(format!(
            "larger than the {} MiB a {what} may be",
            cap >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        bad(format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Whether two paths name the same file (also through symlinks).
pub fn same_file(a: &Path, b: &Path) -> bool {
    // By identity too: a hard link (or a bind mount) names the same file
    // under another path.
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b))
            && ma.dev() == mb.dev()
            && ma.ino() == mb.ino()
        {
            return true;
        }
    }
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
    fn a_dead_runs_old_temp_files_are_cleaned_and_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let old = SystemTime::now() - Duration::from_secs(3600);
        let set_old = |p: &Path| {
            std::fs::File::options()
                .write(true)
                .open(p)
                .unwrap()
                .set_modified(old)
                .unwrap();
        };
        // pid 0 is never a user process: "dead".
        let dead = dir.path().join(".restyle-0-abc.tmp");
        let fresh_dead = dir.path().join(".restyle-0-new.tmp");
        let mine = dir
            .path()
            .join(format!(".restyle-{}-x.tmp", std::process::id()));
        let other = dir.path().join(".restyle-notes.tmp");
        let user = dir.path().join("photo.tmp");
        for p in [&dead, &fresh_dead, &mine, &other, &user] {
            std::fs::write(p, "x").unwrap();
        }
        for p in [&dead, &mine, &other, &user] {
            set_old(p);
        }
        write_atomic(&dir.path().join("out.txt"), |w| {
            w.write_all(b"ok")
                .map_err(|e| Error::io(Path::new("out"), e))
        })
        .unwrap();
        assert!(!dead.exists(), "a dead run's old temp file is removed");
        assert!(fresh_dead.exists(), "a young one may still be written");
        assert!(mine.exists(), "this process's own are not stale");
        assert!(
            other.exists() && user.exists(),
            "files not named like ours stay"
        );
    }

    #[test]
    fn live_temps_are_listed_while_written_and_removed_on_request() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("big.bin");
        let r = write_atomic(&out, |w| {
            w.write_all(b"partial")
                .map_err(|e| Error::io(Path::new("big"), e))?;
            w.flush().map_err(|e| Error::io(Path::new("big"), e))?;
            // What a second Ctrl-C does in the middle of a write (only in
            // this test's folder: other tests write in parallel).
            remove_live_temps_where(|p| p.starts_with(dir.path()));
            let left = std::fs::read_dir(dir.path()).unwrap().count();
            assert_eq!(left, 0, "the temp file is gone");
            Ok(())
        });
        // The rename then fails: nothing half-written appears.
        assert!(r.is_err());
        assert!(!out.exists());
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
