//! `warp-bench`: the warp benchmark of `docs/benchmarks.md`.
//!
//! ```text
//! cargo run --release -p restyle-warp-bench -- [--quick] [--peers] [--out DIR]
//! cargo run --release -p restyle-warp-bench -- resample moderate   # resampling alone, median of 11
//! ```
//! Scenes: 1500×1000 with three character lines moved 20–60 px
//! (`moderate`), the same edit ×3 (`stress`), and a 6000×4000 version
//! (`large`, skipped with `--quick`). Every method warps the same 16-bit
//! coordinate ramp; the metrics are read back from the warped ramp, so all
//! methods — ours, the paper's scheme, and the peers run by
//! `peers.py` (`--peers`) — are measured by the same code. Each method runs
//! in its own process, so its peak memory is its own.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use restyle_sdk::geometry::Point;
use restyle_sdk::{Curve, CurvesFile, Document, Host, Image, Pixels};
use restyle_warp::resample::{Interpolation, warp_image};
use restyle_warp::scene::{
    character_lines, coordinate_ramp, curve_fidelity, mean_max, ramp_lookup,
};
use restyle_warp::solve::{Smoothness, System};
use restyle_warp::warp::{Options, Solver, build_pairs};
use restyle_warp::warp_document;
use serde_json::{Value, json};

#[derive(Clone, Copy)]
struct Scene {
    name: &'static str,
    width: u32,
    height: u32,
    gain: f64,
}

const SCENES: [Scene; 3] = [
    Scene {
        name: "moderate",
        width: 1500,
        height: 1000,
        gain: 1.0,
    },
    Scene {
        name: "stress",
        width: 1500,
        height: 1000,
        gain: 3.0,
    },
    Scene {
        name: "large",
        width: 6000,
        height: 4000,
        gain: 1.0,
    },
];

const METHODS: [&str; 5] = [
    "restyle",
    "restyle-biharmonic",
    "restyle-r4",
    "restyle-r8",
    "paper",
];

fn scene(name: &str) -> Scene {
    *SCENES.iter().find(|s| s.name == name).expect("known scene")
}

fn options(method: &str) -> Options {
    if let Some(r) = method.strip_prefix("restyle-r") {
        return Options {
            mesh_step: r.parse().expect("step"),
            ..Options::default()
        };
    }
    match method {
        "restyle" => Options::default(),
        "restyle-biharmonic" => Options {
            smoothness: Smoothness::Biharmonic,
            ..Options::default()
        },
        "paper" => Options {
            solver: Solver::Paper,
            ..Options::default()
        },
        other => panic!("unknown method {other}"),
    }
}

fn curves_of(s: Scene) -> Vec<Curve> {
    character_lines(s.width as f64, s.height as f64, s.gain)
}

/// Peak resident memory of this process, MiB (Linux).
fn peak_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The source position a warped ramp pixel records.
fn ramp_at(img: &Image, x: usize, y: usize) -> Point {
    let Pixels::U16(v) = img.pixels() else {
        panic!("16-bit ramp")
    };
    let (w, h) = (img.width() as usize, img.height() as usize);
    let o = (y * w + x) * img.layout().channels();
    Point::new(
        v[o] as f64 / 65535.0 * w as f64,
        v[o + 1] as f64 / 65535.0 * h as f64,
    )
}

