//! `detect-eval`: runs `detect` over a folder of images with a
//! `ground_truth.json` (the format of `../shared/data`, see its
//! ANNOTATION.md) and prints, per image and overall, wheel centre and
//! radius errors, key-point errors, line distances and time.
//!
//! ```text
//! cargo run --release -p restyle-detect-eval -- DIR [--debug OUT] [--template IDS|KIND] [--verbose]
//! ```
//! Images are looked for in `DIR/images/` and `DIR/`. Errors are relative:
//! wheels as % of the image width (radius as % of the true radius), key
//! points and lines as % of the car's length (front tip to rear tip).

use std::path::{Path, PathBuf};
use std::time::Instant;

use restyle_detect::fit::dist;
use restyle_detect::{Options, detect_any, load_templates};
use restyle_sdk::{BezierChain, Host};
use serde_json::Value;

fn xy(v: &Value) -> Option<[f64; 2]> {
    let a = v.as_array()?;
    Some([a.first()?.as_f64()?, a.get(1)?.as_f64()?])
}

fn seg_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist(p, [a[0] + t * dx, a[1] + t * dy])
}

/// Mean distance from points along the detected curve to the polyline.
fn line_distance(curve: &BezierChain, poly: &[[f64; 2]]) -> f64 {
    let n = curve.segment_count() as f64;
    let samples = 200;
    (0..=samples)
        .map(|k| {
            let q = curve.eval(k as f64 / samples as f64 * n);
            poly.windows(2)
                .map(|w| seg_dist([q.x, q.y], w[0], w[1]))
                .fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>()
        / (samples + 1) as f64
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// `items` formatted one by one, comma-separated.
fn joined<T>(items: &[T], f: impl Fn(&T) -> String) -> String {
    items.iter().map(f).collect::<Vec<_>>().join(", ")
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("–".into(), |x| format!("{x:.2}"))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(dir) = args.first().filter(|a| !a.starts_with("--")) else {
        eprintln!("usage: detect-eval DIR [--debug OUT] [--template ID] [--verbose]");
        std::process::exit(2);
    };
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let dir = PathBuf::from(dir);
    let debug = flag("--debug").map(PathBuf::from);
    let verbose = args.iter().any(|a| a == "--verbose");
    let template_id = flag("--template").unwrap_or_else(|| restyle_detect::DEFAULT_TEMPLATE.into());
    let gt_path = dir.join("ground_truth.json");
    let gt: Value = match std::fs::read_to_string(&gt_path)
        .map_err(|e| e.to_string())
        .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()))
    {
        Ok(v) => v,
        Err(e) => {
            eprintln!("detect-eval: {}: {e}", gt_path.display());
            std::process::exit(2);
        }
    };
    let templates = match load_templates(&template_id) {
        Ok((t, notes)) => {
            for n in notes {
                eprintln!("detect-eval: {n}");
            }
            t
        }
        Err(e) => {
            eprintln!("detect-eval: {e}");
            std::process::exit(2);
        }
    };
    let find = |name: &str| -> Option<PathBuf> {
        [dir.join("images").join(name), dir.join(name)]
            .into_iter()
            .find(|p| p.is_file())
    };
    println!(
        "| image | eval | template | confidence | wheel centre err % W | wheel radius err % | key points median err % L | roof % L | belt % L | rocker % L | ms |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let (mut all_c, mut all_r, mut all_k, mut times) = (vec![], vec![], vec![], vec![]);
    let mut lines: std::collections::BTreeMap<&str, Vec<f64>> = Default::default();
    let mut negatives = Vec::new();
    let mut stages = Vec::new();
    let (mut cars, mut with_wheels) = (0, 0);
    for (name, truth) in gt.as_object().into_iter().flatten() {
        if name.starts_with('_') {
            continue;
        }
        let Some(path) = find(name) else {
            eprintln!("detect-eval: {name}: not found in {}", dir.display());
            continue;
        };
        let img = match restyle_host::imageio::read_image(&path) {
            Ok(i) => i,
            Err(e) => {
                eprintln!("detect-eval: {e}");
                continue;
            }
        };
        let width = img.width() as f64;
        let mut opts = Options::default();
        if let Some(d) = &debug {
            opts.debug = Some(d.join(Path::new(name).file_stem().unwrap_or_default()));
        }
        let t = Instant::now();
        let found = detect_any(&img, &templates, &opts, &Host::detached());
        let used = found.template.rsplit('.').next().unwrap_or("").to_owned();
        let ms = t.elapsed().as_secs_f64() * 1e3;
        times.push(ms);
        stages.push(format!(
            "{name}: {}",
            joined(&found.timings, |(s, t)| format!("{s} {t:.0}"))
        ));
        let eval = truth.get("eval").and_then(Value::as_str).unwrap_or("");
        if eval == "negative" {
            negatives.push((name.clone(), found.confidence, found.curves.len()));
            println!(
                "| {name} | negative | {used} | {:.2} | – | – | – | – | – | – | {ms:.0} |",
                found.confidence
            );
            continue;
        }
        cars += 1;
        if found.wheels.len() == 2 {
            with_wheels += 1;
        }
        // Wheels, matched front-to-front.
        let (mut ce, mut re) = (vec![], vec![]);
        for (k, w) in truth["wheels"].as_array().into_iter().flatten().enumerate() {
            let (Some(cx), Some(cy), Some(r)) =
                (w["cx"].as_f64(), w["cy"].as_f64(), w["r_tire"].as_f64())
            else {
                continue;
            };
            if let Some(d) = found.wheels.get(k) {
                ce.push(dist([d.cx, d.cy], [cx, cy]) / width * 100.0);
                re.push((d.r - r).abs() / r * 100.0);
            }
        }
        let kps = &truth["keypoints"];
        let length = match (xy(&kps["front_tip"]["xy"]), xy(&kps["rear_tip"]["xy"])) {
            (Some(a), Some(b)) => dist(a, b),
            _ => width,
        };
        let mut ke = vec![];
        let mut detail = Vec::new();
        for (k, v) in kps.as_object().into_iter().flatten() {
            if let (Some(t), Some(d)) = (xy(&v["xy"]), found.keypoints.get(k)) {
                let e = dist(t, *d) / length * 100.0;
                ke.push(e);
                detail.push(format!("{k} {e:.1}"));
            }
        }
        if verbose {
            eprintln!(
                "{name}: templates by confidence: {}",
                joined(&found.ranking, |(id, c)| format!("{id} {c:.3}"))
            );
            eprintln!(
                "{name}: key point errors (% of length): {}",
                detail.join(", ")
            );
            eprintln!(
                "{name}: curve confidence: {}",
                joined(&found.curve_confidence, |(l, c)| format!("{l} {c:.2}"))
            );
        }
        let mut cells = Vec::new();
        for label in ["roof_line", "belt_line", "rocker_line"] {
            let poly: Option<Vec<[f64; 2]>> = truth["polylines"][label]
                .as_array()
                .map(|a| a.iter().filter_map(xy).collect());
            let curve = found.curves.iter().find(|c| c.label == label);
            let d = match (poly, curve) {
                (Some(p), Some(c)) if p.len() >= 2 => {
                    Some(line_distance(&c.source, &p) / length * 100.0)
                }
                _ => None,
            };
            if let Some(d) = d {
                lines.entry(label).or_default().push(d);
            }
            cells.push(fmt(d));
        }
        let max = |v: &[f64]| {
            v.iter()
                .copied()
                .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
        };
        println!(
            "| {name} | {eval} | {used} | {:.2} | {} | {} | {} | {} | {ms:.0} |",
            found.confidence,
            fmt(max(&ce)),
            fmt(max(&re)),
            fmt(median(ke.clone())),
            cells.join(" | ")
        );
        all_c.extend(ce);
        all_r.extend(re);
        if let Some(k) = median(ke) {
            all_k.push(k);
        }
    }
    println!();
    println!("overall: both wheels found on {with_wheels} of {cars} car images");
    println!(
        "overall (where found): wheel centre error max {} % of width (target ≤ 2), radius error max {} % (≤ 10), \
         key points median of per-image medians {} % of length (≤ 3), time median {} ms (< 1000)",
        fmt(all_c.iter().copied().reduce(f64::max)),
        fmt(all_r.iter().copied().reduce(f64::max)),
        fmt(median(all_k)),
        fmt(median(times))
    );
    for (label, v) in &lines {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        println!(
            "overall: {label} mean distance {mean:.2} % of length over {} images (≤ 1.5)",
            v.len()
        );
    }
    println!();
    println!("stage times (ms):");
    for s in stages {
        println!("- {s}");
    }
    for (name, conf, n) in negatives {
        println!(
            "negative: {name}: confidence {conf:.2} (threshold {:.2}), {n} curves {}",
            Options::default().min_confidence,
            if n == 0 { "✓" } else { "✗" }
        );
    }
}
