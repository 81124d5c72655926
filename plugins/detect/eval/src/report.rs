//! The report: one row per picture, then per set (a folder: the real one,
//! a synthetic one) the targets of issue 14 by body kind and by picture
//! condition, the negatives, and how well confidence ranks correct
//! detections (ROC AUC).

use std::collections::BTreeMap;
use std::path::Path;

use restyle_detect::Detection;
use serde_json::Value;

use crate::{LINES, Scores, fmt, median};

/// The parts of [`Detection::evidence`] reported.
const EVIDENCE: [&str; 6] = [
    "anchor",
    "coverage",
    "chamfer",
    "found",
    "facing_margin",
    "agreement",
];

/// Targets: wheel centre ≤ 2 % of the width, radius ≤ 10 %, key points ≤
/// 3 % of the length (median), each line ≤ 1.5 % mean distance.
pub const CENTRE: f64 = 2.0;
pub const RADIUS: f64 = 10.0;
pub const KEYPOINTS: f64 = 3.0;
pub const LINE: f64 = 1.5;

pub struct Row {
    pub set: String,
    pub name: String,
    pub kind: String,
    pub groups: Vec<String>,
    /// full | partial | wheels | robustness | negative.
    pub eval: String,
    pub template: String,
    pub confidence: f64,
    pub margin: Option<f64>,
    /// Curves returned (a negative must have none).
    pub curves: usize,
    pub scores: Scores,
    /// Per line of [`LINES`]: whether the truth has it (and it is scored).
    pub expected: [bool; 3],
    pub ms: f64,
    pub width: f64,
    /// What the confidence was made from ([`Detection::evidence`]).
    pub evidence: Vec<(&'static str, f64)>,
    /// Middle axles found, and in the truth (`synth.other_wheels`).
    pub middle: (usize, usize),
    /// The red-lamp facing vote on the true wheels, where it votes:
    /// whether it names the truth's front (see [`lamps_on_truth`]).
    pub lamp: Option<bool>,
    /// The headlamp facing vote on the true wheels, likewise.
    pub headlamp: Option<bool>,
}

/// The lamp facing cues — red ([`restyle_detect::facing::lamp_vote`]) and
/// pale ([`restyle_detect::facing::headlamp_vote`]) — on the picture at
/// working size with the truth's outer wheels: for each, `Some(right)`
/// where it votes. This is how their constants are judged apart from the
/// wheel search (`tuning::LAMP_RED`, `tuning::HEADLAMP_GREY`).
pub fn lamps_on_truth(img: &restyle_sdk::Image, truth: &Value) -> [Option<bool>; 2] {
    pair_on_truth(img, truth).map_or([None, None], |(work, pair)| {
        let front = truth["front_is"].as_str();
        let right = |v: Option<&str>| v.map(|v| Some(v) == front);
        [
            right(restyle_detect::facing::lamp_vote(&work.rgb, &pair)),
            right(restyle_detect::facing::headlamp_vote(&work.rgb, &pair)),
        ]
    })
}

/// The picture at working size and the truth's outer wheels on it.
fn pair_on_truth(
    img: &restyle_sdk::Image,
    truth: &Value,
) -> Option<(
    restyle_detect::raster::Working,
    restyle_detect::hough::WheelPair,
)> {
    use restyle_detect::hough::{Circle, WheelPair};
    let wheels = truth["wheels"].as_array()?;
    let work = restyle_detect::raster::working(img);
    let circle = |w: &Value| {
        Some(Circle {
            cx: w["cx"].as_f64()? / work.scale,
            cy: w["cy"].as_f64()? / work.scale,
            r: w["r_tire"].as_f64()? / work.scale,
            score: 1.0,
        })
    };
    let (a, b) = (circle(wheels.first()?)?, circle(wheels.get(1)?)?);
    let (left, right) = if a.cx <= b.cx { (a, b) } else { (b, a) };
    let pair = WheelPair {
        left,
        right,
        score: 1.0,
        middle: [None, None],
    };
    Some((work, pair))
}

/// The facing cues on the true wheels, per set: how often each votes and
/// how often it is right, and where the headlamp votes without the red
/// lamp (what it adds), with the pictures it gets wrong.
pub fn print_cues(tally: &[(String, String, [Option<bool>; 2])]) {
    let mut sets: Vec<&str> = tally.iter().map(|t| t.0.as_str()).collect();
    sets.dedup();
    for set in sets {
        let of: Vec<_> = tally.iter().filter(|t| t.0 == set).collect();
        let count = |f: &dyn Fn(&[Option<bool>; 2]) -> bool| of.iter().filter(|t| f(&t.2)).count();
        println!(
            "{set}: on the true wheels of {} pictures: red lamp votes {}, right {}; headlamp votes {}, right {}; headlamp alone {}, right {}; the two disagree {}",
            of.len(),
            count(&|v| v[0].is_some()),
            count(&|v| v[0] == Some(true)),
            count(&|v| v[1].is_some()),
            count(&|v| v[1] == Some(true)),
            count(&|v| v[0].is_none() && v[1].is_some()),
            count(&|v| v[0].is_none() && v[1] == Some(true)),
            count(&|v| v[0].is_some() && v[1].is_some() && v[0] != v[1]),
        );
        let wrong: Vec<&str> = of
            .iter()
            .filter(|t| t.2[1] == Some(false))
            .map(|t| t.1.as_str())
            .collect();
        println!("{set}: headlamp wrong on: {}", wrong.join(", "));
        let alone: Vec<&str> = of
            .iter()
            .filter(|t| t.2[0].is_none() && t.2[1] == Some(true))
            .map(|t| t.1.as_str())
            .collect();
        println!("{set}: headlamp alone and right on: {}", alone.join(", "));
    }
}

/// A set's name: the folder's, with `(synthetic, seed S)` when made by
/// `detect-eval synth`.
pub fn set_name(dir: &Path, gt: &Value) -> String {
    let base = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| dir.display().to_string());
    match gt.get("_generator") {
        Some(g) => format!("{base} (synthetic, seed {})", g["seed"]),
        None => base,
    }
}

