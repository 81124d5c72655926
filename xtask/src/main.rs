//! Build tasks, run as `cargo xtask <task>` (an alias in `.cargo/config.toml`).
//!
//! - `stage [--release]`: build the host and every plugin under `plugins/`,
//!   then copy the plugin libraries to `target/<profile>/plugins/` and the
//!   templates to `target/<profile>/templates/`, where `restyle` finds them
//!   next to its executable. Test fixture plugins go to
//!   `target/<profile>/test-plugins/`, which the host never searches.
//! - `demo`: stage a release build and run the README's main job on the
//!   bundled car: `detect → semantic (sportiness 0.6) → warp` through
//!   `docs/samples/sportier.toml`, with an overlay view before and after.
//! - `sketch [--docs]`: stage a release build and render the bundled
//!   hatchback onto the bundled cartoon car (`docs/sketch.md`); with
//!   `--docs`, write that page's figures.
//! - `gallery`: stage a release build and make the figures of
//!   `docs/semantic.md` and `docs/semantic-rules.md` (`docs/semantic/`).
//! - `test [ARGS]`: stage a debug build and run every test of the workspace.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Packages whose libraries are test fixtures, not shipped plugins.
const FIXTURE_DIRS: &[&str] = &["tests/plugins", "docs"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_owned()
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
}

/// `name = "..."` of every cdylib package directly under `dir`, sorted.
fn packages_under(dir: &Path) -> Vec<String> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut names: Vec<String> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| std::fs::read_to_string(e.path().join("Cargo.toml")).ok())
        .filter(|toml| toml.contains("cdylib"))
        .filter_map(|toml| {
            toml.lines().find_map(|l| {
                l.trim()
                    .strip_prefix("name = \"")?
                    .strip_suffix('"')
                    .map(String::from)
            })
        })
        .collect();
    names.sort();
    names
}

fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

fn run(cmd: &mut Command) -> Result<(), String> {
    let status = cmd
        .current_dir(root())
        .status()
        .map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed ({status})"))
    }
}

fn lib_file(name: &str) -> String {
    format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        name.replace('-', "_"),
        std::env::consts::DLL_SUFFIX
    )
}

fn copy_libs(names: &[String], from: &Path, to: &Path) -> Result<(), String> {
    std::fs::create_dir_all(to).map_err(|e| format!("{}: {e}", to.display()))?;
    for n in names {
        let src = from.join(lib_file(n));
        let dst = to.join(lib_file(n));
        // Copy to a temp name, then rename: a running host never sees half a file.
        let tmp = to.join(format!(".{}.tmp", lib_file(n)));
        std::fs::copy(&src, &tmp).map_err(|e| format!("{}: {e}", src.display()))?;
        std::fs::rename(&tmp, &dst).map_err(|e| format!("{}: {e}", dst.display()))?;
    }
    Ok(())
}

fn stage(release: bool) -> Result<PathBuf, String> {
    let root = root();
    let plugins = packages_under(&root.join("plugins"));
    let fixtures: Vec<String> = FIXTURE_DIRS
        .iter()
        .flat_map(|d| packages_under(&root.join(d)))
        .collect();
    let mut build = cargo();
    build.arg("build").arg("-p").arg("restyle-host");
    for p in plugins.iter().chain(&fixtures) {
        build.arg("-p").arg(p);
    }
    if release {
        build.arg("--release");
    }
    run(&mut build)?;
    let out = target_dir().join(if release { "release" } else { "debug" });
    copy_libs(&plugins, &out, &out.join("plugins"))?;
    copy_libs(&fixtures, &out, &out.join("test-plugins"))?;
    let tdir = out.join("templates");
    std::fs::create_dir_all(&tdir).map_err(|e| format!("{}: {e}", tdir.display()))?;
    if let Ok(rd) = std::fs::read_dir(root.join("templates")) {
        for e in rd.filter_map(|e| e.ok()) {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "json") {
                let dst = tdir.join(e.file_name());
                std::fs::copy(&p, &dst).map_err(|e| format!("{}: {e}", p.display()))?;
            }
        }
    }
    eprintln!(
        "xtask: staged {} plugin(s) in {}",
        plugins.len(),
        out.join("plugins").display()
    );
    Ok(out)
}

