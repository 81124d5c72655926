//! `detect-eval`: runs `detect` over a folder of images with a
//! `ground_truth.json` (the format of `../shared/data`, see its
//! ANNOTATION.md) and prints, per image and overall, wheel centre and
//! radius errors, key-point errors, line distances and time.
//!
//! ```text
//! cargo run --release -p restyle-detect-eval -- DIR [--debug OUT] [--template IDS|KIND] [--verbose] [--perturb] [--only TEXT]
//! ```
//! Images are looked for in `DIR/images/` and `DIR/`. Errors are relative:
//! wheels as % of the image width (radius as % of the true radius), key
//! points and lines as % of the car's length (front tip to rear tip).
//! `--perturb` then runs every image again as [`perturb`] varies it
//! (scaled, padded, lit, noisy, recompressed) and prints how the scores
//! move.

mod perturb;
mod report;
mod synth;

use std::path::{Path, PathBuf};
use std::time::Instant;

use restyle_detect::fit::{dist, to_run};
use restyle_detect::{Detection, Options, detect_any, load_templates};
use restyle_sdk::{BezierChain, Host, Point};
use serde_json::Value;

/// The lines scored, in the table's order.
const LINES: [&str; 3] = ["roof_line", "belt_line", "rocker_line"];

/// One detection against its ground truth.
struct Scores {
    wheels: bool,
    /// Worst wheel centre error, % of the width.
    centre: Option<f64>,
    /// Worst tyre radius error, % of the radius.
    radius: Option<f64>,
    /// Median key-point error, % of the car's length.
    keypoints: Option<f64>,
    /// Per key point, for `--verbose`.
    detail: Vec<String>,
    /// Per key point, its signed error in % of the car's length: x
    /// positive towards the truth's rear, y positive down (`--keypoints`).
    signed: Vec<(String, [f64; 2])>,
    /// Mean distance of each of [`LINES`], % of the car's length.
    lines: [Option<f64>; 3],
    /// The wheels were found but front and rear swapped (the facing
    /// decision failed): matched the other way round they are within
    /// the centre target.
    swapped: bool,
}

/// Score `found` (in some image's pixels; `back` takes its points, and
/// `back_length` its radii, to the ground truth's) against `truth`.
fn score(
    found: &Detection,
    truth: &Value,
    width: f64,
    back: &dyn Fn([f64; 2]) -> [f64; 2],
    back_length: &dyn Fn(f64) -> f64,
) -> Scores {
    // Wheels, matched front-to-front.
    let (mut ce, mut re) = (vec![], vec![]);
    let mut crossed = vec![];
    let truth_wheels = truth["wheels"].as_array().map_or(0, Vec::len);
    for (k, w) in truth["wheels"].as_array().into_iter().flatten().enumerate() {
        let (Some(cx), Some(cy), Some(r)) =
            (w["cx"].as_f64(), w["cy"].as_f64(), w["r_tire"].as_f64())
        else {
            continue;
        };
        if let Some(d) = found
            .wheels
            .get((truth_wheels.max(1) - 1).saturating_sub(k))
        {
            crossed.push(dist(back([d.cx, d.cy]), [cx, cy]) / width * 100.0);
        }
        if let Some(d) = found.wheels.get(k) {
            ce.push(dist(back([d.cx, d.cy]), [cx, cy]) / width * 100.0);
            let signed = (back_length(d.r) - r) / r * 100.0;
            re.push(signed.abs());
            if std::env::var_os("RESTYLE_EVAL_KP_XY").is_some() {
                eprintln!("RADIUS\t{k}\t{signed:.2}");
            }
        }
    }
    let kps = &truth["keypoints"];
    let length = match (xy(&kps["front_tip"]["xy"]), xy(&kps["rear_tip"]["xy"])) {
        (Some(a), Some(b)) => dist(a, b),
        _ => width,
    };
    // KPXY's x runs from the truth's front to its rear, so tallies over
    // pictures facing either way add up.
    let rearward = match (xy(&kps["front_tip"]["xy"]), xy(&kps["rear_tip"]["xy"])) {
        (Some(a), Some(b)) if b[0] < a[0] => -1.0,
        _ => 1.0,
    };
    let mut ke = vec![];
    let mut detail = Vec::new();
    let mut signed = Vec::new();
    for (k, v) in kps.as_object().into_iter().flatten() {
        if let (Some(t), Some(d)) = (xy(&v["xy"]), found.keypoints.get(k)) {
            let e = dist(t, back(*d)) / length * 100.0;
            ke.push(e);
            detail.push(format!("{k} {e:.1}"));
            let d = back(*d);
            let ax = rearward * (d[0] - t[0]) / length * 100.0;
            let ay = (d[1] - t[1]) / length * 100.0;
            signed.push((k.clone(), [ax, ay]));
            if std::env::var_os("RESTYLE_EVAL_KP_XY").is_some() {
                eprintln!("KPXY\t{k}\t{ax:.2}\t{ay:.2}");
            }
        }
    }
    let lines = LINES.map(|label| {
        let poly: Vec<[f64; 2]> = truth["polylines"][label]
            .as_array()?
            .iter()
            .filter_map(xy)
            .collect();
        let curve = found.curves.iter().find(|c| c.label == label)?;
        let mut chain = curve.source.clone();
        for p in chain.points_mut() {
            let q = back([p.x, p.y]);
            *p = Point::new(q[0], q[1]);
        }
        (poly.len() >= 2).then(|| line_distance(&chain, &poly) / length * 100.0)
    });
    let max = |v: &[f64]| v.iter().copied().reduce(f64::max);
    let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    Scores {
        swapped: found.wheels.len() == 2
            && crossed.len() == 2
            && worst(&crossed) <= 2.0
            && worst(&ce) > 2.0,
        wheels: found.wheels.len() == 2,
        centre: max(&ce),
        radius: max(&re),
        keypoints: median(ke),
        detail,
        signed,
        lines,
    }
}