/// Fidelity, border drift, far-field motion and folded pixels of a warped ramp.
/// Motion is measured against the unwarped ramp's own values, so the
/// ramp's quantisation (1/44 px at 1500 px) does not count as motion.
fn metrics(img: &Image, curves: &[Curve]) -> Value {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let (fid_mean, fid_max) = curve_fidelity(curves, |p| ramp_lookup(img, p));
    let original = coordinate_ramp(img.width(), img.height());
    let centre = |x: usize, y: usize| ramp_at(&original, x, y);
    let mut border = 0.0f64;
    for x in 0..w {
        for y in [0, h - 1] {
            border = border.max(ramp_at(img, x, y).distance(centre(x, y)));
        }
    }
    for y in 0..h {
        for x in [0, w - 1] {
            border = border.max(ramp_at(img, x, y).distance(centre(x, y)));
        }
    }
    // Far field: pixels more than 150 px (at 1500 px width) from every
    // curve, on a 4-px lattice; distances from 2-px curve samples.
    let far = 150.0 * w as f64 / 1500.0;
    let pts: Vec<Point> = curves
        .iter()
        .flat_map(|c| {
            let mut v: Vec<Point> = c
                .source
                .sample_by_arc_step(2.0)
                .iter()
                .map(|s| s.point)
                .collect();
            if let Some(t) = &c.target {
                v.extend(t.sample_by_arc_step(2.0).iter().map(|s| s.point));
            }
            v
        })
        .collect();
    let mut far_motion = Vec::new();
    for y in (0..h).step_by(4) {
        for x in (0..w).step_by(4) {
            let c = centre(x, y);
            let pc = Point::new(x as f64 + 0.5, y as f64 + 0.5);
            if pts.iter().all(|p| p.distance(pc) > far) {
                far_motion.push(ramp_at(img, x, y).distance(c));
            }
        }
    }
    let (far_mean, _) = mean_max(far_motion.into_iter());
    // Folded pixels: where the recorded map's Jacobian is not positive.
    let mut folded = 0usize;
    for y in 0..h - 1 {
        for x in 0..w - 1 {
            let p = ramp_at(img, x, y);
            let dx = ramp_at(img, x + 1, y) - p;
            let dy = ramp_at(img, x, y + 1) - p;
            if dx.x * dy.y - dx.y * dy.x <= 0.0 {
                folded += 1;
            }
        }
    }
    json!({
        "fidelity_mean": fid_mean, "fidelity_max": fid_max, "border_max": border,
        "far_mean": far_mean, "folded_px": folded,
    })
}

/// One method on one scene, in this process: times (median of 3) and metrics.
fn run_one(scene_name: &str, method: &str) -> Value {
    let s = scene(scene_name);
    let curves = curves_of(s);
    let ramp = coordinate_ramp(s.width, s.height);
    let opts = options(method);
    let (mut solve, mut resample, mut total) = (vec![], vec![], vec![]);
    let mut last = None;
    let reps = if s.width > 3000 { 1 } else { 3 };
    for _ in 0..reps {
        let mut doc = Document::new(ramp.clone());
        doc.curves = curves.clone();
        let t = Instant::now();
        let (out, report) = warp_document(doc, &opts, &Host::detached()).expect("warp");
        total.push(t.elapsed().as_secs_f64() * 1e3);
        solve.push(report.solve_ms);
        resample.push(report.resample_ms);
        last = Some(out.image);
    }
    let img = last.expect("ran");
    let mut m = metrics(&img, &curves);
    m["solve_ms"] = json!(median(solve));
    m["resample_ms"] = json!(median(resample));
    m["total_ms"] = json!(median(total));
    m["runs"] = json!(reps);
    m["peak_mib"] = json!(peak_mib());
    m
}

/// Cold solve vs target-only re-solve of the forward map (the preview's
/// drag loop: source curves fixed, targets streaming).
fn resolve(scene_name: &str) -> Value {
    let s = scene(scene_name);
    let curves = curves_of(s);
    let opts = Options::default();
    let (pairs, _) = build_pairs(&curves, s.width as f64, s.height as f64, &opts).expect("pairs");
    // Forward map: positions on the source curves, values on the targets.
    let positions: Vec<Point> = pairs.iter().map(|p| p.source).collect();
    let (w, h) = (s.width as f64, s.height as f64);
    let step = opts.step_for(w, h).expect("default step");
    // The preview's mesh: with the extra lines where curve points crowd.
    let grid = restyle_warp::mesh::Grid::around(w, h, step, &positions);
    // The preview's path: factor (in single precision for the harmonic
    // map), solve in single precision without refinement; the refined
    // (double-precision) re-solve for comparison.
    let (mut cold, mut warm, mut warm64, mut err) = (vec![], vec![], vec![], 0.0f64);
    for k in 0..11 {
        let values: Vec<Point> = pairs
            .iter()
            .map(|p| p.source.lerp(p.target, (k + 1) as f64 / 11.0))
            .collect();
        let t = Instant::now();
        let mut sys =
            System::factor(grid.clone(), &positions, Smoothness::Harmonic).expect("factor");
        sys.keep_single();
        let _ = sys.solve_single(&values);
        cold.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        let single = sys.solve_single(&values);
        warm.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        let double = sys.solve(&values);
        warm64.push(t.elapsed().as_secs_f64() * 1e3);
        for (a, b) in single.values.iter().zip(&double.values) {
            err = err.max(a.distance(*b));
        }
    }
    json!({"cold_ms": median(cold), "warm_ms": median(warm), "warm_double_ms": median(warm64), "single_err_px": err})
}