fn demo() -> Result<(), String> {
    let out = stage(true)?;
    let root = root();
    let samples = root.join("docs/samples");
    let image = samples.join("skoda-hatchback-side.png");
    let demo = target_dir().join("demo");
    let restyle = || Command::new(out.join("restyle"));
    // `restyle apply overlay IN --curves CURVES [extra] -o OUT`.
    let overlay = |input: &Path, curves: &Path, extra: &[&str], output: &Path| {
        let mut c = restyle();
        c.args(["apply", "overlay"])
            .arg(input)
            .arg("--curves")
            .arg(curves)
            .args(extra)
            .arg("-o")
            .arg(output);
        run(&mut c)
    };
    // The main job, exactly as a user runs it: detect → semantic → warp.
    let sportier = demo.join("sportier.png");
    let sportier_curves = demo.join("sportier.curves.json");
    run(restyle()
        .arg("-v")
        .arg("run")
        .arg(samples.join("sportier.toml"))
        .arg(&image)
        .arg("-o")
        .arg(&sportier)
        .arg("--save-curves")
        .arg(&sportier_curves))?;
    overlay(
        &sportier,
        &sportier_curves,
        &["show=source"],
        &demo.join("after-overlay.png"),
    )?;
    // The same first two steps on their own, to draw the detected lines
    // (blue) with the targets semantic gave them (green).
    let detected = demo.join("detected.curves.json");
    let edited = demo.join("edited.curves.json");
    run(restyle()
        .args(["apply", "detect"])
        .arg(&image)
        .arg("-o")
        .arg(demo.join("detected.png"))
        .arg("--save-curves")
        .arg(&detected))?;
    run(restyle()
        .args(["apply", "semantic"])
        .arg(&image)
        .arg("--curves")
        .arg(&detected)
        .args(["character=sportiness", "amount=0.6"])
        .arg("-o")
        .arg(demo.join("edited.png"))
        .arg("--save-curves")
        .arg(&edited))?;
    let before = demo.join("before-overlay.png");
    overlay(&image, &edited, &[], &before)?;
    println!(
        "sportier (detect → semantic sportiness 0.6 → warp): {}",
        sportier.display()
    );
    println!(
        "before: detected lines blue, their new targets green: {}",
        before.display()
    );
    println!(
        "after, with its lines:   {}",
        demo.join("after-overlay.png").display()
    );
    println!(
        "what each rule measured: meta.semantic in {}",
        sportier_curves.display()
    );
    Ok(())
}