fn xy(v: &Value) -> Option<[f64; 2]> {
    let a = v.as_array()?;
    Some([a.first()?.as_f64()?, a.get(1)?.as_f64()?])
}

/// Mean distance from points along the detected curve to the polyline,
/// the points spaced evenly by arc length (about 200 of them). Spaced by
/// the chain's parameter instead, as before 2026-12-18, every Bézier
/// segment weighed the same however short: a curve whose fit put two of
/// its three segments on a short overrun past the truth's end scored as
/// if two thirds of it lay there.
fn line_distance(curve: &BezierChain, poly: &[[f64; 2]]) -> f64 {
    let length = curve.arc_length();
    if length.is_nan() || length <= 0.0 {
        return to_run(curve.start(), poly).1;
    }
    let samples = curve.sample_by_arc_step(length / 200.0);
    samples.iter().map(|s| to_run(s.point, poly).1).sum::<f64>() / samples.len().max(1) as f64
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

/// What `--help` prints.
const HELP: &str = "\
detect-eval: scores `detect` against ground truth (docs/benchmarks.md).

usage: detect-eval DIR [DIR ...] [OPTIONS]
       detect-eval synth DIR [--count N] [--seed S] [--max-width PX]

Each DIR holds pictures and a ground_truth.json in the format of
../shared/data/ground_truth.json; the report (Markdown, on stdout) gives
each set side by side, by body kind and by condition.

options:
  --images             one row per picture
  --only TEXT          only the pictures whose file name contains TEXT
  --group NAME         only one body kind or condition (e.g. small, bus)
  --template IDS|KIND  the templates to try (default: every car and motorcycle)
  --perturb            also score scaled, noisy, re-toned and JPEG copies
  --cues               no detection: only tally the facing cues (red lamp,
                       headlamp) on the truth's wheels, about a minute
  --debug OUT          write each stage's picture under OUT/NAME/
  --verbose            per picture: templates by confidence, the confidence and
                       its evidence, key point errors, curve confidences
  --keypoints          per set, each key point's signed error by body kind
                       (medians; x positive towards the rear, y down)
  -h, --help           this text

With RESTYLE_EVAL_KP_XY=1 set, each key point's signed x error (positive
towards the truth's rear) and y error (positive down), in % of length, also
goes to stderr as a tab-separated KPXY line, for tallies of one's own;
each wheel's signed radius error (% of the true tyre radius, positive when
too large) as a RADIUS line.

