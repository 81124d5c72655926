//! Build tasks, run as `cargo xtask <task>` (an alias in `.cargo/config.toml`).
//!
//! - `stage [--release]`: build the host and every plugin under `plugins/`,
//!   then copy the plugin libraries to `target/<profile>/plugins/` and the
//!   templates to `target/<profile>/templates/`, where `restyle` finds them
//!   next to its executable. Test fixture plugins go to
//!   `target/<profile>/test-plugins/`, which the host never searches.
//! - `demo`: stage a release build and run the README's main job: warp the
//!   bundled car so its roof line drops, with an overlay view before and after.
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
    let curves = samples.join("skoda-hatchback-side.curves.json");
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
    let before = demo.join("before-overlay.png");
    let warped = demo.join("warped.png");
    let warped_curves = demo.join("warped.curves.json");
    let after = demo.join("after-overlay.png");
    overlay(&image, &curves, &[], &before)?;
    run(restyle()
        .arg("-v")
        .arg("apply")
        .arg("warp")
        .arg(&image)
        .arg("--curves")
        .arg(&curves)
        .arg("--save-curves")
        .arg(&warped_curves)
        .arg("-o")
        .arg(&warped))?;
    overlay(&warped, &warped_curves, &[], &after)?;
    // Detection on the same photo: the curves it finds, drawn.
    let detected = demo.join("detected.png");
    let detected_curves = demo.join("detected.curves.json");
    let detected_overlay = demo.join("detected-overlay.png");
    run(restyle()
        .arg("apply")
        .arg("detect")
        .arg(&image)
        .arg("--save-curves")
        .arg(&detected_curves)
        .arg("-o")
        .arg(&detected))?;
    overlay(
        &detected,
        &detected_curves,
        &["show=source"],
        &detected_overlay,
    )?;
    println!("before, with its curves:  {}", before.display());
    println!("warped (roof lowered):    {}", warped.display());
    println!("after, with its curves:   {}", after.display());
    println!(
        "detected character lines: {} ({})",
        detected_overlay.display(),
        detected_curves.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("stage") => stage(args.iter().any(|a| a == "--release")).map(|_| ()),
        Some("demo") => demo(),
        Some("test") => {
            stage(false).and_then(|_| run(cargo().args(["test", "--workspace"]).args(&args[1..])))
        }
        _ => Err("usage: cargo xtask (stage [--release] | demo | test [cargo test args])".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
