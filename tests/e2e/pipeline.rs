//! `restyle run`: pipelines checked before work, steps chained in order.

use restyle_tests::*;

#[test]
fn two_step_pipeline_runs_in_order() {
    let s = Scratch::new();
    let (input, curves, out, pipe) = (
        s.file("in.png"),
        s.file("c.json"),
        s.file("out.png"),
        s.file("p.toml"),
    );
    write_rgb8(&input, [255, 255, 255]);
    std::fs::write(&curves, CURVES).unwrap();
    std::fs::write(
        &pipe,
        "[[step]]\nfilter = \"overlay\"\ncontrol_polygon = false\nline_width = 3\n\n\
        [[step]]\nfilter = \"acme.invert\"\namount = 1.0\n",
    )
    .unwrap();
    run(s
        .restyle(&[&fixture_plugins()])
        .arg("run")
        .arg(&pipe)
        .arg(&input)
        .arg("--curves")
        .arg(&curves)
        .arg("-o")
        .arg(&out))
    .expect_code(0);
    let img = image::open(&out).unwrap().to_rgb8();
    // White inverted is black far from the curve; the blue stroke inverts to yellowish.
    assert_eq!(img.get_pixel(5, 75).0, [0, 0, 0]);
    let p = img.get_pixel(60, 40).0;
    assert!(
        p[0] > 150 && p[1] > 100 && p[2] < 80,
        "inverted blue stroke: {p:?}"
    );
}

#[test]
fn unknown_key_names_step_key_and_file_before_any_work() {
    let s = Scratch::new();
    let (input, out, pipe) = (s.file("in.png"), s.file("out.png"), s.file("bad.toml"));
    write_rgb8(&input, [1, 1, 1]);
    std::fs::write(
        &pipe,
        "[[step]]\nfilter = \"overlay\"\n\n[[step]]\nfilter = \"overlay\"\nthickness = 2\n",
    )
    .unwrap();
    let r = run(s
        .restyle(&[])
        .arg("run")
        .arg(&pipe)
        .arg(&input)
        .arg("-o")
        .arg(&out));
    // A pipeline mistake is a usage mistake: exit 2, like an unknown key=value.
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("bad.toml"), "{}", r.stderr);
    assert!(r.stderr.contains("step 2"), "{}", r.stderr);
    assert!(r.stderr.contains("\"thickness\""), "{}", r.stderr);
    assert!(r.stderr.contains("line_width (float"), "{}", r.stderr);
    assert!(!out.exists());
}

#[test]
fn wrong_type_unknown_filter_and_syntax_errors() {
    let s = Scratch::new();
    let (input, out) = (s.file("in.png"), s.file("out.png"));
    write_rgb8(&input, [1, 1, 1]);
    for (text, expect) in [
        (
            "[[step]]\nfilter = \"overlay\"\nline_width = \"wide\"\n",
            "step 1 (overlay), key \"line_width\"",
        ),
        (
            "[[step]]\nfilter = \"sharpen\"\n",
            "step 1: unknown filter \"sharpen\"",
        ),
        (
            "[[step]]\nline_width = 2\n",
            "step 1: missing key \"filter\"",
        ),
        ("[[step]\nfilter = \"overlay\"\n", "line 1"),
        ("", "no steps"),
    ] {
        let pipe = s.file("p.toml");
        std::fs::write(&pipe, text).unwrap();
        let r = run(s
            .restyle(&[])
            .arg("run")
            .arg(&pipe)
            .arg(&input)
            .arg("-o")
            .arg(&out));
        assert_eq!(r.code, 2, "{text}: {}", r.stderr);
        assert!(
            r.stderr.contains("p.toml") && r.stderr.contains(expect),
            "{text}: {}",
            r.stderr
        );
        assert!(!out.exists());
    }
}

#[test]
fn a_byte_order_mark_is_accepted_in_pipeline_and_curves_files() {
    let s = Scratch::new();
    let (input, curves, out, pipe) = (
        s.file("in.png"),
        s.file("c.json"),
        s.file("out.png"),
        s.file("p.toml"),
    );
    write_rgb8(&input, [255, 255, 255]);
    std::fs::write(&curves, format!("\u{feff}{CURVES}")).unwrap();
    std::fs::write(&pipe, "\u{feff}[[step]]\nfilter = \"overlay\"\n").unwrap();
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
    assert_ne!(
        image::open(&out).unwrap().to_rgb8().get_pixel(60, 40).0,
        [255, 255, 255]
    );
}

