//! Worker processes: a plugin that aborts or runs out of memory fails its
//! file, is reported with the plugin, the filter, the file and the signal,
//! and the batch goes on and prints its summary.

use restyle_tests::*;

fn images(s: &Scratch) -> std::path::PathBuf {
    let dir = s.file("in");
    std::fs::create_dir_all(&dir).unwrap();
    // The white one makes the fixture abort; the grey ones pass.
    write_rgb8(&dir.join("a.png"), [90, 90, 90]);
    write_rgb8(&dir.join("b.png"), [255, 255, 255]);
    write_rgb8(&dir.join("c.png"), [40, 40, 40]);
    dir
}

fn pipeline(s: &Scratch, body: &str) -> std::path::PathBuf {
    let p = s.file("p.toml");
    std::fs::write(&p, body).unwrap();
    p
}

#[test]
fn an_aborting_or_segfaulting_plugin_fails_its_file_and_the_batch_goes_on() {
    let s = Scratch::new();
    let ins = images(&s);
    for (filter, signal, jobs) in [
        ("test.abort", "signal 6", "1"),
        ("test.abort", "signal 6", "2"),
        ("test.segv", "signal 11", "1"),
        ("test.segv", "signal 11", "2"),
    ] {
        let pipe = pipeline(&s, &format!("[[step]]\nfilter = \"{filter}\"\n"));
        let out = s.file(&format!("out-{filter}-{jobs}"));
        let r = run(s
            .restyle(&[&fixture_plugins()])
            .arg("batch")
            .arg(&pipe)
            .arg(&ins)
            .arg("-o")
            .arg(&out)
            .args(["-j", jobs]));
        r.expect_code(1);
        assert!(r.stderr.contains("2 done, 1 failed"), "{}", r.stderr);
        let line = r
            .stderr
            .lines()
            .find(|l| l.contains("b.png"))
            .unwrap_or_else(|| panic!("{}", r.stderr));
        assert!(
            line.contains(filter) && line.contains("restyle-test-panicky") && line.contains(signal),
            "{line}"
        );
        assert_eq!(listing(&out), ["a.png", "c.png"], "-j {jobs}");
    }
}

#[test]
fn apply_isolates_on_request_and_the_memory_limit_holds() {
    let s = Scratch::new();
    let ins = images(&s);
    let r = run(s
        .restyle(&[&fixture_plugins()])
        .args(["apply", "test.abort", "--isolate"])
        .arg(ins.join("b.png"))
        .arg("-o")
        .arg(s.file("x.png")));
    r.expect_code(1);
    assert!(
        r.stderr
            .contains("its worker process was killed by signal 6"),
        "{}",
        r.stderr
    );
    assert!(!s.file("x.png").exists());

    // 3 GB asked of a worker limited to 1 GiB: refused, the file fails with
    // the limit named, the other files are done.
    let pipe = pipeline(&s, "[[step]]\nfilter = \"test.alloc\"\nmegabytes = 3000\n");
    let r = run(s
        .restyle(&[&fixture_plugins()])
        .arg("batch")
        .arg(&pipe)
        .arg(ins.join("a.png"))
        .arg("-o")
        .arg(s.file("mem"))
        .args(["--max-memory", "1G"]));
    r.expect_code(1);
    assert!(
        r.stderr.contains("each worker may use 1024 MiB"),
        "{}",
        r.stderr
    );
    let small = pipeline(&s, "[[step]]\nfilter = \"test.alloc\"\nmegabytes = 100\n");
    run(s
        .restyle(&[&fixture_plugins()])
        .arg("batch")
        .arg(&small)
        .arg(&ins)
        .arg("-o")
        .arg(s.file("mem2"))
        .args(["--max-memory", "1G"]))
    .expect_code(0);
    let r = run(s
        .restyle(&[&fixture_plugins()])
        .args(["apply", "test.alloc", "--max-memory", "1G"])
        .arg(ins.join("a.png"))
        .arg("-o")
        .arg(s.file("y.png")));
    r.expect_code(2);
    assert!(r.stderr.contains("add --isolate"), "{}", r.stderr);
}

#[test]
fn a_worker_started_on_a_thread_that_ended_still_serves_the_next_call() {
    // The window starts workers from short-lived job threads; a worker tied
    // to the life of that thread (PR_SET_PDEATHSIG) was killed with it.
    use restyle_host::registry::Registry;
    use restyle_host::services::{Quiet, Services};
    use std::sync::Arc;
    let mut reg = Registry::load_from(vec![profile_dir().join("plugins")]);
    reg.isolate(Some(restyle_host::worker::Isolation {
        exe: restyle_bin(),
        max_memory: 1 << 30,
    }));
    let reg = Arc::new(reg);
    let doc = || {
        restyle_sdk::Document::new(restyle_sdk::Image::blank(
            8,
            6,
            restyle_sdk::ColorLayout::Rgb,
            8,
        ))
    };
    let services = || Services::new("test", Arc::new(Quiet::default()));
    let (_, desc) = reg.find("overlay").unwrap();
    let params = desc.resolve([]).unwrap();
    let (r2, p2) = (reg.clone(), params.clone());
    std::thread::spawn(move || r2.apply("overlay", doc(), &p2, &services()).map(|_| ()))
        .join()
        .unwrap()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let out = reg.apply("overlay", doc(), &params, &services());
    assert!(out.is_ok(), "{:?}", out.err());
}