/// Resampling alone (map solved once, then `warp_image` timed): the figure
/// to set against `cv2.remap`, which is also handed a finished map.
fn resample_only(scene_name: &str, reps: usize) -> Value {
    let s = scene(scene_name);
    let curves = curves_of(s);
    let opts = Options::default();
    let (w, h) = (s.width as f64, s.height as f64);
    let (pairs, _) = build_pairs(&curves, w, h, &opts).expect("pairs");
    let map = restyle_warp::warp::inverse_map(&pairs, w, h, &opts).expect("map");
    let ramp = coordinate_ramp(s.width, s.height);
    let times: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            let out = warp_image(&ramp, &map, Interpolation::Bilinear);
            let ms = t.elapsed().as_secs_f64() * 1e3;
            std::hint::black_box(out);
            ms
        })
        .collect();
    json!({"resample_only_ms": median(times)})
}

fn spawn(args: &[&str]) -> Value {
    let exe = std::env::current_exe().expect("own path");
    let out = Command::new(exe).args(args).output().expect("spawn");
    if !out.status.success() {
        return json!({"error": String::from_utf8_lossy(&out.stderr).trim().to_string()});
    }
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| json!({"error": e.to_string()}))
}

fn write_scene_files(s: Scene, dir: &Path) {
    std::fs::create_dir_all(dir).expect("out dir");
    let file = CurvesFile {
        curves: curves_of(s),
        ..Default::default()
    };
    std::fs::write(dir.join("curves.json"), file.to_json()).expect("write curves");
    let ramp = coordinate_ramp(s.width, s.height);
    let Pixels::U16(v) = ramp.pixels() else {
        unreachable!()
    };
    image::ImageBuffer::<image::Rgb<u16>, _>::from_raw(s.width, s.height, v.clone())
        .expect("sized")
        .save(dir.join("ramp.png"))
        .expect("write ramp");
}

fn peer_results(s: Scene, dir: &Path) -> Vec<(String, Value)> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("peers.py");
    let status = Command::new("python3").arg(&script).arg(dir).status();
    if !status.is_ok_and(|s| s.success()) {
        eprintln!("warp-bench: peers.py failed for {}", dir.display());
    }
    let curves = curves_of(s);
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir) else {
        return out;
    };
    let mut names: Vec<PathBuf> = rd.filter_map(|e| e.ok()).map(|e| e.path()).collect();
    names.sort();
    for p in names {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let Some(peer) = name
            .strip_prefix("peer-")
            .and_then(|n| n.strip_suffix(".json"))
        else {
            continue;
        };
        let info: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let png = dir.join(format!("peer-{peer}.png"));
        let mut m = match image::open(&png) {
            Ok(img) => {
                let rgb = img.to_rgb16();
                let im = Image::new(
                    s.width,
                    s.height,
                    restyle_sdk::ColorLayout::Rgb,
                    Pixels::U16(rgb.into_raw()),
                )
                .expect("sized");
                metrics(&im, &curves)
            }
            Err(_) => json!({}),
        };
        for (k, v) in info.as_object().unwrap() {
            m[k] = v.clone();
        }
        out.push((peer.to_string(), m));
    }
    out
}

