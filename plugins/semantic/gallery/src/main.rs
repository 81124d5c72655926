//! `semantic-gallery [OUT_DIR]`: the figures of `docs/semantic-rules.md`
//! and `docs/semantic.md`, made by the real code (default `docs/semantic/`).
//!
//! - `words/<measure>.png`: one curve (or a pair) before (blue) and after
//!   (green) its word's rule at amount 1, drawn by `overlay`; the measures
//!   go to `words.md`.
//! - `<character>.png`: the bundled car after `detect → semantic → warp` at
//!   amount −1, 0 and +1 (left to right), its lines drawn; the measures of
//!   every applied rule go to `measures.md`.
//!
//! Run it with `cargo xtask gallery`, which stages the release host first:
//! the gallery links only the semantic rules (for the word figures) and
//! runs the staged `restyle` for `detect`, `semantic`, `warp` and
//! `overlay` (plugin libraries cannot be linked into one binary: each
//! exports the same root-module symbol).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use std::process::Command;

use restyle_sdk::{BezierChain, ColorLayout, Curve, Document, Image, Pixels};
use restyle_semantic::car::Car;
use restyle_semantic::edit::Editor;
use restyle_semantic::rules::{self, Direction, Measure, Outward, Roles, Rule};

fn chain(p: &[[f64; 2]]) -> BezierChain {
    BezierChain::new(p.iter().map(|&q| q.into()).collect()).expect("valid figure curve")
}

fn white(w: u32, h: u32) -> Image {
    let n = (w * h * 3) as usize;
    Image::new(w, h, ColorLayout::Rgb, Pixels::U8(vec![255; n])).expect("sized")
}

/// One word's figure: its curves, the measure, and which way it goes.
struct Word {
    file: &'static str,
    word: &'static str,
    measure: Measure,
    direction: Direction,
    strength: f64,
    curves: Vec<BezierChain>,
    outward_from: Outward,
    to: Option<usize>,
}

fn words() -> Vec<Word> {
    let arch = chain(&[[60.0, 190.0], [120.0, 60.0], [360.0, 60.0], [420.0, 190.0]]);
    let roof = chain(&[[40.0, 170.0], [140.0, 90.0], [320.0, 80.0], [440.0, 150.0]]);
    let w = |file, word, measure, direction, strength, curves| Word {
        file,
        word,
        measure,
        direction,
        strength,
        curves,
        outward_from: Outward::Body,
        to: None,
    };
    vec![
        w(
            "tension",
            "tensed",
            Measure::Tension,
            Direction::Increase,
            0.15,
            vec![arch.clone()],
        ),
        w(
            "sharpness",
            "sharp",
            Measure::Sharpness,
            Direction::Increase,
            0.6,
            vec![arch.clone()],
        ),
        w(
            "crown",
            "crowned",
            Measure::Crown,
            Direction::Increase,
            0.08,
            vec![roof.clone()],
        ),
        w(
            "acceleration",
            "accelerated",
            Measure::Acceleration,
            Direction::Increase,
            0.25,
            vec![arch.clone()],
        ),
        w(
            "curvature_jump",
            "soft joint",
            Measure::CurvatureJump,
            Direction::Decrease,
            1.0,
            vec![
                chain(&[[40.0, 200.0], [100.0, 120.0], [160.0, 80.0], [240.0, 70.0]]),
                chain(&[[240.0, 70.0], [340.0, 57.5], [400.0, 90.0], [440.0, 200.0]]),
            ],
        ),
        w(
            "slope",
            "more sloped",
            Measure::Slope,
            Direction::Increase,
            12.0,
            vec![chain(&[
                [120.0, 210.0],
                [170.0, 150.0],
                [220.0, 90.0],
                [260.0, 40.0],
            ])],
        ),
        w(
            "wedge",
            "wider angle to the wheelbase line",
            Measure::Wedge,
            Direction::Increase,
            4.0,
            vec![chain(&[
                [40.0, 130.0],
                [180.0, 128.0],
                [300.0, 126.0],
                [440.0, 124.0],
            ])],
        ),
        w(
            "back_turning",
            "flattened at the back",
            Measure::BackTurning,
            Direction::Decrease,
            8.0,
            vec![roof.clone()],
        ),
        // A lamp-like edge above a body line: the body's centre lies below.
        w(
            "convexity",
            "convex",
            Measure::Convexity,
            Direction::Increase,
            0.12,
            vec![
                chain(&[[100.0, 100.0], [180.0, 90.0], [300.0, 90.0], [380.0, 100.0]]),
                chain(&[
                    [20.0, 225.0],
                    [180.0, 225.0],
                    [300.0, 225.0],
                    [460.0, 225.0],
                ]),
            ],
        ),
        w(
            "roundness",
            "round",
            Measure::Roundness,
            Direction::Increase,
            0.05,
            vec![chain(&[
                [80.0, 200.0],
                [80.0, 40.0],
                [300.0, 20.0],
                [400.0, 200.0],
            ])],
        ),
        Word {
            to: Some(1),
            ..w(
                "gap_below",
                "tangent to the line above",
                Measure::GapBelow,
                Direction::Decrease,
                0.08,
                vec![
                    chain(&[
                        [120.0, 210.0],
                        [140.0, 110.0],
                        [340.0, 110.0],
                        [360.0, 210.0],
                    ]),
                    chain(&[[20.0, 90.0], [180.0, 88.0], [300.0, 88.0], [460.0, 86.0]]),
                ],
            )
        },
    ]
}

