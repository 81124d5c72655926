//! `restyle apply`: the overlay filter end to end, parameters, bad input.

use restyle_tests::*;

fn pixel16(img: &image::DynamicImage, x: u32, y: u32) -> [u16; 4] {
    img.as_rgba16().expect("16-bit RGBA").get_pixel(x, y).0
}

#[test]
fn overlay_on_8_bit_png_changes_curve_pixels_only() {
    let s = Scratch::new();
    let (input, curves, out) = (s.file("in.png"), s.file("c.json"), s.file("out.png"));
    write_rgb8(&input, [200, 200, 200]);
    std::fs::write(&curves, CURVES).unwrap();
    let r = run(s
        .restyle(&[])
        .arg("apply")
        .arg("overlay")
        .arg(&input)
        .arg("--curves")
        .arg(&curves)
        .arg("-o")
        .arg(&out)
        .arg("control_polygon=false"));
    r.expect_code(0);
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (120, 80));
    let rgb = img.as_rgb8().expect("still 8-bit RGB");
    let on_source = rgb.get_pixel(60, 40).0;
    assert!(
        on_source[2] > on_source[0] + 60,
        "blue source stroke: {on_source:?}"
    );
    let on_target = rgb.get_pixel(60, 25).0;
    assert!(
        on_target[1] > on_target[2] + 60,
        "green target stroke: {on_target:?}"
    );
    assert_eq!(
        rgb.get_pixel(5, 75).0,
        [200, 200, 200],
        "far pixel untouched"
    );
    assert_eq!(
        rgb.get_pixel(115, 5).0,
        [200, 200, 200],
        "far pixel untouched"
    );
}

#[test]
fn overlay_on_16_bit_rgba_keeps_depth_and_far_pixels_exactly() {
    let s = Scratch::new();
    let (input, curves, out) = (s.file("in16.png"), s.file("c.json"), s.file("out16.png"));
    write_rgba16(&input);
    std::fs::write(&curves, CURVES).unwrap();
    let r = run(s
        .restyle(&[])
        .arg("apply")
        .arg("overlay")
        .arg(&input)
        .arg("--curves")
        .arg(&curves)
        .arg("-o")
        .arg(&out));
    r.expect_code(0);
    let before = image::open(&input).unwrap();
    let after = image::open(&out).unwrap();
    assert_eq!(after.color(), image::ColorType::Rgba16);
    assert_eq!((after.width(), after.height()), (120, 80));
    assert_ne!(pixel16(&after, 60, 40), pixel16(&before, 60, 40));
    for (x, y) in [(2, 2), (117, 77), (60, 70), (5, 40)] {
        assert_eq!(
            pixel16(&after, x, y),
            pixel16(&before, x, y),
            "pixel {x},{y}"
        );
    }
}

#[test]
fn save_curves_round_trips_unknown_fields() {
    let s = Scratch::new();
    let (input, curves, out, saved) = (
        s.file("in.png"),
        s.file("c.json"),
        s.file("out.png"),
        s.file("saved.json"),
    );
    write_rgb8(&input, [0, 0, 0]);
    std::fs::write(&curves, CURVES).unwrap();
    run(s
        .restyle(&[])
        .arg("apply")
        .arg("overlay")
        .arg(&input)
        .arg("--curves")
        .arg(&curves)
        .arg("--save-curves")
        .arg(&saved)
        .arg("-o")
        .arg(&out))
    .expect_code(0);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&saved).unwrap()).unwrap();
    assert_eq!(v["generator"], "test");
    assert_eq!(v["curves"][0]["from_the_future"]["keep"], true);
    assert_eq!(v["curves"][0]["label"], "belt_line");
}

#[test]
fn filter_help_is_generated_from_the_descriptor() {
    let s = Scratch::new();
    let r = run(s.restyle(&[]).args(["apply", "overlay", "--help"]));
    r.expect_code(0);
    assert!(r.stdout.contains("line_width=<number>"), "{}", r.stdout);
    assert!(
        r.stdout.contains("range 0 to 100 px, default 0"),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains("target: Target only"), "{}", r.stdout);
}