fn cell(v: &Value, key: &str, digits: usize) -> String {
    match v.get(key).and_then(Value::as_f64) {
        Some(x) => format!("{x:.digits$}"),
        None => "–".into(),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("run-one") => {
            println!("{}", run_one(&args[1], &args[2]));
            return;
        }
        Some("resample") => {
            println!("{}", resample_only(&args[1], 11));
            return;
        }
        Some("resolve") => {
            println!("{}", resolve(&args[1]));
            return;
        }
        _ => {}
    }
    let quick = args.iter().any(|a| a == "--quick");
    let peers = args.iter().any(|a| a == "--peers");
    let out_dir = args
        .iter()
        .position(|a| a == "--out")
        .map(|i| PathBuf::from(&args[i + 1]))
        .unwrap_or_else(|| PathBuf::from("target/warp-bench"));
    println!(
        "| scene | method | fidelity mean px | fidelity max px | border drift px | far-field mean px | folded px | solve ms | resample ms | total ms | peak MiB |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    // moderate/restyle's total time and memory, for the 24 MP ratios.
    let mut base: Option<(f64, f64)> = None;
    for s in SCENES {
        if quick && s.name == "large" {
            continue;
        }
        let mut rows: Vec<(String, Value)> = Vec::new();
        for m in METHODS {
            if m == "restyle-r4" && s.name != "large" {
                // The default step is 4 px up to 1500 px: the same run.
                continue;
            }
            if m == "paper" && s.name == "large" {
                // The banded LU needs ~24 GB and hours here: not run.
                rows.push((m.into(), json!({"note": "not run: banded LU needs ~24 GB"})));
                continue;
            }
            eprintln!("warp-bench: {} / {m}", s.name);
            rows.push((m.into(), spawn(&["run-one", s.name, m])));
        }
        if peers && s.name != "large" {
            let dir = out_dir.join(s.name);
            write_scene_files(s, &dir);
            rows.extend(peer_results(s, &dir));
        }
        let mut notes = Vec::new();
        for (m, v) in &rows {
            if let Some(n) = v.get("note").and_then(Value::as_str) {
                notes.push(format!("{m}: {n}"));
            }
            let measured = v.get("total_ms").or(v.get("resample_ms")).is_some();
            if let Some(e) = v.get("error").and_then(Value::as_str).filter(|_| !measured) {
                println!(
                    "| {} | {m} | error: {} |  |  |  |  |  |  |  |  |",
                    s.name,
                    e.replace('\n', " ")
                );
                continue;
            }
            if !measured {
                continue;
            }
            println!(
                "| {} | {m} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                s.name,
                cell(v, "fidelity_mean", 3),
                cell(v, "fidelity_max", 3),
                cell(v, "border_max", 3),
                cell(v, "far_mean", 3),
                cell(v, "folded_px", 0),
                cell(v, "solve_ms", 1),
                cell(v, "resample_ms", 1),
                cell(v, "total_ms", 1),
                cell(v, "peak_mib", 0),
            );
        }
        for n in notes {
            println!("\n- {}: {n}", s.name);
        }
        // Ratios against the baselines measured in this same run.
        let get = |name: &str, key: &str| {
            rows.iter()
                .find(|(m, _)| m == name)
                .and_then(|(_, v)| v.get(key)?.as_f64())
        };
        if let (Some(ours), Some(paper)) = (get("restyle", "total_ms"), get("paper", "total_ms")) {
            println!(
                "\n{}: restyle total is {:.1}× faster than solver=paper",
                s.name,
                paper / ours
            );
        }
        if let (Some(ours), Some(im)) = (
            get("restyle", "total_ms"),
            get("imagemagick-shepards", "total_ms"),
        ) {
            println!(
                "{}: restyle total is {:.1}× faster than ImageMagick Shepards",
                s.name,
                im / ours
            );
        }
        if let (Some(ours), Some(cv)) = (
            get("restyle", "resample_ms"),
            get("cv2-remap", "resample_ms"),
        ) {
            println!(
                "{}: restyle resampling is {:.2}× cv2.remap's time",
                s.name,
                ours / cv
            );
        }
        if s.name == "moderate" {
            base = get("restyle", "total_ms").zip(get("restyle", "peak_mib"));
        }
        if let (Some((t0, m0)), "large") = (base, s.name) {
            for m in ["restyle", "restyle-r4"] {
                if let (Some(t), Some(mem)) = (get(m, "total_ms"), get(m, "peak_mib")) {
                    println!(
                        "large: {m} takes {:.1}× the time and {:.1}× the memory of moderate/restyle (16× the pixels)",
                        t / t0,
                        mem / m0
                    );
                }
            }
        }
        let r = spawn(&["resolve", s.name]);
        if let (Some(c), Some(w), Some(w64), Some(e)) = (
            r["cold_ms"].as_f64(),
            r["warm_ms"].as_f64(),
            r["warm_double_ms"].as_f64(),
            r["single_err_px"].as_f64(),
        ) {
            println!(
                "{}: forward-map cold solve {c:.1} ms, target-only re-solve {w:.1} ms ({:.1}× faster; single precision, {e:.3} px max from the refined map, whose re-solve takes {w64:.1} ms: {:.1}×)\n",
                s.name,
                c / w,
                c / w64
            );
        }
    }
}
