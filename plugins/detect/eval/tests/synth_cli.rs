//! `detect-eval synth` and the report run end to end on a handful of small
//! scenes (the full set of 300 is a benchmark, docs/benchmarks.md).

use std::process::Command;

#[test]
fn a_small_synthetic_set_is_made_and_scored() {
    let exe = env!("CARGO_BIN_EXE_detect-eval");
    let dir = std::env::temp_dir().join(format!("restyle-synth-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let made = Command::new(exe)
        .args([
            "synth",
            dir.to_str().unwrap(),
            "--count",
            "6",
            "--seed",
            "4",
            "--max-width",
            "320",
        ])
        .output()
        .unwrap();
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let gt: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ground_truth.json")).unwrap())
            .unwrap();
    let names: Vec<&String> = gt
        .as_object()
        .unwrap()
        .keys()
        .filter(|k| !k.starts_with('_'))
        .collect();
    assert_eq!(names.len(), 6);
    for n in &names {
        assert!(dir.join(n).is_file(), "{n} written");
    }
    let out = Command::new(exe).arg(&dir).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(report.contains("(synthetic, seed 4)"), "{report}");
    assert!(
        report.contains("by body kind") && report.contains("by condition"),
        "{report}"
    );
    // The red-lamp cue is judged on the true wheels of every vehicle.
    let vehicles = names
        .iter()
        .filter(|n| gt[n.as_str()]["eval"] != "negative")
        .count();
    assert!(
        report.contains("the red-lamp vote on the true wheels: votes on ")
            && report.contains(&format!(" of {vehicles} vehicles, ")),
        "{report}"
    );
    // Every picture has its row, and every kind its line in the table.
    for n in &names {
        assert!(report.contains(n.as_str()), "row of {n}");
        let kind = gt[n.as_str()]["synth"]["kind"].as_str().unwrap();
        assert!(
            report.contains(&format!("| {kind} |")),
            "kind {kind} in\n{report}"
        );
    }
    assert!(report.contains("confidence ROC AUC"), "{report}");
    // Not a folder of real data: the generator refuses to write over one.
    let real = dir.join("real");
    std::fs::create_dir_all(&real).unwrap();
    std::fs::write(real.join("ground_truth.json"), "{}").unwrap();
    let refused = Command::new(exe)
        .args(["synth", real.to_str().unwrap(), "--count", "1"])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&refused.stderr).contains("not written by `detect-eval synth`")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--help` answers on stdout with every option and succeeds; an unknown
/// option fails with the usage on stderr.
#[test]
fn help_lists_the_options_and_an_unknown_one_fails() {
    let exe = env!("CARGO_BIN_EXE_detect-eval");
    let help = Command::new(exe).arg("--help").output().unwrap();
    assert!(help.status.success());
    let text = String::from_utf8_lossy(&help.stdout);
    for option in [
        "--images",
        "--only",
        "--group",
        "--template",
        "--perturb",
        "--debug",
        "--verbose",
        "synth DIR",
    ] {
        assert!(text.contains(option), "{option} in\n{text}");
    }
    let bad = Command::new(exe).args(["dir", "--nope"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown option --nope"));
}
