//! Helpers for the end-to-end tests: find the staged `restyle` binary and
//! plugins (`cargo xtask test` stages them), run it in an isolated
//! environment, and make small test images.

use std::path::{Path, PathBuf};
use std::process::Command;

use image::{ImageBuffer, Rgb, Rgba};

/// `target/<profile>`, found from the running test executable
/// (`target/<profile>/deps/<test>`).
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps/<test>")
        .to_owned()
}

/// The repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is in the repo")
        .to_owned()
}

/// The staged host binary.
pub fn restyle_bin() -> PathBuf {
    let p = profile_dir().join(format!("restyle{}", std::env::consts::EXE_SUFFIX));
    assert!(
        p.exists() && profile_dir().join("plugins").exists(),
        "{} or its plugins/ folder is missing: run the tests with `cargo xtask test`",
        p.display()
    );
    p
}

/// Folder of the staged test-fixture plugins.
pub fn fixture_plugins() -> PathBuf {
    profile_dir().join("test-plugins")
}

/// The library file of a staged fixture plugin package.
pub fn fixture_lib(package: &str) -> PathBuf {
    fixture_plugins().join(format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        package.replace('-', "_"),
        std::env::consts::DLL_SUFFIX
    ))
}

/// What a run of `restyle` printed.
pub struct Run {
    /// Exit code (-1 if killed).
    pub code: i32,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl Run {
    /// Panic with both streams unless the exit code is `code`.
    pub fn expect_code(&self, code: i32) -> &Self {
        assert_eq!(
            self.code, code,
            "exit code\n--- stdout\n{}\n--- stderr\n{}",
            self.stdout, self.stderr
        );
        self
    }

    /// Panic unless stderr refuses to write `name` over an input.
    pub fn expect_refused_over_input(&self, name: &str) -> &Self {
        assert!(
            self.stderr.contains(name) && self.stderr.contains("over an input"),
            "expected {name} refused as an input\n--- stderr\n{}",
            self.stderr
        );
        self
    }
}

/// A `restyle` command whose user data folder is a fresh temp dir (so
/// plugins a developer installed never leak in) and whose extra plugin
/// folders are exactly `plugin_path`.
pub fn restyle(home: &Path, plugin_path: &[&Path]) -> Command {
    let mut c = Command::new(restyle_bin());
    c.env("HOME", home)
        .env("XDG_DATA_HOME", home.join("data"))
        .env_remove("RESTYLE_TEMPLATE_PATH");
    if plugin_path.is_empty() {
        c.env_remove("RESTYLE_PLUGIN_PATH");
    } else {
        c.env(
            "RESTYLE_PLUGIN_PATH",
            std::env::join_paths(plugin_path).unwrap(),
        );
    }
    c
}

/// A test's two fresh temp folders: the user data folder `restyle` runs
/// with (so plugins a developer installed never leak in) and a work folder
/// for the test's files. Both go when it drops.
pub struct Scratch {
    home: tempfile::TempDir,
    work: tempfile::TempDir,
}

impl Scratch {
    /// Two new folders.
    pub fn new() -> Self {
        Self {
            home: tempfile::tempdir().unwrap(),
            work: tempfile::tempdir().unwrap(),
        }
    }

    /// The user data folder.
    pub fn home(&self) -> &Path {
        self.home.path()
    }

    /// The work folder.
    pub fn dir(&self) -> &Path {
        self.work.path()
    }

    /// `name` in the work folder.
    pub fn file(&self, name: &str) -> PathBuf {
        self.work.path().join(name)
    }

    /// [`restyle`] with this user data folder.
    pub fn restyle(&self, plugin_path: &[&Path]) -> Command {
        restyle(self.home(), plugin_path)
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Self::new()
    }
}

/// Run a command to completion.
pub fn run(cmd: &mut Command) -> Run {
    let out = cmd.output().expect("restyle runs");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A 120×80 8-bit RGB image of one colour.
pub fn write_rgb8(path: &Path, color: [u8; 3]) {
    ImageBuffer::from_pixel(120, 80, Rgb(color))
        .save(path)
        .unwrap();
}

/// A 120×80 16-bit RGBA image with a gradient.
pub fn write_rgba16(path: &Path) {
    ImageBuffer::from_fn(120, 80, |x, y| {
        Rgba([
            (x * 500) as u16,
            (y * 700) as u16,
            12345,
            65535 - (x * 3) as u16,
        ])
    })
    .save(path)
    .unwrap();
}

/// A curves file with one horizontal curve at y = 40.5 from x = 20 to 100,
/// whose target is 15 px higher, plus an unknown field.
pub const CURVES: &str = r#"{
  "curves": [
    { "id": "c1", "label": "belt_line",
      "source": [[20.0, 40.5], [46.0, 40.5], [73.0, 40.5], [100.0, 40.5]],
      "target": [[20.0, 25.5], [46.0, 25.5], [73.0, 25.5], [100.0, 25.5]],
      "from_the_future": {"keep": true} }
  ],
  "generator": "test"
}
"#;

/// Files in a folder, sorted by name.
pub fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}
