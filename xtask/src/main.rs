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

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("stage") => stage(args.iter().any(|a| a == "--release")).map(|_| ()),
        Some("demo") => demo(),
        Some("gallery") => stage(true).and_then(|_| {
            run(cargo().args(["run", "--release", "-p", "restyle-semantic-gallery"]))
        }),
        Some("test") => {
            stage(false).and_then(|_| run(cargo().args(["test", "--workspace"]).args(&args[1..])))
        }
        _ => Err(
            "usage: cargo xtask (stage [--release] | demo | gallery | test [cargo test args])"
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
