//! `restyle plugins` and `templates`: discovery, refusal and skipping.

use restyle_tests::*;

#[test]
fn plugins_json_lists_overlay_with_its_parameters() {
    let s = Scratch::new();
    let r = run(s.restyle(&[]).args(["plugins", "--json"]));
    r.expect_code(0);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let overlay = v["plugins"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|p| p["filters"].as_array().unwrap())
        .find(|f| f["id"] == "overlay")
        .expect("overlay listed");
    let keys: Vec<&str> = overlay["params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["key"].as_str().unwrap())
        .collect();
    assert_eq!(keys, ["line_width", "show", "control_polygon", "opacity"]);
    let width = &overlay["params"][0];
    assert_eq!(width["type"], "float");
    assert_eq!(width["max"], 100.0);
    assert_eq!(width["unit"], "px");
    assert_eq!(v["abi_version"], 1);
}

#[test]
fn plugin_built_for_another_abi_is_refused_by_name() {
    let s = Scratch::new();
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        fixture_lib("restyle-test-old-abi"),
        dir.path().join("libold_one.so"),
    )
    .unwrap();
    let r = run(s.restyle(&[dir.path()]).arg("plugins"));
    r.expect_code(0);
    assert!(r.stderr.contains("refused"), "{}", r.stderr);
    assert!(r.stderr.contains("libold_one.so"), "{}", r.stderr);
    assert!(r.stderr.contains("restyle-test-old-abi"), "{}", r.stderr);
    assert!(r.stderr.contains("ABI version 0"), "{}", r.stderr);
    // The good plugins still load.
    assert!(r.stdout.contains("overlay"), "{}", r.stdout);

    // Asking for its filter says why it is not there.
    let r = run(s
        .restyle(&[dir.path()])
        .args(["apply", "test.old", "in.png", "-o", "out.png"]));
    assert_ne!(r.code, 0);
    assert!(
        r.stderr.contains("unknown filter \"test.old\""),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("libold_one.so"), "{}", r.stderr);
}

#[test]
fn non_plugin_library_is_skipped_with_a_warning() {
    let s = Scratch::new();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("libjunk.so"), b"not a shared library").unwrap();
    let r = run(s.restyle(&[dir.path()]).args(["plugins", "--json"]));
    r.expect_code(0);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let rejected = v["rejected"].as_array().unwrap();
    assert_eq!(rejected.len(), 1);
    assert!(
        rejected[0]["path"]
            .as_str()
            .unwrap()
            .ends_with("libjunk.so")
    );
    assert_eq!(rejected[0]["refused"], false);
    let r = run(s.restyle(&[dir.path()]).arg("plugins"));
    assert!(
        r.stderr.contains("skipped") && r.stderr.contains("libjunk.so"),
        "{}",
        r.stderr
    );
}

#[test]
fn templates_are_listed_from_the_template_path() {
    let s = Scratch::new();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bottle.json"),
        r#"{"format": 1, "id": "com.acme.bottle", "version": "2", "kind": "bottle",
            "anchor": {"type": "box"}, "keypoints": {"a": [0, 0], "b": [1, 0]},
            "curves": [{"label": "top", "from": "a", "to": "b",
                        "points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]]}]}"#,
    )
    .unwrap();
    let r = run(s
        .restyle(&[])
        .env("RESTYLE_TEMPLATE_PATH", dir.path())
        .args(["templates", "--json"]));
    r.expect_code(0);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert!(
        v["templates"]
            .as_array()
            .unwrap()
            .iter()
            .any(|t| t["id"] == "com.acme.bottle" && t["kind"] == "bottle"),
        "{}",
        r.stdout
    );
}

#[test]
fn plugin_guide_shows_the_example_that_is_built() {
    let guide = std::fs::read_to_string(repo_root().join("docs/plugin-guide.md")).unwrap();
    let code = std::fs::read_to_string(repo_root().join("docs/plugin-example/src/lib.rs")).unwrap();
    let start = guide
        .find("```rust\nuse restyle_sdk")
        .expect("example block")
        + 8;
    let block = &guide[start..start + guide[start..].find("```").unwrap()];
    assert!(
        code.contains(block.trim()),
        "docs/plugin-guide.md's example differs from docs/plugin-example/src/lib.rs"
    );
}

#[cfg(unix)]
#[test]
fn plugins_anyone_could_have_written_are_skipped_with_the_reason() {
    use std::os::unix::fs::PermissionsExt;
    let mode = |p: &std::path::Path, m: u32| {
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(m)).unwrap()
    };
    let s = Scratch::new();
    // A world-writable library in a safe folder: skipped, named.
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("libinvert.so");
    std::fs::copy(fixture_lib("restyle-invert"), &lib).unwrap();
    mode(&lib, 0o666);
    let r = run(s.restyle(&[dir.path()]).arg("plugins"));
    r.expect_code(0);
    assert!(
        r.stderr.contains("libinvert.so") && r.stderr.contains("writable by everyone"),
        "{}",
        r.stderr
    );
    assert!(!r.stdout.contains("invert"), "{}", r.stdout);
    // The same library, safe, in a world-writable folder: the folder is
    // skipped.
    mode(&lib, 0o644);
    mode(dir.path(), 0o777);
    let r = run(s.restyle(&[dir.path()]).arg("plugins"));
    assert!(
        r.stderr.contains("skipped the plugin folder") && r.stderr.contains("writable by everyone"),
        "{}",
        r.stderr
    );
    assert!(!r.stdout.contains("invert"), "{}", r.stdout);
    // Made safe, it loads.
    mode(dir.path(), 0o755);
    let r = run(s.restyle(&[dir.path()]).arg("plugins"));
    assert!(r.stdout.contains("invert"), "{}", r.stdout);
}