/// The body kind of a ground-truth entry: `synth.kind`, or the first word
/// of a hand-written `kind` ("car (5-door hatchback …)" → car).
fn kind_of(truth: &Value) -> String {
    if let Some(k) = truth["synth"]["kind"].as_str() {
        return k.into();
    }
    let k = truth["kind"].as_str().unwrap_or("");
    let word = k.split([' ', '(', ',']).next().unwrap_or("").to_lowercase();
    if truth["eval"].as_str() == Some("negative") {
        "non-vehicle".into()
    } else if word.is_empty() {
        "unknown".into()
    } else {
        word
    }
}

impl Row {
    pub fn new(
        set: &str,
        name: &str,
        truth: &Value,
        found: &Detection,
        scores: Scores,
        ms: f64,
        width: f64,
    ) -> Self {
        let eval = truth["eval"].as_str().unwrap_or("full").to_owned();
        let groups = match truth["synth"]["groups"].as_array() {
            Some(g) => g
                .iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect(),
            None => vec!["real".into()],
        };
        let expected = LINES.map(|l| {
            eval == "full"
                && truth["polylines"][l]
                    .as_array()
                    .is_some_and(|v| v.len() >= 2)
        });
        Self {
            set: set.into(),
            name: name.into(),
            kind: kind_of(truth),
            groups,
            eval,
            template: found.template.rsplit('.').next().unwrap_or("").to_owned(),
            confidence: found.confidence,
            margin: found.margin,
            curves: found.curves.len(),
            scores,
            expected,
            ms,
            width,
            evidence: found.evidence.clone(),
            middle: (
                found.middle_wheels.len(),
                truth["synth"]["other_wheels"]
                    .as_array()
                    .map_or(0, |v| v.len()),
            ),
            lamp: None,
            headlamp: None,
        }
    }

    pub fn negative(&self) -> bool {
        self.eval == "negative"
    }

    /// A negative left alone: no curves, confidence under the threshold.
    pub fn rejected(&self, threshold: f64) -> bool {
        self.curves == 0 && self.confidence < threshold
    }

    /// Both wheels within the targets.
    pub fn wheels_ok(&self) -> bool {
        self.scores.wheels
            && self.scores.centre.is_some_and(|c| c <= CENTRE)
            && self.scores.radius.is_some_and(|r| r <= RADIUS)
    }

    /// Line `k` met (None: not scored on this picture).
    pub fn line_ok(&self, k: usize) -> Option<bool> {
        self.expected[k].then(|| self.scores.lines[k].is_some_and(|d| d <= LINE))
    }

    /// Correct: wheels and every scored line within the targets.
    pub fn correct(&self) -> bool {
        self.wheels_ok() && (0..3).all(|k| self.line_ok(k) != Some(false))
    }
}

/// Percentage `a` of `b` as "a/b (p %)".
fn share(a: usize, b: usize) -> String {
    if b == 0 {
        "–".into()
    } else {
        format!("{a}/{b} ({:.0} %)", 100.0 * a as f64 / b as f64)
    }
}