synth: draws N synthetic side views (default 300) from seed S (default 1)
into DIR with exact ground truth; --max-width caps their width.
";

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        print!("{HELP}");
        return;
    }
    if args.first().map(String::as_str) == Some("synth") {
        synth_command(&args[1..]);
        return;
    }
    let usage = "usage: detect-eval DIR [DIR ...] [--debug OUT] [--template IDS|KIND] [--verbose] [--images] [--keypoints] [--perturb] [--cues] [--only TEXT] [--group KIND|CONDITION]\n       detect-eval synth DIR [--count N] [--seed S] [--max-width PX]";
    let valued = ["--debug", "--template", "--only", "--group"];
    let mut dirs: Vec<PathBuf> = Vec::new();
    let mut k = 0;
    while k < args.len() {
        let a = &args[k];
        if valued.contains(&a.as_str()) {
            k += 2;
            continue;
        }
        if a.starts_with("--") {
            if ![
                "--verbose",
                "--images",
                "--perturb",
                "--cues",
                "--keypoints",
            ]
            .contains(&a.as_str())
            {
                eprintln!("detect-eval: unknown option {a}\n{usage}");
                std::process::exit(2);
            }
        } else {
            dirs.push(PathBuf::from(a));
        }
        k += 1;
    }
    if dirs.is_empty() {
        eprintln!("{usage}");
        std::process::exit(2);
    }
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let debug = flag("--debug").map(PathBuf::from);
    let verbose = args.iter().any(|a| a == "--verbose");
    let perturbed = args.iter().any(|a| a == "--perturb");
    // Only the facing cues on the true wheels, no detection (fast: for
    // judging the cues' constants apart from the wheel search).
    let cues_only = args.iter().any(|a| a == "--cues");
    // Only the images whose file name contains this (the summaries then
    // cover those alone).
    let only = flag("--only");
    // Only the pictures of this body kind or report group (synthetic sets).
    let group = flag("--group");
    let template_id = flag("--template").unwrap_or_else(|| restyle_detect::DEFAULT_TEMPLATE.into());
    let templates = match load_templates(&template_id) {
        Ok((mut t, notes)) => {
            for n in notes {
                eprintln!("detect-eval: {n}");
            }
            // The repository's own templates where they exist, not copies
            // staged beside an executable earlier (`target/release/
            // templates/`, found first on the template path): a benchmark
            // measures the templates as they are being edited.
            let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../templates");
            let (fresh, _) = restyle_sdk::paths::read_templates(&[repo]);
            for t in &mut t {
                if let Some((f, _)) = fresh.iter().find(|(f, _)| f.id == t.id) {
                    *t = f.clone();
                }
            }
            t
        }
        Err(e) => {
            eprintln!("detect-eval: {e}");
            std::process::exit(2);
        }
    };
    let mut rows: Vec<report::Row> = Vec::new();
    let mut stages = Vec::new();
    // The images found, for `--perturb`.
    let mut cases: Vec<(String, PathBuf, Value)> = Vec::new();
    let mut cue_tally: Vec<(String, String, [Option<bool>; 2])> = Vec::new();
    for dir in &dirs {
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
        let set = report::set_name(dir, &gt);
        let find = |name: &str| -> Option<PathBuf> {
            [dir.join("images").join(name), dir.join(name)]
                .into_iter()
                .find(|p| p.is_file())
        };
        let entries: Vec<(&String, &Value)> = gt
            .as_object()
            .into_iter()
            .flatten()
            .filter(|(name, truth)| {
                !name.starts_with('_')
                    && only.as_ref().is_none_or(|o| name.contains(o.as_str()))
                    && group.as_ref().is_none_or(|g| {
                        let s = &truth["synth"];
                        s["kind"].as_str() == Some(g.as_str())
                            || s["groups"]
                                .as_array()
                                .is_some_and(|v| v.iter().any(|x| x.as_str() == Some(g.as_str())))
                    })
            })
            .collect();
        let total = entries.len();
        for (n, (name, truth)) in entries.into_iter().enumerate() {
            if total > 20 && (n + 1) % 50 == 0 {
                eprintln!("detect-eval: {set}: {} of {total}", n + 1);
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
            if cues_only {
                let votes = report::lamps_on_truth(&img, truth);
                cue_tally.push((set.clone(), name.clone(), votes));
                continue;
            }
            let width = img.width() as f64;
            let mut opts = Options::default();
            if let Some(d) = &debug {
                opts.debug = Some(d.join(Path::new(name).file_stem().unwrap_or_default()));
            }
            if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
                eprintln!("trace-image {name}");
            }
            let t = Instant::now();
            let found = detect_any(&img, &templates, &opts, &Host::detached());
            let ms = t.elapsed().as_secs_f64() * 1e3;
            // Detection hands its stage images back; a host writes them,
            // and so does this tool.
            for (path, stage) in &found.debug_images {
                let restyle_sdk::Pixels::U8(px) = stage.pixels() else {
                    continue;
                };
                let saved = path
                    .parent()
                    .map_or(Ok(()), std::fs::create_dir_all)
                    .map_err(|e| e.to_string())
                    .and_then(|()| {
                        image::RgbaImage::from_raw(stage.width(), stage.height(), px.clone())
                            .ok_or_else(|| "buffer size".to_owned())?
                            .save(path)
                            .map_err(|e| e.to_string())
                    });
                if let Err(e) = saved {
                    eprintln!("detect-eval: {}: {e}", path.display());
                }
            }
            let [lamp, headlamp] = report::lamps_on_truth(&img, truth);
            drop(img);
            stages.push(format!(
                "{name}: {}",
                joined(&found.timings, |(s, t)| format!("{s} {t:.0}"))
            ));
            let sc = score(&found, truth, width, &|p| p, &|r| r);
            if verbose {
                eprintln!(
                    "{name}: templates by confidence: {}",
                    joined(&found.ranking, |(id, c)| format!("{id} {c:.3}"))
                );
                eprintln!(
                    "{name}: key point errors (% of length): {}",
                    sc.detail.join(", ")
                );
                eprintln!(
                    "{name}: evidence: confidence {:.4} {}",
                    found.confidence,
                    joined(&found.evidence, |(l, c)| format!("{l} {c:.4}"))
                );
                eprintln!(
                    "{name}: curve confidence: {}",
                    joined(&found.curve_confidence, |(l, c)| format!("{l} {c:.2}"))
                );
            }
            let mut row = report::Row::new(&set, name, truth, &found, sc, ms, width);
            row.lamp = lamp;
            row.headlamp = headlamp;
            rows.push(row);
            cases.push((name.clone(), path, truth.clone()));
        }
    }
    if cues_only {
        report::print_cues(&cue_tally);
        return;
    }
    if let (Some(o), true) = (&only, cases.is_empty()) {
        eprintln!(
            "detect-eval: --only {o}: no image named in the ground truth has that in its name"
        );
        std::process::exit(2);
    }
    let per_image = args.iter().any(|a| a == "--images") || rows.len() <= 20;
    report::print(&rows, per_image, Options::default().min_confidence);
    if args.iter().any(|a| a == "--keypoints") {
        print!("{}", report::keypoint_tables(&rows));
    }
    if per_image {
        println!();
        println!("stage times (ms):");
        for s in stages {
            println!("- {s}");
        }
    }
    if perturbed {
        stability(&cases, &templates, debug.as_deref());
    }
}