#[test]
fn unknown_key_and_out_of_range_list_the_valid_keys() {
    let s = Scratch::new();
    let input = s.file("in.png");
    write_rgb8(&input, [1, 2, 3]);
    let out = s.file("out.png");
    for (arg, expect) in [
        ("widht=3", "unknown parameter \"widht\""),
        (
            "line_width=500",
            "500 is out of range: expected 0 to 100 px",
        ),
        ("show=all", "expected one of both | source | target"),
    ] {
        let r = run(s
            .restyle(&[])
            .arg("apply")
            .arg("overlay")
            .arg(&input)
            .arg("-o")
            .arg(&out)
            .arg(arg));
        assert_eq!(r.code, 2, "{arg}: {}", r.stderr);
        assert!(r.stderr.contains(expect), "{arg}: {}", r.stderr);
        assert!(
            r.stderr
                .contains("line_width (float 0 to 100 px, default 0)"),
            "{}",
            r.stderr
        );
        assert!(!out.exists());
    }
}

#[test]
fn corrupt_image_fails_naming_the_file_and_writes_nothing() {
    let s = Scratch::new();
    let input = s.file("broken.png");
    std::fs::write(&input, b"\x89PNG\r\n\x1a\n\0\0\0\rIHDRgarbage").unwrap();
    let out = s.file("out.png");
    let r = run(s
        .restyle(&[])
        .arg("apply")
        .arg("overlay")
        .arg(&input)
        .arg("-o")
        .arg(&out));
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("broken.png") && r.stderr.contains("cannot read image"),
        "{}",
        r.stderr
    );
    assert_eq!(listing(s.dir()), ["broken.png"]);
}

