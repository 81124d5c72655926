//! The window as a person sees and drives it, headless: egui_kittest
//! renders each frame with wgpu on the CPU and compares it with the
//! snapshot in `tests/snapshots/` (`UPDATE_SNAPSHOTS=1` rewrites them).
//! Needs the plugins staged by `cargo xtask test`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use egui::Vec2;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use restyle_gui::app::{Options, RestyleApp};
use restyle_host::registry::Registry;
use restyle_sdk::geometry::Point;

/// `target/<profile>` from the test executable (`…/deps/window-…`).
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(Path::parent).unwrap().to_owned()
}

fn samples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/samples")
}

/// A harness on a fresh window with the sample car and its curves.
fn window(curves: bool) -> Harness<'static, Option<RestyleApp>> {
    let plugins = profile_dir().join("plugins");
    assert!(
        plugins.is_dir(),
        "{} is missing: run the tests with `cargo xtask test`",
        plugins.display()
    );
    // SAFETY-free: tests in this file all set the same value.
    unsafe_free_env("RESTYLE_TEMPLATE_PATH", &profile_dir().join("templates"));
    let options = Options {
        image: Some(samples().join("skoda-hatchback-side.png")),
        curves: curves.then(|| samples().join("skoda-hatchback-side.curves.json")),
        pipeline: None,
        settings: None,
    };
    let mut h = Harness::builder()
        .with_size(Vec2::new(1280.0, 760.0))
        .wgpu()
        .build_ui_state(
            move |ui, app: &mut Option<RestyleApp>| {
                let app = app.get_or_insert_with(|| {
                    RestyleApp::new(
                        ui.ctx(),
                        Registry::load_from(vec![plugins.clone()]),
                        options.clone(),
                    )
                });
                app.frame(ui);
            },
            None,
        );
    h.run_steps(3);
    h
}

fn unsafe_free_env(key: &str, value: &Path) {
    // Rust 2024 makes set_var unsafe; the test harness's threads all set
    // the same value before reading it, so read first and only set once.
    if std::env::var_os(key).as_deref() != Some(value.as_os_str()) {
        #[allow(unsafe_code)]
        // SAFETY: every test sets the same value; no test reads another.
        unsafe {
            std::env::set_var(key, value)
        };
    }
}

fn app<'a>(h: &'a Harness<'_, Option<RestyleApp>>) -> &'a RestyleApp {
    h.state().as_ref().expect("built on the first frame")
}

/// Step until background work is done.
fn settle(h: &mut Harness<'_, Option<RestyleApp>>) {
    let start = Instant::now();
    while app(h).busy() {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "work did not end"
        );
        std::thread::sleep(Duration::from_millis(50));
        h.step();
    }
    h.run_steps(2);
}

fn roof_index(a: &RestyleApp) -> usize {
    a.state
        .curves
        .iter()
        .position(|c| c.label == "roof_line" || c.id == "roof_line")
        .expect("the sample has a roof line")
}

#[test]
fn image_with_curves() {
    let mut h = window(true);
    let a = app(&h);
    assert!(a.errors().is_empty(), "{:?}", a.errors());
    assert!(a.state.curves.len() >= 5);
    let (_, triangles) = a.mesh_size().expect("a preview mesh is built");
    assert!(triangles > 500 && triangles < 100_000, "{triangles}");
    h.get_by_label("Detect");
    h.get_by_label("Run chain");
    h.snapshot("image_with_curves");
}

#[test]
fn dragging_a_line_previews_live_then_renders_exactly_and_undoes() {
    let mut h = window(true);
    let roof = roof_index(app(&h));
    let before = app(&h).state.curves.clone();
    let chain = before[roof].target_or_source().clone();
    let mid = chain.eval(chain.segment_count() as f64 * 0.5);
    let from = app(&h).to_screen(mid).unwrap();
    // Grab the roof line itself and lift it.
    h.hover_at(from);
    h.run_steps(1);
    h.drag_at(from);
    h.run_steps(1);
    for k in 1..=10 {
        h.hover_at(from - Vec2::new(0.0, 2.0 * k as f32));
        h.run_steps(1);
    }
    let a = app(&h);
    let moved = a.state.curves[roof]
        .target
        .clone()
        .expect("the roof has a target now");
    let lift = mid.y - moved.eval(moved.segment_count() as f64 * 0.5).y;
    assert!(
        lift > 5.0,
        "lifted by {lift} image px; {:?} → {:?}; hit {:?}",
        chain.points(),
        moved.points(),
        restyle_gui::edit::hit_test(&before, restyle_gui::edit::Layer::Target, mid, 10.0)
    );
    // Lines that met the roof still meet it.
    let joined = before
        .iter()
        .enumerate()
        .filter(|(i, c)| {
            *i != roof
                && [c.source.start(), c.source.end()]
                    .iter()
                    .any(|p| p.distance(chain.start()) < 0.5 || p.distance(chain.end()) < 0.5)
        })
        .count();
    let followed = a
        .state
        .curves
        .iter()
        .enumerate()
        .filter(|(i, c)| *i != roof && c.target.as_ref().is_some_and(|t| *t != c.source))
        .count();
    assert!(
        followed >= joined,
        "{followed} of {joined} neighbours followed"
    );
    assert!(!a.has_fresh_result());
    h.snapshot("drag_with_preview");
    h.drop_at(from - Vec2::new(0.0, 20.0));
    h.run_steps(2);
    settle(&mut h);
    let a = app(&h);
    assert!(a.errors().is_empty(), "{:?}", a.errors());
    assert!(a.has_fresh_result(), "release renders the exact warp");
    h.get_by_label("exact result");
    // One undo takes the whole drag back.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert_eq!(app(&h).state.curves, before);
}

