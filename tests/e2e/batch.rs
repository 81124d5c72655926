//! `restyle batch`: many files in parallel; one bad file never stops the rest.

use restyle_tests::*;

#[test]
fn folder_with_a_corrupt_file_processes_the_others() {
    let s = Scratch::new();
    let inputs = s.file("in");
    std::fs::create_dir(&inputs).unwrap();
    for (i, c) in [[10u8, 20, 30], [40, 50, 60], [70, 80, 90]]
        .iter()
        .enumerate()
    {
        write_rgb8(&inputs.join(format!("good{i}.png")), *c);
    }
    std::fs::write(inputs.join("corrupt.png"), b"\x89PNG\r\n\x1a\nnope").unwrap();
    let pipe = s.file("p.toml");
    std::fs::write(&pipe, "[[step]]\nfilter = \"overlay\"\n").unwrap();
    let out = s.file("out");
    let r = run(s
        .restyle(&[])
        .arg("batch")
        .arg(&pipe)
        .arg(&inputs)
        .arg("-o")
        .arg(&out));
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("corrupt.png") && r.stderr.contains("cannot read image"),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("3 done, 1 failed"), "{}", r.stderr);
    assert_eq!(listing(&out), ["good0.png", "good1.png", "good2.png"]);
}

#[test]
fn a_plugin_panic_fails_that_file_and_the_host_goes_on() {
    let s = Scratch::new();
    let (white, black) = (s.file("white.png"), s.file("black.png"));
    write_rgb8(&white, [255, 255, 255]);
    write_rgb8(&black, [0, 0, 0]);
    let pipe = s.file("p.toml");
    std::fs::write(&pipe, "[[step]]\nfilter = \"test.panic\"\n").unwrap();
    let out = s.file("out");
    let r = run(s
        .restyle(&[&fixture_plugins()])
        .arg("batch")
        .arg(&pipe)
        .arg(&white)
        .arg(&black)
        .arg("-o")
        .arg(&out)
        .arg("-j")
        .arg("1"));
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("white.png") && r.stderr.contains("plugin panicked"),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("1 done, 1 failed"), "{}", r.stderr);
    assert_eq!(listing(&out), ["black.png"]);
}

#[test]
fn batch_with_curves_dir_and_saved_curves() {
    let s = Scratch::new();
    let input = s.file("car.png");
    write_rgb8(&input, [128, 128, 128]);
    let cdir = s.file("curves");
    std::fs::create_dir(&cdir).unwrap();
    std::fs::write(cdir.join("car.curves.json"), CURVES).unwrap();
    let pipe = s.file("p.toml");
    std::fs::write(&pipe, "[[step]]\nfilter = \"overlay\"\n").unwrap();
    let out = s.file("out");
    run(s
        .restyle(&[])
        .arg("batch")
        .arg(&pipe)
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .arg("--curves-dir")
        .arg(&cdir)
        .arg("--save-curves"))
    .expect_code(0);
    assert_eq!(listing(&out), ["car.curves.json", "car.png"]);
    let a = image::open(&input).unwrap().to_rgb8();
    let b = image::open(out.join("car.png")).unwrap().to_rgb8();
    assert_ne!(a, b, "curves were drawn");
}

#[test]
fn files_where_detect_found_nothing_are_counted_apart_and_stem_clashes_refused() {
    let s = Scratch::new();
    let inputs = s.file("in");
    std::fs::create_dir(&inputs).unwrap();
    // A plain picture has no car; the bundled car has one.
    write_rgb8(&inputs.join("plain.png"), [40, 50, 60]);
    std::fs::copy(
        repo_root().join("docs/samples/skoda-hatchback-side.png"),
        inputs.join("car.png"),
    )
    .unwrap();
    let pipe = s.file("p.toml");
    std::fs::write(&pipe, "[[step]]\nfilter = \"detect\"\n").unwrap();
    let out = s.file("out");
    let r = run(s
        .restyle(&[])
        .arg("batch")
        .arg(&pipe)
        .arg(&inputs)
        .arg("-o")
        .arg(&out)
        .arg("--save-curves"));
    r.expect_code(0);
    assert!(
        r.stderr.contains("2 done: 1 with curves, 1 found nothing"),
        "{}",
        r.stderr
    );
    let plain: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plain.curves.json")).unwrap())
            .unwrap();
    assert!(
        plain["meta"]["found_nothing"]
            .as_str()
            .is_some_and(|w| !w.is_empty()),
        "{plain}"
    );
    // With --require-curves the picture with no car is a failed file:
    // nothing written for it, the car still done, exit 1.
    let strict = s.file("strict");
    let r = run(s
        .restyle(&[])
        .arg("batch")
        .arg(&pipe)
        .arg(&inputs)
        .arg("-o")
        .arg(&strict)
        .arg("--save-curves")
        .arg("--require-curves"));
    r.expect_code(1);
    assert!(r.stderr.contains("1 done, 1 failed"), "{}", r.stderr);
    assert!(
        r.stderr.contains("plain.png") && r.stderr.contains("--require-curves"),
        "{}",
        r.stderr
    );
    assert_eq!(listing(&strict), ["car.curves.json", "car.png"]);
    // The same as a pipeline key.
    let strict_pipe = s.file("strict.toml");
    std::fs::write(
        &strict_pipe,
        "require_curves = true\n[[step]]\nfilter = \"detect\"\n",
    )
    .unwrap();
    let r = run(s
        .restyle(&[])
        .arg("run")
        .arg(&strict_pipe)
        .arg(inputs.join("plain.png"))
        .arg("-o")
        .arg(s.file("plain-out.png")));
    r.expect_code(1);
    assert!(!s.file("plain-out.png").exists());

    // car.png and car.jpg would save one curves file: refused before any work.
    write_rgb8(&inputs.join("car.jpg"), [10, 20, 30]);
    let out2 = s.file("out2");
    let r = run(s
        .restyle(&[])
        .arg("batch")
        .arg(&pipe)
        .arg(&inputs)
        .arg("-o")
        .arg(&out2)
        .arg("--save-curves"));
    r.expect_code(2);
    assert!(
        r.stderr.contains("car.png")
            && r.stderr.contains("car.jpg")
            && r.stderr.contains("car.curves.json"),
        "{}",
        r.stderr
    );
    assert!(!out2.exists() || listing(&out2).is_empty());
}