#[test]
fn truncated_curves_file_fails_with_position_and_writes_nothing() {
    let s = Scratch::new();
    let (input, curves, out) = (s.file("in.png"), s.file("cut.json"), s.file("out.png"));
    write_rgb8(&input, [9, 9, 9]);
    std::fs::write(&curves, &CURVES[..CURVES.len() / 2]).unwrap();
    let r = run(s
        .restyle(&[])
        .arg("apply")
        .arg("overlay")
        .arg(&input)
        .arg("--curves")
        .arg(&curves)
        .arg("-o")
        .arg(&out));
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("cut.json") && r.stderr.contains("line"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
}

#[test]
fn bad_control_point_count_names_the_curve() {
    let s = Scratch::new();
    let (input, curves, out) = (s.file("in.png"), s.file("c.json"), s.file("out.png"));
    write_rgb8(&input, [9, 9, 9]);
    std::fs::write(
        &curves,
        r#"{"curves":[{"id":"roof","source":[[0,0],[1,1],[2,2],[3,3],[4,4]]}]}"#,
    )
    .unwrap();
    let r = run(s
        .restyle(&[])
        .arg("apply")
        .arg("overlay")
        .arg(&input)
        .arg("--curves")
        .arg(&curves)
        .arg("-o")
        .arg(&out));
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("curve \"roof\"") && r.stderr.contains("3n + 1"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
}

#[test]
fn output_over_input_is_refused() {
    let s = Scratch::new();
    let input = s.file("in.png");
    write_rgb8(&input, [50, 60, 70]);
    let before = std::fs::read(&input).unwrap();
    let same = s.file(".").join("in.png");
    let r = run(s
        .restyle(&[])
        .arg("apply")
        .arg("overlay")
        .arg(&input)
        .arg("-o")
        .arg(&same));
    assert_ne!(r.code, 0);
    assert!(r.stderr.contains("over an input"), "{}", r.stderr);
    assert_eq!(std::fs::read(&input).unwrap(), before);
    // A hard link is the input under another name: refused by identity.
    #[cfg(unix)]
    {
        let link = s.file("link.png");
        std::fs::hard_link(&input, &link).unwrap();
        let r = run(s
            .restyle(&[])
            .arg("apply")
            .arg("overlay")
            .arg(&input)
            .arg("-o")
            .arg(&link));
        assert_ne!(r.code, 0);
        assert!(r.stderr.contains("over an input"), "{}", r.stderr);
        assert_eq!(std::fs::read(&input).unwrap(), before);
    }
}

#[test]
fn panicking_filter_is_an_error_not_a_crash() {
    let s = Scratch::new();
    let input = s.file("in.png");
    write_rgb8(&input, [0, 0, 0]);
    let out = s.file("out.png");
    let r = run(s
        .restyle(&[&fixture_plugins()])
        .args(["apply", "test.panic"])
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .arg("always=true"));
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(r.stderr.contains("filter \"test.panic\""), "{}", r.stderr);
    assert!(
        r.stderr
            .contains("plugin panicked: test.panic was asked to panic"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
}

#[test]
fn plugin_guide_example_loads_and_runs() {
    let s = Scratch::new();
    let input = s.file("in.png");
    write_rgb8(&input, [10, 100, 250]);
    let out = s.file("inv.png");
    run(s
        .restyle(&[&fixture_plugins()])
        .args(["apply", "acme.invert"])
        .arg(&input)
        .arg("-o")
        .arg(&out))
    .expect_code(0);
    let img = image::open(&out).unwrap();
    assert_eq!(img.as_rgb8().unwrap().get_pixel(3, 3).0, [245, 155, 5]);
}

#[test]
fn bundled_sample_overlay() {
    let s = Scratch::new();
    let samples = repo_root().join("docs/samples");
    let out = s.file("skoda.png");
    run(s
        .restyle(&[])
        .arg("apply")
        .arg("overlay")
        .arg(samples.join("skoda-hatchback-side.png"))
        .arg("--curves")
        .arg(samples.join("skoda-hatchback-side.curves.json"))
        .arg("-o")
        .arg(&out))
    .expect_code(0);
    let a = image::open(samples.join("skoda-hatchback-side.png"))
        .unwrap()
        .to_rgb8();
    let b = image::open(&out).unwrap().to_rgb8();
    assert_eq!(a.dimensions(), b.dimensions());
    let changed = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    // Strokes cover a few percent of the picture, not none and not all.
    let frac = changed as f64 / (a.width() * a.height()) as f64;
    assert!(frac > 0.002 && frac < 0.1, "changed fraction {frac}");
}

#[test]
fn the_pictures_resolution_reaches_the_output_in_every_format_that_holds_it() {
    use restyle_host::density::{Density, png_with_density};
    let s = Scratch::new();
    let samples = repo_root().join("docs/samples");
    let bytes = std::fs::read(samples.join("skoda-hatchback-side.png")).unwrap();
    let input = s.file("car.png");
    std::fs::write(
        &input,
        png_with_density(bytes, Density { x: 240.0, y: 240.0 }),
    )
    .unwrap();
    for name in ["out.png", "out.jpg", "out.tif", "out.webp"] {
        let out = s.file(name);
        let r = run(s
            .restyle(&[])
            .args(["apply", "overlay"])
            .arg(&input)
            .arg("--curves")
            .arg(samples.join("skoda-hatchback-side.curves.json"))
            .arg("-o")
            .arg(&out));
        r.expect_code(0);
        let (_, meta) = restyle_host::imageio::read_image_with_metadata(&out).unwrap();
        if name == "out.webp" {
            assert_eq!(meta.density, None);
            assert!(
                r.stderr.contains("resolution (240 dpi) dropped"),
                "{}",
                r.stderr
            );
        } else {
            assert_eq!(meta.density, Some(Density { x: 240.0, y: 240.0 }), "{name}");
        }
    }
}

/// `restyle` run through `sh` with this umask, with the scratch's
/// environment.
fn with_umask(s: &Scratch, umask: &str) -> std::process::Command {
    let base = s.restyle(&[]);
    let mut c = std::process::Command::new("sh");
    c.arg("-c")
        .arg(format!("umask {umask} && exec \"$0\" \"$@\""))
        .arg(base.get_program());
    for (k, v) in base.get_envs() {
        match v {
            Some(v) => c.env(k, v),
            None => c.env_remove(k),
        };
    }
    c
}

#[cfg(unix)]
#[test]
fn outputs_get_the_mode_the_umask_gives_a_new_file() {
    use std::os::unix::fs::PermissionsExt;
    let s = Scratch::new();
    let (input, curves) = (s.file("in.png"), s.file("c.json"));
    write_rgb8(&input, [200, 200, 200]);
    std::fs::write(&curves, CURVES).unwrap();
    for (umask, mode) in [("022", 0o644), ("077", 0o600), ("002", 0o664)] {
        let (out, saved) = (s.file("out.png"), s.file("out.json"));
        run(with_umask(&s, umask)
            .args(["apply", "overlay"])
            .arg(&input)
            .arg("--curves")
            .arg(&curves)
            .arg("-o")
            .arg(&out)
            .arg("--save-curves")
            .arg(&saved))
        .expect_code(0);
        for p in [&out, &saved] {
            let m = std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
            assert_eq!(m, mode, "umask {umask}: {} is {m:o}", p.display());
        }
        // No temp file is left next to them.
        assert!(
            listing(s.dir()).iter().all(|n| !n.ends_with(".tmp")),
            "{:?}",
            listing(s.dir())
        );
    }
}