#[test]
fn a_filter_panel_is_built_from_the_descriptor() {
    let mut h = window(true);
    h.get_by_label("2. warp").click();
    h.run_steps(2);
    // Warp's parameters, as its descriptor names them.
    h.get_by_label_contains("Smoothness");
    h.get_by_label_contains("Joints");
    h.snapshot("filter_panel");
    // A step added from the list gets its panel too: semantic's characters
    // are a choice and its amount a slider, with no GUI code of its own.
    let steps = app(&h).state.plan.steps.len();
    h.get_by_label("step").click();
    h.run_steps(2);
    h.get_by_label("semantic").click();
    h.run_steps(2);
    h.get_by_label("Add step").click();
    h.run_steps(2);
    assert_eq!(app(&h).state.plan.steps.len(), steps + 1);
    assert_eq!(app(&h).state.plan.steps[steps].filter, "semantic");
    h.get_by_label_contains("Character");
    assert!(h.query_all_by_label_contains("Amount").count() >= 1);
}

#[test]
fn a_bad_file_is_an_error_in_the_window_and_the_work_stays() {
    let mut h = window(true);
    let before = app(&h).state.curves.clone();
    // A fixed place named relative to the crate (the tests' working
    // folder), so the message and the snapshot are the same in any clone.
    let dir = profile_dir().join("gui-test");
    std::fs::create_dir_all(&dir).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap();
    let bad = match dir.canonicalize().unwrap().strip_prefix(&root) {
        Ok(inside) => Path::new("../..").join(inside).join("broken.curves.json"),
        Err(_) => dir.join("broken.curves.json"),
    };
    std::fs::write(
        &bad,
        "{\"curves\": [{\"id\": \"roof\", \"source\": [[1, 2],",
    )
    .unwrap();
    h.state_mut().as_mut().unwrap().load_curves(&bad);
    h.run_steps(2);
    let a = app(&h);
    assert_eq!(a.state.curves, before, "nothing lost");
    let e = a.errors().last().expect("an error is shown");
    assert!(
        e.contains("broken.curves.json") && e.contains("line 1"),
        "{e}"
    );
    h.get_by_label_contains("broken.curves.json");
    h.snapshot("error");
}

#[test]
fn quitting_with_unsaved_edits_asks_first() {
    let mut h = window(true);
    let roof = roof_index(app(&h));
    h.state_mut()
        .as_mut()
        .unwrap()
        .drag_curve(roof, Point::new(0.0, -10.0));
    assert!(app(&h).is_dirty());
    // What eframe passes on when the window's close button is pressed.
    h.input_mut()
        .viewports
        .entry(egui::ViewportId::ROOT)
        .or_default()
        .events
        .push(egui::ViewportEvent::Close);
    h.run_steps(2);
    h.get_by_label("Quit without saving");
    h.get_by_label("Unsaved changes");
}

#[test]
fn an_exported_image_keeps_the_pictures_density() {
    use restyle_host::density::{Density, png_with_density};
    let dir = tempfile::tempdir().unwrap();
    let picture = dir.path().join("car.png");
    let bytes = std::fs::read(samples().join("skoda-hatchback-side.png")).unwrap();
    let dpi = Density { x: 300.0, y: 300.0 };
    std::fs::write(&picture, png_with_density(bytes, dpi)).unwrap();
    let mut h = window(true);
    let ctx = h.ctx.clone();
    let roof = roof_index(app(&h));
    {
        let a = h.state_mut().as_mut().unwrap();
        a.open_image(&ctx, &picture);
        a.drag_curve(roof, Point::new(0.0, -10.0));
        a.render(&ctx);
    }
    settle(&mut h);
    let out = dir.path().join("out.tif");
    h.state_mut().as_mut().unwrap().export_image(&out);
    let a = app(&h);
    assert!(a.errors().is_empty(), "{:?}", a.errors());
    let (_, meta) = restyle_host::imageio::read_image_with_metadata(&out).unwrap();
    let d = meta.density.expect("the density is carried");
    assert!((d.x - 300.0).abs() < 0.05, "{d:?}");
}
