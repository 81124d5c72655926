//! Ctrl-C: the running filter is asked to stop, nothing half-done is
//! written, files not started are skipped, and the exit status says so.
#![cfg(unix)]

use std::io::{BufRead, BufReader, Read};
use std::process::{Command, Stdio};

use restyle_tests::*;

/// Start `cmd` (a `-v` run of `test.wait`), wait until the filter says
/// it is waiting, send SIGINT, and collect the exit code and all of stderr.
fn interrupt_when_waiting(cmd: &mut Command) -> (i32, String) {
    signal_when_waiting(cmd, "INT")
}

/// [`interrupt_when_waiting`] with another signal.
fn signal_when_waiting(cmd: &mut Command, signal: &str) -> (i32, String) {
    let mut child = cmd.stderr(Stdio::piped()).spawn().unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    let mut line = String::new();
    while err.read_line(&mut line).unwrap() > 0 {
        seen.push_str(&line);
        if line.contains("waiting") {
            break;
        }
        line.clear();
    }
    assert!(seen.contains("waiting"), "the filter never started: {seen}");
    let kill = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    err.read_to_string(&mut seen).unwrap();
    let code = child.wait().unwrap().code().unwrap_or(-1);
    (code, seen)
}

#[test]
fn ctrl_c_sigterm_and_sighup_stop_a_filter_and_write_nothing() {
    for signal in ["INT", "TERM", "HUP"] {
        let s = Scratch::new();
        let (input, out) = (s.file("in.png"), s.file("out.png"));
        write_rgb8(&input, [10, 20, 30]);
        let (code, stderr) = signal_when_waiting(
            s.restyle(&[&fixture_plugins()])
                .args(["-v", "apply", "test.wait"])
                .arg(&input)
                .arg("-o")
                .arg(&out)
                .arg("seconds=300"),
            signal,
        );
        assert_eq!(code, 130, "SIG{signal}: {stderr}");
        assert!(
            stderr.contains("stopping after the current stage"),
            "SIG{signal}: {stderr}"
        );
        assert!(stderr.contains("cancelled: nothing written"), "{stderr}");
        assert_eq!(
            listing(s.dir()),
            ["in.png"],
            "SIG{signal}: no output, no temp file"
        );
    }
}

#[test]
fn ctrl_c_in_a_batch_skips_the_files_not_started() {
    let s = Scratch::new();
    let inputs = s.file("in");
    std::fs::create_dir(&inputs).unwrap();
    for i in 0..3 {
        write_rgb8(&inputs.join(format!("f{i}.png")), [10, 20, 30]);
    }
    let pipe = s.file("p.toml");
    std::fs::write(&pipe, "[[step]]\nfilter = \"test.wait\"\nseconds = 300\n").unwrap();
    let out = s.file("out");
    let (code, stderr) = interrupt_when_waiting(
        s.restyle(&[&fixture_plugins()])
            .args(["-v", "batch"])
            .arg(&pipe)
            .arg(&inputs)
            .arg("-o")
            .arg(&out)
            .args(["--jobs", "1"]),
    );
    assert_eq!(code, 130, "{stderr}");
    assert!(
        stderr.contains("0 done, 0 failed, 3 not written (cancelled)"),
        "{stderr}"
    );
    assert!(listing(&out).is_empty(), "{:?}", listing(&out));
}