/// The sketch-rendering example (`docs/sketch.md`): the bundled hatchback
/// rendered onto the bundled cartoon car, each with its checked curves
/// from `docs/samples/` (detect's output on both, then corrected by hand:
/// the page says what was wrong). Detection on both is run too, for the
/// page's comparison. With `--docs`, the figures of `docs/sketch.md` are
/// written to `docs/images/sketch/` as JPEG.
fn sketch(docs: bool) -> Result<(), String> {
    let out = stage(true)?;
    let root = root();
    let samples = root.join("docs/samples");
    let rendering = samples.join("skoda-hatchback-side.png");
    let sketch = samples.join("cartoon-sedan-sketch.png");
    let sketch_curves = samples.join("cartoon-sedan-sketch.curves.json");
    let dir = target_dir().join("sketch");
    let restyle = || Command::new(out.join("restyle"));
    let rendering_curves = samples.join("skoda-hatchback-side.lines.curves.json");
    for (name, image) in [("rendering", &rendering), ("sketch", &sketch)] {
        run(restyle()
            .args(["apply", "detect"])
            .arg(image)
            .arg("-o")
            .arg(dir.join(format!("{name}.png")))
            .arg("--save-curves")
            .arg(dir.join(format!("{name}.detected.curves.json")))
            .arg("template=org.restyle.car-side"))?;
    }
    let dressed = dir.join("dressed.png");
    let dressed_curves = dir.join("dressed.curves.json");
    let dress = |output: &Path, extra: &[&str]| {
        let mut c = restyle();
        c.args(["-v", "apply", "sketch"])
            .arg(&rendering)
            .arg("--curves")
            .arg(&rendering_curves)
            .arg(format!("sketch={}", sketch.display()))
            .arg(format!("sketch_curves={}", sketch_curves.display()))
            .args(extra)
            .arg("-o")
            .arg(output);
        run(&mut c)
    };
    dress(
        &dressed,
        &["--save-curves", dressed_curves.to_str().unwrap_or_default()],
    )?;
    dress(&dir.join("dressed-lines-none.png"), &["lines=none"])?;
    // The inputs with their curves, and the result with the sketch's.
    let overlay = |input: &Path, curves: &Path, output: &Path| {
        let mut c = restyle();
        c.args(["apply", "overlay"])
            .arg(input)
            .arg("--curves")
            .arg(curves)
            .args(["show=source", "control_polygon=false", "line_width=4"])
            .arg("-o")
            .arg(output);
        run(&mut c)
    };
    overlay(
        &rendering,
        &rendering_curves,
        &dir.join("rendering-curves.png"),
    )?;
    overlay(&sketch, &sketch_curves, &dir.join("sketch-curves.png"))?;
    overlay(
        &rendering,
        &dir.join("rendering.detected.curves.json"),
        &dir.join("rendering-detected.png"),
    )?;
    overlay(
        &sketch,
        &dir.join("sketch.detected.curves.json"),
        &dir.join("sketch-detected.png"),
    )?;
    overlay(&dressed, &dressed_curves, &dir.join("dressed-curves.png"))?;
    println!("rendering onto sketch: {}", dressed.display());
    println!(
        "the fit and the largest curve distance: meta.sketch in {}",
        dressed_curves.display()
    );
    println!(
        "inputs with their curves: {}/rendering-curves.png, sketch-curves.png",
        dir.display()
    );
    if docs {
        let figures = root.join("docs/images/sketch");
        std::fs::create_dir_all(&figures).map_err(|e| format!("{}: {e}", figures.display()))?;
        for name in [
            "rendering-curves",
            "sketch-curves",
            "rendering-detected",
            "sketch-detected",
            "dressed",
            "dressed-lines-none",
            "dressed-curves",
        ] {
            // The overlay filter with no curves is a plain copy; the
            // extension picks JPEG.
            let mut c = restyle();
            c.args(["-q", "apply", "overlay"])
                .arg(dir.join(format!("{name}.png")))
                .arg("-o")
                .arg(figures.join(format!("{name}.jpg")));
            run(&mut c)?;
        }
        println!("figures: {}", figures.display());
    }
    Ok(())
}

/// What the window's tests need on a fresh Debian machine: a software
/// GPU (kittest's snapshots and the real window render with wgpu on
/// lavapipe/llvmpipe), Xvfb, and the tools that drive and photograph it.
const DISPLAY_PACKAGES: &[&str] = &[
    "xvfb",
    "xdotool",
    "imagemagick",
    "mesa-vulkan-drivers",
    "libgl1-mesa-dri",
    "libegl1",
    "libxkbcommon-x11-0",
    "libx11-xcb1",
    "libxcursor1",
    "libxi6",
    "libxrandr2",
];

fn missing_packages() -> Vec<&'static str> {
    DISPLAY_PACKAGES
        .iter()
        .copied()
        .filter(|p| {
            !Command::new("dpkg-query")
                .args(["-W", "-f=${Status}", p])
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("install ok installed"))
        })
        .collect()
}