/// ROC AUC of `score` separating `positive` from the rest (ties count
/// half); None without both classes.
pub fn auc(items: &[(f64, bool)]) -> Option<f64> {
    let pos: Vec<f64> = items.iter().filter(|i| i.1).map(|i| i.0).collect();
    let neg: Vec<f64> = items.iter().filter(|i| !i.1).map(|i| i.0).collect();
    if pos.is_empty() || neg.is_empty() {
        return None;
    }
    let mut wins = 0.0;
    for p in &pos {
        for n in &neg {
            wins += if p > n {
                1.0
            } else if p == n {
                0.5
            } else {
                0.0
            };
        }
    }
    Some(wins / (pos.len() * neg.len()) as f64)
}

/// One summary line over `rows` (vehicles only; negatives apart).
fn summary_cells(rows: &[&Row], threshold: f64) -> String {
    let vehicles: Vec<&&Row> = rows.iter().filter(|r| !r.negative()).collect();
    let negatives: Vec<&&Row> = rows.iter().filter(|r| r.negative()).collect();
    let wheels = vehicles.iter().filter(|r| r.wheels_ok()).count();
    let kp: Vec<f64> = vehicles.iter().filter_map(|r| r.scores.keypoints).collect();
    let line = |k: usize| {
        let scored: Vec<bool> = vehicles.iter().filter_map(|r| r.line_ok(k)).collect();
        share(scored.iter().filter(|&&b| b).count(), scored.len())
    };
    let mut ms: Vec<f64> = rows.iter().map(|r| r.ms).collect();
    ms.sort_by(f64::total_cmp);
    format!(
        "{} | {} | {} | {} | {} | {} | {} | {} | {} |",
        vehicles.len(),
        share(wheels, vehicles.len()),
        fmt(median(kp)),
        line(0),
        line(1),
        line(2),
        share(
            vehicles.iter().filter(|r| r.correct()).count(),
            vehicles.len()
        ),
        share(
            negatives.iter().filter(|r| r.rejected(threshold)).count(),
            negatives.len()
        ),
        fmt(median(ms)),
    )
}

const HEADER: &str = "| vehicles | wheels within targets | key points median % L | roof ≤ 1.5 % | belt ≤ 1.5 % | rocker ≤ 1.5 % | all targets | negatives rejected | ms median |";
const RULE: &str = "|---|---|---|---|---|---|---|---|---|---|";