#[test]
fn one_exit_code_scheme_for_every_command() {
    let s = Scratch::new();
    let (input, out, pipe, bad) = (
        s.file("in.png"),
        s.file("out.png"),
        s.file("p.toml"),
        s.file("bad.png"),
    );
    write_rgb8(&input, [1, 1, 1]);
    std::fs::write(&bad, b"not a png").unwrap();
    std::fs::write(&pipe, "[[step]]\nfilter = \"overlay\"\nthickness = 2\n").unwrap();
    let code = |args: &[&std::ffi::OsStr]| run(s.restyle(&[]).args(args)).code;
    let (i, o, p, b) = (
        input.as_os_str(),
        out.as_os_str(),
        pipe.as_os_str(),
        bad.as_os_str(),
    );
    // A mistake in how it was asked: 2, whichever way it was asked.
    assert_eq!(
        code(&["apply".as_ref(), "sharpen".as_ref(), i, "-o".as_ref(), o]),
        2
    );
    assert_eq!(
        code(&[
            "apply".as_ref(),
            "overlay".as_ref(),
            i,
            "-o".as_ref(),
            o,
            "thickness=2".as_ref()
        ]),
        2
    );
    assert_eq!(code(&["run".as_ref(), p, i, "-o".as_ref(), o]), 2);
    assert_eq!(code(&["frobnicate".as_ref()]), 2);
    // The work on a file failed: 1.
    assert_eq!(
        code(&["apply".as_ref(), "overlay".as_ref(), b, "-o".as_ref(), o]),
        1
    );
    // Done: 0.
    assert_eq!(
        code(&["apply".as_ref(), "overlay".as_ref(), i, "-o".as_ref(), o]),
        0
    );
}

#[test]
fn no_output_may_overwrite_the_pipeline_or_a_file_a_parameter_names() {
    let s = Scratch::new();
    let input = s.file("in.png");
    write_rgb8(&input, [10, 20, 30]);
    let pipe = s.file("p.toml");
    let text = "[[step]]\nfilter = \"overlay\"\n";
    std::fs::write(&pipe, text).unwrap();
    let r = run(s
        .restyle(&[])
        .arg("run")
        .arg(&pipe)
        .arg(&input)
        .arg("-o")
        .arg(s.file("out.png"))
        .arg("--save-curves")
        .arg(&pipe));
    r.expect_code(2).expect_refused_over_input("p.toml");
    assert_eq!(
        std::fs::read_to_string(&pipe).unwrap(),
        text,
        "the pipeline is intact"
    );
    assert!(!s.file("out.png").exists());
    // A template given by path to detect is an input too.
    let template = s.file("mine.json");
    std::fs::copy(repo_root().join("templates/car-side.json"), &template).unwrap();
    let before = std::fs::read(&template).unwrap();
    let r = run(s
        .restyle(&[])
        .args(["apply", "detect"])
        .arg(&input)
        .arg("-o")
        .arg(s.file("out.png"))
        .arg("--save-curves")
        .arg(&template)
        .arg(format!("template={}", template.display())));
    r.expect_code(2);
    assert_eq!(
        std::fs::read(&template).unwrap(),
        before,
        "the template is intact"
    );
}

#[test]
fn a_failing_second_output_leaves_no_first_one() {
    let s = Scratch::new();
    let input = s.file("in.png");
    write_rgb8(&input, [10, 20, 30]);
    // The curves output's folder cannot be made: a file is in the way.
    let blocker = s.file("blocker");
    std::fs::write(&blocker, "x").unwrap();
    let out = s.file("out.png");
    let r = run(s
        .restyle(&[])
        .args(["apply", "overlay"])
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .arg("--save-curves")
        .arg(blocker.join("c.json")));
    r.expect_code(1);
    assert!(!out.exists(), "the image was not put in place alone");
    assert_eq!(
        listing(s.dir()),
        ["blocker", "in.png"],
        "no temp files either"
    );
}