/// `--perturb`: every image again, once per [`perturb::NAMES`] variant,
/// scored in the original's pixels; then per variant the overall figures
/// and whether every target of the unperturbed run still holds.
fn stability(
    cases: &[(String, PathBuf, Value)],
    templates: &[restyle_sdk::template::Template],
    debug: Option<&Path>,
) {
    println!();
    println!("stability (--perturb): each image varied, scored against the same ground truth");
    println!();
    println!(
        "| image | variant | template | confidence | wheel centre err % W | wheel radius err % | key points median err % L | roof % L | belt % L | rocker % L |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let threshold = Options::default().min_confidence;
    // Each original decoded once, for all its variants.
    let originals: Vec<(&String, image::DynamicImage, &Value)> = cases
        .iter()
        .filter_map(|(name, path, truth)| match image::open(path) {
            Ok(i) => Some((name, i, truth)),
            Err(e) => {
                eprintln!("detect-eval: {}: {e}", path.display());
                None
            }
        })
        .collect();
    let mut summary = Vec::new();
    for variant in perturb::NAMES {
        let (mut cars, mut wheels, mut negatives_ok, mut negatives) = (0, 0, 0, 0);
        let (mut c, mut r, mut k) = (vec![], vec![], vec![]);
        let mut lines: [Vec<f64>; 3] = Default::default();
        for (name, original, truth) in &originals {
            let v = match perturb::make(original, variant) {
                Ok(v) => v,
                Err(why) => {
                    println!("| {name} | {variant} | not run: {why} | | | | | | | |");
                    continue;
                }
            };
            let mut opts = Options::default();
            if let Some(d) = debug {
                // `OUT/<image stem>-<variant>`, the variant's name in plain characters.
                let tag: String = variant
                    .chars()
                    .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
                    .collect();
                let stem = Path::new(name)
                    .file_stem()
                    .unwrap_or_default()
                    .to_string_lossy();
                opts.debug = Some(d.join(format!("{stem}-{tag}")));
            }
            let found = detect_any(&v.pixels, templates, &opts, &Host::detached());
            let used = found.template.rsplit('.').next().unwrap_or("").to_owned();
            if truth.get("eval").and_then(Value::as_str) == Some("negative") {
                negatives += 1;
                if found.curves.is_empty() && found.confidence < threshold {
                    negatives_ok += 1;
                }
                println!(
                    "| {name} | {variant} | {used} | {:.2} | – | – | – | – | – | – |",
                    found.confidence
                );
                continue;
            }
            cars += 1;
            let width = original.width() as f64;
            let sc = score(&found, truth, width, &|p| v.back(p), &|x| v.back_length(x));
            if sc.wheels {
                wheels += 1;
            }
            c.extend(sc.centre);
            r.extend(sc.radius);
            k.extend(sc.keypoints);
            for (all, d) in lines.iter_mut().zip(sc.lines) {
                all.extend(d);
            }
            println!(
                "| {name} | {variant} | {used} | {:.2} | {} | {} | {} | {} |",
                found.confidence,
                fmt(sc.centre),
                fmt(sc.radius),
                fmt(sc.keypoints),
                joined(&sc.lines, |d| fmt(*d)).replace(", ", " | ")
            );
        }
        let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        let (cmax, rmax, kmed) = (
            c.iter().copied().reduce(f64::max),
            r.iter().copied().reduce(f64::max),
            median(k),
        );
        let means = [mean(&lines[0]), mean(&lines[1]), mean(&lines[2])];
        let held = wheels == cars
            && cmax.is_some_and(|x| x <= 2.0)
            && rmax.is_some_and(|x| x <= 10.0)
            && kmed.is_some_and(|x| x <= 3.0)
            && means.iter().all(|m| m.is_some_and(|x| x <= 1.5))
            && negatives_ok == negatives;
        summary.push(format!(
            "{variant}: wheels on {wheels} of {cars}, centre max {} % W, radius max {} %, key points median {} % L, \
             roof / belt / rocker means {} % L, negatives {negatives_ok} of {negatives}: {}",
            fmt(cmax),
            fmt(rmax),
            fmt(kmed),
            joined(&means, |m| fmt(*m)).replace(", ", " / "),
            if held { "all targets hold ✓" } else { "a target fails ✗" }
        ));
    }
    println!();
    for line in summary {
        println!("stability: {line}");
    }
}

/// `detect-eval synth DIR [--count N] [--seed S]`.
fn synth_command(args: &[String]) {
    let usage = "usage: detect-eval synth DIR [--count N (300)] [--seed S (1)] [--max-width PX]";
    let Some(dir) = args.first().filter(|a| !a.starts_with("--")) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let number = |name: &str, default: u64| -> u64 {
        match args.iter().position(|a| a == name) {
            None => default,
            Some(i) => match args.get(i + 1).and_then(|v| v.parse().ok()) {
                Some(v) => v,
                None => {
                    eprintln!("detect-eval synth: {name} needs a whole number\n{usage}");
                    std::process::exit(2);
                }
            },
        }
    };
    let (count, seed) = (number("--count", 300) as usize, number("--seed", 1));
    let max_width = number("--max-width", u32::MAX as u64).min(u32::MAX as u64) as u32;
    match synth::generate(Path::new(dir), count, seed, max_width) {
        Ok(n) => eprintln!("synth: {n} scenes of seed {seed} in {dir}"),
        Err(e) => {
            eprintln!("detect-eval synth: {e}");
            std::process::exit(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use restyle_sdk::Point;

    #[test]
    fn a_line_is_scored_along_its_length_not_per_segment() {
        // Two segments: 100 px on the truth, then a 10 px hook 10 px off it.
        let curve = BezierChain::new(vec![
            Point::new(0.0, 0.0),
            Point::new(33.0, 0.0),
            Point::new(66.0, 0.0),
            Point::new(100.0, 0.0),
            Point::new(103.0, 3.0),
            Point::new(107.0, 7.0),
            Point::new(110.0, 10.0),
        ])
        .unwrap();
        let truth = [[0.0, 0.0], [100.0, 0.0]];
        let d = line_distance(&curve, &truth);
        // By arc length the hook is a tenth of the curve, its distances
        // up to 14 px: the mean is under 1 px. Per segment it was ~3.5 px.
        assert!(d > 0.1 && d < 1.0, "{d}");
    }
}