/// Print the per-image table (when asked) and every set's summaries.
pub fn print(rows: &[Row], per_image: bool, threshold: f64) {
    if per_image {
        println!(
            "| set | image | eval | template | confidence | margin | wheel centre err % W | wheel radius err % | key points median err % L | roof % L | belt % L | rocker % L | ms |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        for r in rows {
            let s = &r.scores;
            println!(
                "| {} | {} | {} | {} | {:.2} | {} | {} | {} | {} | {} | {} | {} | {:.0} |",
                r.set,
                r.name,
                r.eval,
                r.template,
                r.confidence,
                fmt(r.margin),
                fmt(s.centre),
                fmt(s.radius),
                fmt(s.keypoints),
                fmt(s.lines[0]),
                fmt(s.lines[1]),
                fmt(s.lines[2]),
                r.ms
            );
        }
        println!();
    }
    let mut sets: Vec<&str> = rows.iter().map(|r| r.set.as_str()).collect();
    sets.dedup();
    // Side by side: every set's overall line first.
    println!(
        "## Overall, per set (targets: wheels ≥ 90 %, lines ≥ 80 %, key points ≤ {KEYPOINTS} %, every negative rejected)"
    );
    println!();
    println!("| set {HEADER}");
    println!("{RULE}");
    for set in &sets {
        let of: Vec<&Row> = rows.iter().filter(|r| r.set == *set).collect();
        println!("| {set} | {}", summary_cells(&of, threshold));
    }
    for set in &sets {
        let of: Vec<&Row> = rows.iter().filter(|r| r.set == *set).collect();
        for (title, key) in [("body kind", 0), ("condition", 1)] {
            let mut groups: BTreeMap<&str, Vec<&Row>> = BTreeMap::new();
            for r in &of {
                if key == 0 {
                    groups.entry(r.kind.as_str()).or_default().push(r);
                } else {
                    for g in &r.groups {
                        groups.entry(g.as_str()).or_default().push(r);
                    }
                }
            }
            println!();
            println!("### {set}: by {title}");
            println!();
            println!("| {title} {HEADER}");
            println!("{RULE}");
            for (g, rs) in &groups {
                println!("| {g} | {}", summary_cells(rs, threshold));
            }
        }
        // Confidence: does it rank correct detections above wrong ones?
        let ranked: Vec<(f64, bool)> = of
            .iter()
            .filter(|r| !r.negative() && r.eval == "full")
            .map(|r| (r.confidence, r.correct()))
            .collect();
        let with_neg: Vec<(f64, bool)> = of
            .iter()
            .filter(|r| r.eval == "full" || r.negative())
            .map(|r| (r.confidence, !r.negative() && r.correct()))
            .collect();
        println!();
        println!(
            "{set}: confidence ROC AUC, correct vs wrong detections (full-eval vehicles, {} pictures): {}; with the negatives counted as wrong: {}",
            ranked.len(),
            fmt(auc(&ranked)),
            fmt(auc(&with_neg)),
        );
        // The same for each part of the evidence, to see which carry the
        // signal (a missing part counts as 0).
        let parts: Vec<String> = EVIDENCE
            .iter()
            .map(|&part| {
                let items: Vec<(f64, bool)> = of
                    .iter()
                    .filter(|r| r.eval == "full" || r.negative())
                    .map(|r| {
                        let v = r.evidence.iter().find(|e| e.0 == part).map_or(0.0, |e| e.1);
                        (v, !r.negative() && r.correct())
                    })
                    .collect();
                format!("{part} {}", fmt(auc(&items)))
            })
            .collect();
        println!(
            "{set}: ROC AUC of each part of the evidence, negatives counted as wrong: {}",
            parts.join(", ")
        );
        let mut near: Vec<f64> = of
            .iter()
            .filter(|r| (1000.0..=2200.0).contains(&r.width))
            .map(|r| r.ms)
            .collect();
        near.sort_by(f64::total_cmp);
        println!(
            "{set}: time on pictures 1000–2200 px wide: median {} ms, max {} ms over {} (target < 1000 ms at 1500 px)",
            fmt(near.get(near.len() / 2).copied()),
            fmt(near.last().copied()),
            near.len()
        );
        let lamps: Vec<bool> = of.iter().filter_map(|r| r.lamp).collect();
        println!(
            "{set}: the red-lamp vote on the true wheels: votes on {} of {} vehicles, {} right",
            lamps.len(),
            of.iter().filter(|r| !r.negative()).count(),
            lamps.iter().filter(|&&b| b).count()
        );
        let pale: Vec<bool> = of
            .iter()
            .filter(|r| r.lamp.is_none())
            .filter_map(|r| r.headlamp)
            .collect();
        println!(
            "{set}: the headlamp vote on the true wheels where the red lamp is silent: votes on {}, {} right",
            pale.len(),
            pale.iter().filter(|&&b| b).count()
        );
        let swapped: Vec<&str> = of
            .iter()
            .filter(|r| r.scores.swapped)
            .map(|r| r.name.as_str())
            .collect();
        println!(
            "{set}: front and rear swapped (wheels right, facing wrong) on {} pictures{}",
            swapped.len(),
            if swapped.is_empty() {
                String::new()
            } else if swapped.len() > 20 {
                // Too many names to read: the kinds they are.
                let mut kinds: BTreeMap<&str, usize> = BTreeMap::new();
                for r in of.iter().filter(|r| r.scores.swapped) {
                    *kinds.entry(r.kind.as_str()).or_default() += 1;
                }
                let kinds: Vec<String> = kinds.iter().map(|(k, n)| format!("{k} {n}")).collect();
                format!(" ({})", kinds.join(", "))
            } else {
                format!(": {}", swapped.join(", "))
            }
        );
        let with_wheels: Vec<&Row> = of.iter().copied().filter(|r| r.wheels_ok()).collect();
        let right = with_wheels
            .iter()
            .filter(|r| r.middle.0 == r.middle.1)
            .count();
        let extra = with_wheels
            .iter()
            .filter(|r| r.middle.0 > r.middle.1)
            .count();
        println!(
            "{set}: middle axles, on the {} pictures with both wheels within the targets: as many as the truth's on {right}, more on {extra}",
            with_wheels.len()
        );
        for r in of.iter().filter(|r| r.negative() && !r.rejected(threshold)) {
            println!(
                "{set}: negative {} not rejected: confidence {:.2} (threshold {threshold:.2}), {} curves",
                r.name, r.confidence, r.curves
            );
        }
        println!("{set}: {}", threshold_table(&of, threshold));
    }
}