/// Run one word's rule at amount 1 on its curves: (before, after, report).
fn run_word(w: &Word) -> (Vec<BezierChain>, Vec<BezierChain>, String) {
    let mut doc = Document::new(white(480, 240));
    for (i, c) in w.curves.iter().enumerate() {
        let mut curve = Curve::new(format!("c{i}"), c.clone());
        curve.label = format!("c{i}");
        doc.curves.push(curve);
    }
    doc.meta.insert("front_is".into(), "left".into());
    let labels = match (w.measure, w.to) {
        (Measure::CurvatureJump, _) => vec!["c0".into(), "c1".into()],
        _ => vec!["c0".into()],
    };
    let rule = Rule {
        row: w.word.into(),
        labels,
        measure: w.measure,
        direction: w.direction,
        strength: w.strength,
        to: w.to.map(|i| format!("c{i}")),
        outward_from: w.outward_from,
        max_move: f64::INFINITY,
    };
    let roles = Roles::default();
    let shapes = restyle_semantic::car::shapes(&doc.curves);
    let car = Car::read(&doc, &shapes);
    let mut ed = Editor::new(&doc.curves, car, &roles);
    ed.apply("figure", &rule, 1.0);
    let report = match (ed.applied.first(), ed.skipped.first()) {
        (Some(a), _) => format!("{:.3} → {:.3} ({})", a.before, a.after, a.measure.unit()),
        (None, Some(s)) => format!("skipped: {}", s.why),
        _ => "nothing".into(),
    };
    (shapes, ed.shapes, report)
}

/// The staged host next to this executable (`target/release/restyle`).
fn restyle() -> Command {
    let exe = std::env::current_exe().expect("own path");
    Command::new(exe.with_file_name(format!("restyle{}", std::env::consts::EXE_SUFFIX)))
}

