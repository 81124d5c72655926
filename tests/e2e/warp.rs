//! `restyle apply warp` and a pipeline `overlay → warp`, end to end.

use restyle_tests::*;

/// A 200×120 16-bit RGBA image with a horizontal dark line at y = 60.
fn write_line_image(path: &std::path::Path) {
    image::ImageBuffer::from_fn(200, 120, |_, y| {
        if (58..=62).contains(&y) {
            image::Rgba([1000u16, 1000, 1000, 65535])
        } else {
            image::Rgba([60000u16, 60000, 60000, 65535])
        }
    })
    .save(path)
    .unwrap();
}

const LINE: &str = r#"{"curves": [
  {"id": "line", "label": "belt_line",
   "source": [[20, 60.5], [80, 60.5], [120, 60.5], [180, 60.5]],
   "target": [[20, 60.5], [80, 40.5], [120, 40.5], [180, 60.5]]}
]}"#;

fn dark(img: &image::ImageBuffer<image::Rgba<u16>, Vec<u16>>, x: u32, y: u32) -> bool {
    img.get_pixel(x, y).0[0] < 20000
}

#[test]
fn apply_warp_moves_the_line_onto_its_target() {
    let s = Scratch::new();
    let (input, curves, out, saved) = (
        s.file("in.png"),
        s.file("c.json"),
        s.file("out.png"),
        s.file("out.json"),
    );
    write_line_image(&input);
    std::fs::write(&curves, LINE).unwrap();
    let r = run(s
        .restyle(&[])
        .args(["apply", "warp"])
        .arg(&input)
        .arg("--curves")
        .arg(&curves)
        .arg("--save-curves")
        .arg(&saved)
        .arg("-o")
        .arg(&out));
    r.expect_code(0);
    let img = image::open(&out).unwrap();
    assert_eq!(img.color(), image::ColorType::Rgba16);
    let img = img.to_rgba16();
    // The middle of the target curve: y = 40.5 + (the curve's bulge) ≈ 45.5.
    let y_mid = 45;
    assert!(dark(&img, 100, y_mid), "line moved up to its target");
    assert!(!dark(&img, 100, 60), "old position is background now");
    assert!(dark(&img, 20, 60) && dark(&img, 180, 60), "endpoints stay");
    assert!(!dark(&img, 5, 5) && !dark(&img, 195, 115));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&saved).unwrap()).unwrap();
    assert_eq!(v["meta"]["folds"]["cells"], 0);
    assert_eq!(v["curves"][0]["source"][1][1], 40.5, "source became target");
    assert!(v["curves"][0].get("target").is_none());
}

#[test]
fn pipeline_overlay_then_warp() {
    let s = Scratch::new();
    let (input, curves, out, pipe) = (
        s.file("in.png"),
        s.file("c.json"),
        s.file("out.png"),
        s.file("p.toml"),
    );
    write_line_image(&input);
    std::fs::write(&curves, LINE).unwrap();
    std::fs::write(
        &pipe,
        "[[step]]\nfilter = \"overlay\"\nshow = \"source\"\ncontrol_polygon = false\nline_width = 3\n\n\
         [[step]]\nfilter = \"warp\"\nsmoothness = \"biharmonic\"\ninterpolation = \"bicubic\"\n",
    )
    .unwrap();
    run(s
        .restyle(&[])
        .arg("run")
        .arg(&pipe)
        .arg(&input)
        .arg("--curves")
        .arg(&curves)
        .arg("-o")
        .arg(&out))
    .expect_code(0);
    let img = image::open(&out).unwrap().to_rgba16();
    // The blue overlay stroke drawn on the source curve was carried by the
    // warp to the target curve.
    let p = img.get_pixel(100, 45).0;
    assert!(p[2] > p[0] + 10000, "blue stroke at the target: {p:?}");
}

#[test]
fn bad_warp_parameter_lists_the_choices() {
    let s = Scratch::new();
    let input = s.file("in.png");
    write_line_image(&input);
    let r = run(s
        .restyle(&[])
        .args(["apply", "warp"])
        .arg(&input)
        .arg("-o")
        .arg(s.file("o.png"))
        .arg("solver=fast"));
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("expected one of restyle | paper"),
        "{}",
        r.stderr
    );
}

/// `restyle apply warp IN [--curves C] -o OUT [extra]`.
fn apply_warp(
    s: &Scratch,
    input: &std::path::Path,
    curves: Option<&std::path::Path>,
    out: &std::path::Path,
    extra: &[&str],
) -> Run {
    let mut c = s.restyle(&[]);
    c.args(["apply", "warp"]).arg(input);
    if let Some(curves) = curves {
        c.arg("--curves").arg(curves);
    }
    run(c.arg("-o").arg(out).args(extra))
}

#[test]
fn a_point_far_outside_the_image_is_refused_naming_file_curve_and_limit() {
    // 1e308 once made the warp loop forever; 1e7 took 38 s and 1.4 GB.
    let s = Scratch::new();
    let (input, curves, out) = (s.file("in.png"), s.file("far.json"), s.file("out.png"));
    write_line_image(&input);
    for far in ["1e308", "1e7", "-4000"] {
        std::fs::write(&curves, LINE.replace("[80, 40.5]", &format!("[80, {far}]"))).unwrap();
        let r = apply_warp(&s, &input, Some(&curves), &out, &[]);
        assert_ne!(r.code, 0, "{far}");
        assert!(
            r.stderr.contains("far.json")
                && r.stderr.contains("\"line\"")
                && r.stderr.contains("target")
                && r.stderr.contains("at most 16"),
            "{far}: {}",
            r.stderr
        );
        assert!(!out.exists());
    }
    // 16 image sizes out (200 px × 16) is still accepted.
    std::fs::write(&curves, LINE.replace("[80, 40.5]", "[80, -3000]")).unwrap();
    apply_warp(&s, &input, Some(&curves), &out, &[]).expect_code(0);
}

#[test]
fn warp_with_nothing_to_move_says_so() {
    let s = Scratch::new();
    let (input, curves, out) = (s.file("in.png"), s.file("c.json"), s.file("out.png"));
    write_line_image(&input);
    let r = apply_warp(&s, &input, None, &out, &[]);
    r.expect_code(0);
    assert!(r.stderr.contains("no curves"), "{}", r.stderr);
    std::fs::write(&curves, r#"{"curves": [{"id": "a", "source": [[20, 60.5], [80, 60.5], [120, 60.5], [180, 60.5]]}]}"#).unwrap();
    let r = apply_warp(&s, &input, Some(&curves), &out, &[]);
    r.expect_code(0);
    assert!(r.stderr.contains("nothing to move"), "{}", r.stderr);
    // A step under a pixel is taken as one pixel, not refused inside the plugin.
    apply_warp(&s, &input, Some(&curves), &out, &["mesh_step=0.5"]).expect_code(0);
}