/// `--keypoints`: per set, a table of each key point's signed error by
/// body kind — the medians of x (positive towards the truth's rear) and y
/// (positive down), in % of the car's length, and how many pictures — so
/// an end that stops short on one kind of body shows as a sign, not only
/// as a larger unsigned median.
pub fn keypoint_tables(rows: &[Row]) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let mut sets: Vec<&str> = rows.iter().map(|r| r.set.as_str()).collect();
    sets.dedup();
    for set in sets {
        let mut by: BTreeMap<&str, BTreeMap<&str, Vec<[f64; 2]>>> = BTreeMap::new();
        for r in rows.iter().filter(|r| r.set == set) {
            for (k, e) in &r.scores.signed {
                by.entry(k.as_str())
                    .or_default()
                    .entry(r.kind.as_str())
                    .or_default()
                    .push(*e);
            }
        }
        if by.is_empty() {
            continue;
        }
        let mut kinds: Vec<&str> = by.values().flat_map(|m| m.keys().copied()).collect();
        kinds.sort_unstable();
        kinds.dedup();
        let _ = write!(
            out,
            "\n### {set}: signed key point errors by body kind (median x / y in % L, x towards the rear, y down; pictures)\n\n| key point | {} |\n|---|{}\n",
            kinds.join(" | "),
            "---|".repeat(kinds.len())
        );
        for (k, m) in &by {
            let cells: Vec<String> = kinds
                .iter()
                .map(|kind| match m.get(kind) {
                    Some(v) => format!(
                        "{} / {} ({})",
                        fmt(median(v.iter().map(|e| e[0]).collect())),
                        fmt(median(v.iter().map(|e| e[1]).collect())),
                        v.len()
                    ),
                    None => "–".into(),
                })
                .collect();
            let _ = writeln!(out, "| {k} | {} |", cells.join(" | "));
        }
    }
    out
}

/// Thresholds tried against this run's confidences: at each, the vehicles
/// under it, whose curves it would drop (with how many of their lines met
/// the targets, known only where the run's own threshold kept the curves;
/// a vehicle with no wheels found has confidence 0), and the negatives it
/// would let through: the figures `min_confidence` is chosen by.
fn threshold_table(rows: &[&Row], threshold: f64) -> String {
    let cells: Vec<String> = [0.15, 0.2, 0.22, 0.25, 0.3, 0.35, 0.4]
        .iter()
        .map(|&t| {
            let dropped: Vec<&&Row> = rows
                .iter()
                .filter(|r| !r.negative() && r.eval != "robustness" && r.confidence < t)
                .collect();
            let lines: usize = dropped
                .iter()
                .map(|r| (0..3).filter(|&k| r.line_ok(k) == Some(true)).count())
                .sum();
            let taken = rows
                .iter()
                .filter(|r| r.negative() && r.confidence >= t)
                .count();
            format!(
                "{t:.2}: {} vehicles under it ({lines} of their lines within the targets), {taken} negatives at or over it",
                dropped.len()
            )
        })
        .collect();
    format!(
        "thresholds against this run's confidences (lines counted where the run's own threshold {threshold:.2} kept the curves): {}",
        cells.join("; ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auc_of_a_perfect_and_a_useless_ranking() {
        assert_eq!(auc(&[(0.9, true), (0.8, true), (0.2, false)]), Some(1.0));
        assert_eq!(auc(&[(0.1, true), (0.8, false)]), Some(0.0));
        assert_eq!(auc(&[(0.5, true), (0.5, false)]), Some(0.5));
        assert_eq!(auc(&[(0.5, true)]), None);
    }

    #[test]
    fn keypoint_tables_give_signed_medians_by_kind() {
        let row = |kind: &str, x: f64| Row {
            set: "synth".into(),
            name: format!("{kind}.png"),
            kind: kind.into(),
            groups: Vec::new(),
            eval: "full".into(),
            template: "car".into(),
            confidence: 0.5,
            margin: None,
            curves: 1,
            scores: Scores {
                wheels: true,
                centre: Some(0.0),
                radius: Some(0.0),
                keypoints: Some(x.abs()),
                detail: Vec::new(),
                signed: vec![("belt_rear".into(), [x, 0.5])],
                lines: [None; 3],
                swapped: false,
            },
            expected: [true; 3],
            ms: 1.0,
            width: 100.0,
            evidence: Vec::new(),
            middle: (0, 0),
            lamp: None,
            headlamp: None,
        };
        let t = keypoint_tables(&[
            row("van", -12.0),
            row("van", -10.0),
            row("van", 1.0),
            row("sedan", 0.25),
        ]);
        assert!(t.contains("| key point | sedan | van |"), "{t}");
        assert!(
            t.contains("| belt_rear | 0.25 / 0.50 (1) | -10.00 / 0.50 (3) |"),
            "{t}"
        );
    }
}
