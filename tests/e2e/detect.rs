//! `restyle apply detect` on the bundled public-domain car, then `overlay`
//! of what it found; the negative case; templates listed.

use restyle_tests::*;

fn sample() -> std::path::PathBuf {
    repo_root().join("docs/samples/skoda-hatchback-side.png")
}

#[test]
fn detect_finds_the_wheels_and_lines_of_the_bundled_car_then_overlay_draws_them() {
    let s = Scratch::new();
    let (out, curves, drawn) = (
        s.file("detected.png"),
        s.file("detected.json"),
        s.file("drawn.png"),
    );
    let r = run(s
        .restyle(&[])
        .args(["apply", "detect"])
        .arg(sample())
        .arg("--save-curves")
        .arg(&curves)
        .arg("-o")
        .arg(&out)
        .arg(format!("debug={}", s.file("debug").display())));
    r.expect_code(0);
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&curves).unwrap()).unwrap();
    // Hand-checked ground truth (../shared/data/ground_truth.json), 1600 px
    // wide image: front wheel (360.1, 463.0) r 100.9, rear (1290.2, 473.6).
    let wheels = file["meta"]["wheels"].as_array().expect("meta.wheels");
    assert_eq!(wheels.len(), 2);
    for (w, (cx, cy, r)) in wheels
        .iter()
        .zip([(360.1, 463.0, 100.9), (1290.2, 473.6, 100.7)])
    {
        let (x, y, rr) = (
            w["cx"].as_f64().unwrap(),
            w["cy"].as_f64().unwrap(),
            w["r"].as_f64().unwrap(),
        );
        assert!(
            (x - cx).hypot(y - cy) < 0.02 * 1600.0,
            "wheel {w} vs ({cx}, {cy})"
        );
        assert!((rr - r).abs() < 0.1 * r, "radius {rr} vs {r}");
    }
    assert_eq!(file["meta"]["front_is"], "left");
    // Every car and motorcycle template was tried; the hatchback is the
    // car side view's.
    assert_eq!(file["meta"]["template"], "org.restyle.car-side");
    let ranking: Vec<&str> = file["meta"]["template_ranking"]
        .as_array()
        .expect("meta.template_ranking")
        .iter()
        .map(|t| t["id"].as_str().unwrap())
        .collect();
    assert_eq!(
        ranking,
        [
            "org.restyle.car-side",
            "org.restyle.car-pickup",
            "org.restyle.motorcycle-side"
        ]
    );
    assert!(file["meta"]["confidence"].as_f64().unwrap() >= 0.25);
    let labels: Vec<&str> = file["curves"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["label"].as_str().unwrap())
        .collect();
    for l in [
        "roof_line",
        "belt_line",
        "rocker_line",
        "wheel_arch_front",
        "wheel_arch_rear",
    ] {
        assert!(labels.contains(&l), "{l} in {labels:?}");
    }
    // The roof line runs along the top of the car: GT roof is at y ≈ 61–79.
    let roof = file["curves"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["label"] == "roof_line")
        .unwrap();
    let ys: Vec<f64> = roof["source"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_f64().unwrap())
        .collect();
    assert!(
        ys[0] < 130.0 && ys[ys.len() - 1] < 130.0,
        "roof ends {ys:?}"
    );
    let kp = &file["meta"]["keypoints"];
    assert!(kp["front_tip"].is_array() && kp["roof_front"].is_array());
    // One debug image per stage.
    for f in [
        "1-edges.png",
        "2-chains.png",
        "3-wheels.png",
        "4-quadrics.png",
        "5-registration.png",
        "6-curves.png",
    ] {
        assert!(s.file("debug").join(f).is_file(), "{f}");
    }
    // detect leaves the pixels alone; overlay then draws the curves.
    let before = image::open(sample()).unwrap().to_rgb8();
    assert_eq!(image::open(&out).unwrap().to_rgb8(), before);
    run(s
        .restyle(&[])
        .args(["apply", "overlay"])
        .arg(&out)
        .arg("--curves")
        .arg(&curves)
        .arg("-o")
        .arg(&drawn))
    .expect_code(0);
    let after = image::open(&drawn).unwrap().to_rgb8();
    let changed = before
        .pixels()
        .zip(after.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        changed > 5000,
        "overlay drew the detected curves ({changed} px)"
    );
}