/// Install what the window tests need (Debian, as root), once.
fn ensure_packages() -> Result<(), String> {
    let missing = missing_packages();
    if missing.is_empty() {
        return Ok(());
    }
    if Command::new("apt-get").arg("--version").output().is_err() {
        return Err(format!(
            "missing {} and no apt-get to install them",
            missing.join(" ")
        ));
    }
    eprintln!(
        "xtask: installing for the window tests: {}",
        missing.join(" ")
    );
    let install = |update: bool| {
        if update {
            let _ = Command::new("apt-get").args(["update", "-q"]).status();
        }
        Command::new("apt-get")
            .args(["install", "-y", "-q", "--no-install-recommends"])
            .args(&missing)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .is_ok_and(|s| s.success())
    };
    if install(false) || install(true) {
        Ok(())
    } else {
        Err(format!("apt-get could not install {}", missing.join(" ")))
    }
}

/// An Xvfb server for the test run, stopped when dropped.
struct Display {
    server: Option<std::process::Child>,
    name: Result<String, String>,
    runtime: PathBuf,
}

impl Display {
    fn start() -> Self {
        let runtime = std::env::temp_dir().join(format!("restyle-xdg-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&runtime);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&runtime, std::fs::Permissions::from_mode(0o700));
        }
        let started = ensure_packages().and_then(|_| {
            // A display number nobody uses.
            let n = (90..200)
                .find(|n| {
                    !Path::new(&format!("/tmp/.X11-unix/X{n}")).exists()
                        && !Path::new(&format!("/tmp/.X{n}-lock")).exists()
                })
                .ok_or("no free X display number")?;
            let name = format!(":{n}");
            let child = Command::new("Xvfb")
                .args([
                    name.as_str(),
                    "-screen",
                    "0",
                    "1600x1000x24",
                    "-nolisten",
                    "tcp",
                ])
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .map_err(|e| format!("Xvfb: {e}"))?;
            let socket = format!("/tmp/.X11-unix/X{n}");
            for _ in 0..100 {
                if Path::new(&socket).exists() {
                    return Ok((child, name));
                }
                std::thread::sleep(std::time::Duration::from_millis(100));
            }
            Err("Xvfb did not start".to_owned())
        });
        match started {
            Ok((child, name)) => Self {
                server: Some(child),
                name: Ok(name),
                runtime,
            },
            Err(e) => {
                eprintln!("xtask: warning: no X display, the real-window test is skipped: {e}");
                Self {
                    server: None,
                    name: Err(e),
                    runtime,
                }
            }
        }
    }

    fn apply(&self, cmd: &mut Command) {
        cmd.env("XDG_RUNTIME_DIR", &self.runtime);
        match &self.name {
            Ok(n) => cmd.env("RESTYLE_XVFB_DISPLAY", n),
            Err(e) => cmd.env("RESTYLE_XVFB_SKIP", e),
        };
    }
}

impl Drop for Display {
    fn drop(&mut self) {
        if let Some(c) = &mut self.server {
            let _ = c.kill();
            let _ = c.wait();
        }
        let _ = std::fs::remove_dir_all(&self.runtime);
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("stage") => stage(args.iter().any(|a| a == "--release")).map(|_| ()),
        Some("demo") => demo(),
        Some("sketch") => sketch(args.iter().any(|a| a == "--docs")),
        Some("gallery") => stage(true).and_then(|_| {
            run(cargo().args(["run", "--release", "-p", "restyle-semantic-gallery"]))
        }),
        Some("gui") => stage(true).and_then(|out| {
            run(cargo().args(["build", "--release", "-p", "restyle-gui"]))?;
            run(Command::new(out.join("restyle")).arg("gui").args(&args[1..]))
        }),
        Some("test") => stage(false).and_then(|_| {
            let display = Display::start();
            let mut test = cargo();
            test.args(["test", "--workspace"]).args(&args[1..]);
            display.apply(&mut test);
            run(&mut test)
        }),
        _ => Err(
            "usage: cargo xtask (stage [--release] | demo | sketch [--docs] | gallery | gui [IMAGE] [--curves F] | test [cargo test args])"
                .into(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
