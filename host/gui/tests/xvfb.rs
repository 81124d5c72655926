//! The real window, on a real (virtual) X display: `cargo xtask test`
//! starts Xvfb and passes its display in `RESTYLE_XVFB_DISPLAY`. The test
//! starts `restyle gui` on the sample car as a user would, waits for the
//! window, takes a screenshot of the screen (`target/xvfb/`), switches to
//! the before view with B, and checks what is on screen.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(Path::parent).unwrap().to_owned()
}

struct Kill(Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn x(display: &str, program: &str, args: &[&str]) -> std::process::Output {
    Command::new(program)
        .args(args)
        .env("DISPLAY", display)
        .output()
        .unwrap_or_else(|e| panic!("{program}: {e}"))
}

fn screenshot(display: &str, path: &Path) -> image::RgbImage {
    let out = x(
        display,
        "import",
        &["-window", "root", path.to_str().unwrap()],
    );
    assert!(
        out.status.success(),
        "import: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    image::open(path).unwrap().to_rgb8()
}

/// Pixels of the car's red paint.
fn red(img: &image::RgbImage) -> usize {
    img.pixels()
        .filter(|p| p[0] > 150 && p[1] < 90 && p[2] < 90)
        .count()
}

#[test]
fn the_window_opens_on_a_real_display_and_shows_the_picture() {
    let display = match std::env::var("RESTYLE_XVFB_DISPLAY") {
        Ok(d) => d,
        Err(_) => match std::env::var("RESTYLE_XVFB_SKIP") {
            Ok(why) => return eprintln!("skipped: no X display for the window test: {why}"),
            Err(_) => {
                panic!("no X display: run the tests with `cargo xtask test`, which starts Xvfb")
            }
        },
    };
    let out_dir = profile_dir().join("xvfb");
    std::fs::create_dir_all(&out_dir).unwrap();
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/samples");
    let settings = tempfile::tempdir().unwrap();
    let gui = Kill(
        Command::new(profile_dir().join("restyle"))
            .arg("gui")
            .arg(samples.join("skoda-hatchback-side.png"))
            .arg("--curves")
            .arg(samples.join("skoda-hatchback-side.curves.json"))
            .env("DISPLAY", &display)
            .env("RESTYLE_GUI_SETTINGS", settings.path().join("gui.json"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("restyle gui starts"),
    );
    // The window appears (a debug build on a software GPU takes a while;
    // on a loaded machine minutes: a fresh clone's CI once took over 120 s
    // here while two benchmark threads shared its 2 cores).
    let start = Instant::now();
    let id = loop {
        let out = x(&display, "xdotool", &["search", "--name", "^Restyle$"]);
        let s = String::from_utf8_lossy(&out.stdout).trim().to_owned();
        if !s.is_empty() {
            break s.lines().next().unwrap().to_owned();
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no Restyle window after 300 s"
        );
        std::thread::sleep(Duration::from_millis(250));
    };
    // Its first frames with the picture (a debug build compiles its
    // shaders on a software GPU first: allow for it, then settle).
    let shot = out_dir.join("window.png");
    let mut edit = screenshot(&display, &shot);
    while red(&edit) < 20_000 {
        assert!(
            start.elapsed() < Duration::from_secs(360),
            "the car is not on screen after 360 s: {} red pixels (see {})",
            red(&edit),
            shot.display()
        );
        std::thread::sleep(Duration::from_millis(500));
        edit = screenshot(&display, &shot);
    }
    eprintln!(
        "first frame with the picture after {:.1} s",
        start.elapsed().as_secs_f64()
    );
    std::thread::sleep(Duration::from_secs(2));
    edit = screenshot(&display, &shot);
    // The side panel is there: dark pixels on the left edge.
    let dark = (0..edit.height())
        .filter(|&y| edit.get_pixel(5, y)[0] < 40)
        .count();
    assert!(dark as u32 > edit.height() / 2, "{dark}");

    // B shows the picture as it was: the sample's roof target differs
    // from its source, so the screen changes. (Keys go to the window
    // it is given: there is no window manager to give it focus.)
    x(&display, "xdotool", &["windowfocus", "--sync", &id]);
    x(&display, "xdotool", &["mousemove", "900", "600"]);
    x(&display, "xdotool", &["key", "b"]);
    std::thread::sleep(Duration::from_secs(2));
    let before = screenshot(&display, &out_dir.join("window-before.png"));
    let changed = edit
        .pixels()
        .zip(before.pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0).any(|(p, q)| p.abs_diff(q) > 40))
        .count();
    assert!(
        changed > 500,
        "before and after differ on screen: {changed} px"
    );
    drop(gui);
}
