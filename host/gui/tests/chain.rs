//! The chain panel's file: a plan saved by the window (`Plan::to_toml`)
//! reads back as the same plan, and runs unchanged with `restyle run` and
//! `restyle batch`. Needs the staged plugins (`cargo xtask test`).

use std::path::{Path, PathBuf};
use std::process::Command;

use restyle_host::pipeline::{parse_pipeline, single_step};
use restyle_host::registry::Registry;

fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(Path::parent).unwrap().to_owned()
}

fn registry() -> Registry {
    let plugins = profile_dir().join("plugins");
    assert!(plugins.is_dir(), "run the tests with `cargo xtask test`");
    Registry::load_from(vec![plugins])
}

#[test]
fn a_saved_chain_reads_back_as_the_same_plan() {
    let reg = registry();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/samples/sportier.toml"),
    )
    .unwrap();
    let mut plan = parse_pipeline(&text, &reg).unwrap();
    assert_eq!(plan.name.as_deref(), Some("sportier"));
    // What the window does: toggle a step off, reorder, change a value.
    plan.steps[1].enabled = false;
    plan.steps.swap(0, 1);
    plan.steps[2]
        .params
        .0
        .insert("mesh_step".into(), serde_json::json!(12.0));
    let saved = plan.to_toml();
    let back = parse_pipeline(&saved, &reg).unwrap();
    assert_eq!(back, plan, "{saved}");
    assert!(saved.contains("enabled = false"));
}

#[test]
fn a_saved_chain_runs_unchanged_with_run_and_batch() {
    let reg = registry();
    let mut plan = single_step(&reg, "overlay", &[]).unwrap();
    plan.steps[0].enabled = false;
    plan.steps
        .extend(single_step(&reg, "warp", &[]).unwrap().steps);
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("chain.toml");
    std::fs::write(&toml, plan.to_toml()).unwrap();
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/samples");
    let restyle = profile_dir().join("restyle");
    let out = dir.path().join("out.png");
    let run = Command::new(&restyle)
        .arg("run")
        .arg(&toml)
        .arg(samples.join("skoda-hatchback-side.png"))
        .arg("--curves")
        .arg(samples.join("skoda-hatchback-side.curves.json"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(out.is_file());
    // The disabled overlay did not draw on the result: the warp alone
    // leaves the top-left corner (background) as it was.
    let img = image::open(&out).unwrap().to_rgb8();
    let src = image::open(samples.join("skoda-hatchback-side.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(img.get_pixel(2, 2), src.get_pixel(2, 2));
    let inputs = dir.path().join("in");
    std::fs::create_dir_all(&inputs).unwrap();
    std::fs::copy(
        samples.join("skoda-hatchback-side.png"),
        inputs.join("car.png"),
    )
    .unwrap();
    let batch = Command::new(&restyle)
        .arg("batch")
        .arg(&toml)
        .arg(&inputs)
        .arg("-o")
        .arg(dir.path().join("outs"))
        .output()
        .unwrap();
    assert!(
        batch.status.success(),
        "{}",
        String::from_utf8_lossy(&batch.stderr)
    );
    assert!(dir.path().join("outs/car.png").is_file());
}

#[test]
fn a_chain_with_a_declared_input_saves_and_reads_back() {
    let reg = registry();
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/samples");
    let sketch = samples.join("cartoon-sedan-sketch.png");
    let curves = samples.join("cartoon-sedan-sketch.curves.json");
    let args = [
        format!("sketch={}", sketch.display()),
        format!("sketch_curves={}", curves.display()),
    ];
    let plan = single_step(&reg, "sketch", &args).unwrap();
    assert_eq!(
        plan.steps[0].inputs[0].1.image.as_deref(),
        Some(sketch.as_path())
    );
    plan.check_inputs(&reg).unwrap();
    let saved = plan.to_toml();
    assert!(saved.contains("sketch_curves = "), "{saved}");
    assert_eq!(parse_pipeline(&saved, &reg).unwrap(), plan, "{saved}");
    // Without the sketch the plan is refused before any work, naming it.
    let bare = single_step(&reg, "sketch", &[]).unwrap();
    let e = bare.check_inputs(&reg).unwrap_err().to_string();
    assert!(e.contains("sketch=FILE"), "{e}");
}
