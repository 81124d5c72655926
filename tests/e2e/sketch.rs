//! `sketch` through the real host: the declared input on the command line,
//! in `--help` and `plugins --json`, in a pipeline file with relative
//! paths, shared by a batch; and the errors before any work.

use std::path::Path;

use image::{ImageBuffer, Rgb};
use restyle_tests::*;
use serde_json::json;

/// A closed box outline of four labelled curves, scaled and shifted.
fn curves(scale: f64, dx: f64, dy: f64) -> serde_json::Value {
    let p = |x: f64, y: f64| json!([x * scale + dx, y * scale + dy]);
    let line = |a: (f64, f64), b: (f64, f64)| {
        let at = |t: f64| p(a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
        json!([at(0.0), at(1.0 / 3.0), at(2.0 / 3.0), at(1.0)])
    };
    json!({ "curves": [
        {"id": "t", "label": "top", "source": line((30.0, 30.0), (130.0, 30.0))},
        {"id": "r", "label": "rear", "source": line((130.0, 30.0), (130.0, 70.0))},
        {"id": "b", "label": "bottom", "source": line((130.0, 70.0), (30.0, 70.0))},
        {"id": "f", "label": "front", "source": line((30.0, 70.0), (30.0, 30.0))},
    ], "meta": {"from": "test"}})
}

/// The rendering (160×100, a blue box on white) and the sketch (200×130,
/// cream paper with a black box outline 1.2× larger), with their curves.
fn pair(dir: &Path) {
    ImageBuffer::from_fn(160, 100, |x, y| {
        if (30..130).contains(&x) && (30..70).contains(&y) {
            Rgb([40u8, 60, 200])
        } else {
            Rgb([255, 255, 255])
        }
    })
    .save(dir.join("render.png"))
    .unwrap();
    ImageBuffer::from_fn(200, 130, |x, y| {
        let (x, y) = (x as f64 + 0.5, y as f64 + 0.5);
        let on = |v: f64, a: f64| (v - a).abs() < 1.5;
        let inside_x = (46.0..166.0).contains(&x);
        let inside_y = (46.0..94.0).contains(&y);
        if (inside_x && (on(y, 46.0) || on(y, 94.0))) || (inside_y && (on(x, 46.0) || on(x, 166.0)))
        {
            Rgb([0u8, 0, 0])
        } else {
            Rgb([250, 245, 230])
        }
    })
    .save(dir.join("sketch.png"))
    .unwrap();
    std::fs::write(dir.join("render.json"), curves(1.0, 0.0, 0.0).to_string()).unwrap();
    std::fs::write(dir.join("sketch.json"), curves(1.2, 10.0, 10.0).to_string()).unwrap();
}

#[test]
fn help_and_listing_show_the_declared_input_and_old_plugins_still_load() {
    let s = Scratch::new();
    let r = run(s.restyle(&[]).args(["apply", "sketch", "--help"]));
    r.expect_code(0);
    assert!(
        r.stdout.contains("sketch=<path>") && r.stdout.contains("sketch_curves=<path>"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains("sketch=FILE sketch_curves=FILE"),
        "{}",
        r.stdout
    );
    let r = run(s.restyle(&[&fixture_plugins()]).args(["plugins", "--json"]));
    r.expect_code(0);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let filters: Vec<&serde_json::Value> = v["plugins"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|p| p["filters"].as_array().unwrap())
        .collect();
    let sketch = filters
        .iter()
        .find(|f| f["id"] == "sketch")
        .expect("sketch listed");
    assert_eq!(sketch["inputs"][0]["id"], "sketch");
    assert_eq!(sketch["inputs"][0]["required"], true);
    assert_eq!(sketch["inputs"][0]["curves"], "required");
    // The example plugin declares no inputs (its JSON has no "inputs", as a
    // plugin built before inputs existed): it loads and lists without any.
    let invert = filters
        .iter()
        .find(|f| f["id"] == "acme.invert")
        .expect("old-style plugin loaded");
    assert!(invert.get("inputs").is_none());
    let text = run(s.restyle(&[]).arg("plugins")).stdout;
    assert!(text.contains("input sketch (required)"), "{text}");
}

#[test]
fn apply_maps_the_rendering_onto_the_sketch() {
    let s = Scratch::new();
    pair(s.dir());
    let r = run(s
        .restyle(&[])
        .current_dir(s.dir())
        .args(["apply", "sketch", "render.png", "-o", "out.png"])
        .args(["--curves", "render.json", "--save-curves", "out.json"])
        .args(["sketch=sketch.png", "sketch_curves=sketch.json"]));
    r.expect_code(0);
    let out = image::open(s.file("out.png")).unwrap().to_rgb8();
    assert_eq!(out.dimensions(), (200, 130));
    // Inside the box: the rendering's blue; outside: the sketch's paper;
    // on the sketch's outline: its black stroke (lines=multiply).
    assert_eq!(out.get_pixel(100, 70).0, [40, 60, 200]);
    assert_eq!(out.get_pixel(10, 10).0, [250, 245, 230]);
    assert_eq!(out.get_pixel(100, 46).0, [0, 0, 0]);
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(s.file("out.json")).unwrap()).unwrap();
    let fit = &saved["meta"]["sketch"]["fit"];
    assert!((fit["scale"].as_f64().unwrap() - 1.2).abs() < 1e-3, "{fit}");
    assert_eq!(saved["meta"]["from"], "test", "the sketch's meta carried");
    assert_eq!(saved["curves"][0]["source"][0], json!([46.0, 46.0]));
}

#[test]
fn inputs_missing_unreadable_or_mismatched_are_refused_before_work() {
    let s = Scratch::new();
    pair(s.dir());
    let apply = |extra: &[&str]| {
        run(s
            .restyle(&[])
            .current_dir(s.dir())
            .args([
                "apply",
                "sketch",
                "render.png",
                "-o",
                "out.png",
                "--curves",
                "render.json",
            ])
            .args(extra))
    };
    let r = apply(&[]);
    r.expect_code(2);
    assert!(
        r.stderr.contains("needs the input \"sketch\"") && r.stderr.contains("sketch=FILE"),
        "{}",
        r.stderr
    );
    let r = apply(&["sketch=sketch.png"]);
    r.expect_code(2);
    assert!(r.stderr.contains("sketch_curves=FILE"), "{}", r.stderr);
    let r = apply(&["sketch=nope.png", "sketch_curves=sketch.json"]);
    r.expect_code(1);
    assert!(r.stderr.contains("nope.png"), "{}", r.stderr);
    // Curves made for another, larger picture.
    std::fs::write(s.file("big.json"), curves(1.0, 900.0, 0.0).to_string()).unwrap();
    let r = apply(&["sketch=sketch.png", "sketch_curves=big.json"]);
    r.expect_code(1);
    assert!(
        r.stderr.contains("big.json") && r.stderr.contains("wholly outside"),
        "{}",
        r.stderr
    );
    // The output may not be the sketch itself.
    let r = run(s
        .restyle(&[])
        .current_dir(s.dir())
        .args([
            "apply",
            "sketch",
            "render.png",
            "-o",
            "sketch.png",
            "--curves",
            "render.json",
        ])
        .args(["sketch=sketch.png", "sketch_curves=sketch.json"]));
    r.expect_code(2);
    assert!(r.stderr.contains("over an input"), "{}", r.stderr);
    assert!(!s.file("out.png").exists());
}

#[test]
fn pipeline_paths_are_relative_to_the_file_and_batch_shares_one_sketch() {
    let s = Scratch::new();
    let studio = s.file("studio");
    std::fs::create_dir_all(&studio).unwrap();
    pair(&studio);
    std::fs::write(
        studio.join("dress.toml"),
        "[[step]]\nfilter = \"sketch\"\nsketch = \"sketch.png\"\nsketch_curves = \"sketch.json\"\nlines = \"none\"\n",
    )
    .unwrap();
    // Run from elsewhere: the pipeline's paths are its own folder's.
    let r = run(s
        .restyle(&[])
        .current_dir(s.home())
        .arg("run")
        .arg(studio.join("dress.toml"))
        .arg(studio.join("render.png"))
        .arg("--curves")
        .arg(studio.join("render.json"))
        .arg("-o")
        .arg(s.file("out.png")));
    r.expect_code(0);
    let out = image::open(s.file("out.png")).unwrap().to_rgb8();
    assert_eq!(out.dimensions(), (200, 130));
    // lines = none: the stroke shows the rendering's blue (blended with
    // its white background at the box's very edge).
    let p = out.get_pixel(100, 46).0;
    assert!(p[2] > 180 && p[0] < 100, "{p:?}");

    // A batch of two renderings onto one sketch given on the command line
    // (over the pipeline's), curves from a folder.
    let (ins, cdir) = (s.file("in"), s.file("curves"));
    std::fs::create_dir_all(&ins).unwrap();
    std::fs::create_dir_all(&cdir).unwrap();
    for n in ["a", "b"] {
        std::fs::copy(studio.join("render.png"), ins.join(format!("{n}.png"))).unwrap();
        std::fs::copy(
            studio.join("render.json"),
            cdir.join(format!("{n}.curves.json")),
        )
        .unwrap();
    }
    std::fs::write(studio.join("bare.toml"), "[[step]]\nfilter = \"sketch\"\n").unwrap();
    let batch = |extra: &[&str]| {
        run(s
            .restyle(&[])
            .arg("batch")
            .arg(studio.join("bare.toml"))
            .arg(&ins)
            .arg("-o")
            .arg(s.file("outs"))
            .arg("--curves-dir")
            .arg(&cdir)
            .args(extra))
    };
    let r = batch(&[]);
    r.expect_code(2);
    assert!(r.stderr.contains("sketch=FILE"), "{}", r.stderr);
    assert!(!s.file("outs").exists(), "nothing started");
    let sk = format!("sketch={}", studio.join("sketch.png").display());
    let sc = format!("sketch_curves={}", studio.join("sketch.json").display());
    let r = batch(&["--input", &sk, "--input", &sc]);
    r.expect_code(0);
    assert_eq!(listing(&s.file("outs")), ["a.png", "b.png"]);
    let r = batch(&["--input", "colour=x.png"]);
    r.expect_code(2);
    assert!(
        r.stderr
            .contains("no step of this pipeline takes an input \"colour\""),
        "{}",
        r.stderr
    );
}