#[test]
fn a_picture_without_a_car_gets_no_curves_and_a_warning() {
    let s = Scratch::new();
    let (input, out, curves) = (s.file("soft.png"), s.file("out.png"), s.file("c.json"));
    // A soft blob on a gradient: edges, but nothing like a car.
    image::ImageBuffer::from_fn(600, 400, |x, y| {
        let d = ((x as f64 - 300.0).powi(2) + (y as f64 - 150.0).powi(2)).sqrt();
        let v = if d < 90.0 { 60 } else { 120 + (x / 6) as u8 };
        image::Rgb([v, v / 2 + 40, 200 - v / 2])
    })
    .save(&input)
    .unwrap();
    let r = run(s
        .restyle(&[])
        .args(["apply", "detect"])
        .arg(&input)
        .arg("--save-curves")
        .arg(&curves)
        .arg("-o")
        .arg(&out));
    r.expect_code(0);
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&curves).unwrap()).unwrap();
    assert_eq!(file["curves"].as_array().map_or(0, Vec::len), 0, "{file}");
    assert!(file["meta"]["confidence"].as_f64().unwrap() < 0.25);
    assert!(
        r.stderr.contains("car") || r.stderr.contains("wheel"),
        "{}",
        r.stderr
    );
}

#[test]
fn templates_lists_the_cars_the_motorcycle_and_the_gas_cylinder_and_a_bad_template_is_named() {
    let s = Scratch::new();
    let r = run(s.restyle(&[]).args(["templates", "--json"]));
    r.expect_code(0);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let ids: Vec<&str> = v["templates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["id"].as_str().unwrap())
        .collect();
    assert!(
        ids.contains(&"org.restyle.car-side")
            && ids.contains(&"org.restyle.car-pickup")
            && ids.contains(&"org.restyle.gas-cylinder")
            && ids.contains(&"org.restyle.motorcycle-side"),
        "{ids:?}"
    );

    // A third party's broken template: listed as skipped, naming file and field.
    let extra = tempfile::tempdir().unwrap();
    std::fs::write(
        extra.path().join("acme-bottle.json"),
        r#"{"format": 1, "id": "com.acme.bottle", "version": "1", "kind": "bottle",
            "anchor": {"type": "box"}, "keypoints": {"a": [0, 0], "b": [1, 0]},
            "curves": [{"label": "top", "from": "a", "to": "b", "points": [[0, 0], [1, 0]]}]}"#,
    )
    .unwrap();
    let r = run(s
        .restyle(&[])
        .env("RESTYLE_TEMPLATE_PATH", extra.path())
        .args(["templates"]));
    r.expect_code(0);
    let all = format!("{}{}", r.stdout, r.stderr);
    assert!(
        all.contains("acme-bottle.json") && all.contains("curves[0]") && all.contains("3n + 1"),
        "{all}"
    );
}

#[test]
fn debug_images_are_written_by_the_host_with_the_outputs_and_never_over_an_input() {
    let s = Scratch::new();
    let dbg = s.file("stages");
    std::fs::create_dir_all(&dbg).unwrap();
    // The input itself is named like a stage image, in the debug folder.
    let input = dbg.join("1-edges.png");
    std::fs::copy(sample(), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let r = run(s
        .restyle(&[])
        .args(["apply", "detect"])
        .arg(&input)
        .arg("-o")
        .arg(s.file("out.png"))
        .arg(format!("debug={}", dbg.display())));
    r.expect_code(2).expect_refused_over_input("1-edges.png");
    assert_eq!(
        std::fs::read(&input).unwrap(),
        before,
        "the input is intact"
    );
    // All or none: neither the result nor the other stage images exist.
    assert!(!s.file("out.png").exists());
    assert_eq!(listing(&dbg), ["1-edges.png"]);
}