fn host(args: &[&std::ffi::OsStr]) -> Result<(), String> {
    let out = restyle()
        .args(args)
        .output()
        .map_err(|e| format!("cannot run restyle (run `cargo xtask gallery`): {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "restyle {:?} failed: {}",
            args,
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

/// `restyle apply FILTER IN [--curves C] -o OUT [--save-curves S] [params]`.
fn apply(
    filter: &str,
    input: &Path,
    curves: Option<&Path>,
    out: &Path,
    save: Option<&Path>,
    params: &[&str],
) -> Result<(), String> {
    let mut a: Vec<&std::ffi::OsStr> = vec!["apply".as_ref(), filter.as_ref(), input.as_os_str()];
    if let Some(c) = curves {
        a.extend(["--curves".as_ref(), c.as_os_str()]);
    }
    a.extend(["-o".as_ref(), out.as_os_str()]);
    if let Some(s) = save {
        a.extend(["--save-curves".as_ref(), s.as_os_str()]);
    }
    a.extend(params.iter().map(|p| std::ffi::OsStr::new(*p)));
    host(&a)
}

fn read_json(p: &Path) -> Result<serde_json::Value, String> {
    let t = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
    serde_json::from_str(&t).map_err(|e| format!("{}: {e}", p.display()))
}

fn save(path: &Path, img: &Image) -> Result<(), String> {
    restyle_host::imageio::write_image(path, img)
        .map(|_| ())
        .map_err(|e| format!("{}: {e}", path.display()))
}

fn word_figures(out: &Path) -> Result<String, String> {
    let dir = out.join("words");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut md = String::from(
        "<!-- made by `cargo xtask gallery`; do not edit -->\n\
         | word | measure | at amount 1 | figure |\n|---|---|---|---|\n",
    );
    for w in words() {
        let (before, after, report) = run_word(&w);
        let mut file = restyle_sdk::CurvesFile::default();
        for (i, (b, a)) in before.iter().zip(&after).enumerate() {
            let mut c = Curve::new(format!("c{i}"), b.clone());
            if a != b {
                c.target = Some(a.clone());
            }
            file.curves.push(c);
        }
        let tmp = out.join(".gallery");
        std::fs::create_dir_all(&tmp).map_err(|e| e.to_string())?;
        let (blank, curves) = (tmp.join("blank.png"), tmp.join(format!("{}.json", w.file)));
        save(&blank, &white(480, 240))?;
        std::fs::write(&curves, file.to_json()).map_err(|e| e.to_string())?;
        let png = dir.join(format!("{}.png", w.file));
        apply(
            "overlay",
            &blank,
            Some(&curves),
            &png,
            None,
            &["line_width=2.5"],
        )?;
        writeln!(
            md,
            "| {} | `{}` | {} | ![{}](semantic/words/{}.png) |",
            w.word,
            w.measure.name(),
            report,
            w.word,
            w.file
        )
        .expect("string");
    }
    Ok(md)
}

/// Nearest-neighbour-free box downscale of an RGB(A) 8-bit image to `w`.
fn shrink(img: &Image, w: u32) -> Image {
    let (sw, sh) = (img.width(), img.height());
    let ch = img.layout().channels();
    let h = (sh as f64 * w as f64 / sw as f64).round() as u32;
    let Pixels::U8(src) = img.pixels() else {
        return img.clone();
    };
    let mut out = vec![255u8; (w * h * 3) as usize];
    let fx = sw as f64 / w as f64;
    let fy = sh as f64 / h as f64;
    for y in 0..h {
        for x in 0..w {
            let (x0, x1) = (
                (x as f64 * fx) as u32,
                (((x + 1) as f64 * fx) as u32).min(sw),
            );
            let (y0, y1) = (
                (y as f64 * fy) as u32,
                (((y + 1) as f64 * fy) as u32).min(sh),
            );
            let mut acc = [0f64; 3];
            let mut n = 0.0;
            for yy in y0..y1.max(y0 + 1) {
                for xx in x0..x1.max(x0 + 1) {
                    let i = (yy * sw + xx) as usize * ch;
                    // Over white where there is alpha.
                    let a = if ch == 4 || ch == 2 {
                        src[i + ch - 1] as f64 / 255.0
                    } else {
                        1.0
                    };
                    for (k, v) in acc.iter_mut().enumerate() {
                        let s = src[i + if ch >= 3 { k } else { 0 }] as f64;
                        *v += s * a + 255.0 * (1.0 - a);
                    }
                    n += 1.0;
                }
            }
            let o = ((y * w + x) * 3) as usize;
            for k in 0..3 {
                out[o + k] = (acc[k] / n).round() as u8;
            }
        }
    }
    Image::new(w, h, ColorLayout::Rgb, Pixels::U8(out)).expect("sized")
}

/// Panels side by side, 8 px apart, on white.
fn side_by_side(panels: &[Image]) -> Image {
    let gap = 8;
    let h = panels.iter().map(|p| p.height()).max().unwrap_or(0);
    let w: u32 = panels.iter().map(|p| p.width()).sum::<u32>() + gap * (panels.len() as u32 - 1);
    let mut out = vec![255u8; (w * h * 3) as usize];
    let mut x0 = 0usize;
    for p in panels {
        let Pixels::U8(src) = p.pixels() else {
            continue;
        };
        let row = p.width() as usize * 3;
        for y in 0..p.height() as usize {
            let d = (y * w as usize + x0) * 3;
            out[d..d + row].copy_from_slice(&src[y * row..(y + 1) * row]);
        }
        x0 += p.width() as usize + gap as usize;
    }
    Image::new(w, h, ColorLayout::Rgb, Pixels::U8(out)).expect("sized")
}

fn character_figures(out: &Path, sample: &Path) -> Result<String, String> {
    let tmp = out.join(".gallery");
    std::fs::create_dir_all(&tmp).map_err(|e| e.to_string())?;
    let detected = tmp.join("detected.json");
    apply(
        "detect",
        sample,
        None,
        &tmp.join("detected.png"),
        Some(&detected),
        &[],
    )?;
    let (files, broken) = rules::discover();
    if !broken.is_empty() {
        return Err(broken.join("\n"));
    }
    let mut md = String::from("<!-- made by `cargo xtask gallery`; do not edit -->\n");
    for (character, _) in rules::character_ids(&files) {
        let mut panels = Vec::new();
        writeln!(md, "\n### {character}\n\n| amount | row | curve | measure | before | after | reached |\n|---|---|---|---|---|---|---|").expect("string");
        for amount in [-1.0, 0.0, 1.0] {
            let tag = format!("{character}{amount:+}");
            let (edited, warped, warped_curves, drawn) = (
                tmp.join(format!("{tag}.edited.json")),
                tmp.join(format!("{tag}.png")),
                tmp.join(format!("{tag}.json")),
                tmp.join(format!("{tag}.drawn.png")),
            );
            let (c, a) = (format!("character={character}"), format!("amount={amount}"));
            apply(
                "semantic",
                sample,
                Some(&detected),
                &tmp.join("same.png"),
                Some(&edited),
                &[&c, &a],
            )?;
            apply(
                "warp",
                sample,
                Some(&edited),
                &warped,
                Some(&warped_curves),
                &[],
            )?;
            apply(
                "overlay",
                &warped,
                Some(&warped_curves),
                &drawn,
                None,
                &[
                    "show=source",
                    "line_width=2",
                    "opacity=0.7",
                    "control_polygon=false",
                ],
            )?;
            let meta = read_json(&warped_curves)?;
            let sem = &meta["meta"]["semantic"];
            for a in sem["applied"].as_array().into_iter().flatten() {
                writeln!(
                    md,
                    "| {amount:+} | {} | {} | `{}` | {} | {} | {} |",
                    a["row"].as_str().unwrap_or_default(),
                    a["label"].as_str().unwrap_or_default(),
                    a["measure"].as_str().unwrap_or_default(),
                    a["before"],
                    a["after"],
                    a["reached"]
                )
                .expect("string");
            }
            for s in sem["skipped"].as_array().into_iter().flatten() {
                writeln!(
                    md,
                    "| {amount:+} | {} | {} | skipped: {} | | | |",
                    s["row"].as_str().unwrap_or_default(),
                    s["label"].as_str().unwrap_or_default(),
                    s["why"].as_str().unwrap_or_default()
                )
                .expect("string");
            }
            if let Some(f) = meta["meta"].get("folds") {
                writeln!(
                    md,
                    "| {amount:+} | (warp) | | folded mesh cells: {} | | | |",
                    f["cells"]
                )
                .expect("string");
            }
            let img = restyle_host::imageio::read_image(&drawn).map_err(|e| e.to_string())?;
            panels.push(shrink(&img, 600));
        }
        let file = out.join(format!("{character}.png"));
        save(&file, &side_by_side(&panels))?;
        eprintln!("semantic-gallery: wrote {}", file.display());
    }
    std::fs::remove_dir_all(&tmp).map_err(|e| e.to_string())?;
    Ok(md)
}

fn main() -> std::process::ExitCode {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../..");
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("docs/semantic"));
    let sample = root.join("docs/samples/skoda-hatchback-side.png");
    let run = || -> Result<(), String> {
        std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
        let words = word_figures(&out)?;
        std::fs::write(out.join("words.md"), words).map_err(|e| e.to_string())?;
        let measures = character_figures(&out, &sample)?;
        std::fs::write(out.join("measures.md"), measures).map_err(|e| e.to_string())?;
        Ok(())
    };
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("semantic-gallery: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
