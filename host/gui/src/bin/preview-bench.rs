//! `preview-bench`: the window's live preview against the full warp.
//!
//! For the bundled car scaled onto a 1500×1000 and a 6000×4000 (24 MP)
//! canvas (centred, white around it), a scripted drag
//! lifts the roof line in `STEPS` steps; each step is what the window does
//! while dragging: the edit (joints follow), the map service's re-solve
//! (`PreviewMap::update`) and the preview mesh's vertex update. Reported:
//! the median and 90th percentile of a step, the full `warp` of the same
//! edit measured in the same run (median of `FULL_RUNS`), their ratio, the
//! mesh size, the time from reading the picture to a ready preview (what
//! precedes the first frame), and the peak memory.
//!
//! Run: `cargo xtask stage --release && cargo run --release -p restyle-gui
//! --bin preview-bench` (and with `RAYON_NUM_THREADS=1` for one core).

use std::path::{Path, PathBuf};
use std::time::Instant;

use restyle_gui::edit::{self, Layer};
use restyle_gui::preview::PreviewMesh;
use restyle_host::pipeline::single_step;
use restyle_host::registry::Registry;
use restyle_host::services::{Quiet, Services};
use restyle_sdk::geometry::{BezierChain, Point};
use restyle_sdk::image::{ColorLayout, Pixels};
use restyle_sdk::{Curve, Document, Image};

const STEPS: usize = 60;
const FULL_RUNS: usize = 3;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scaled(width: u32, height: u32) -> (Image, Vec<Curve>) {
    let samples = root().join("docs/samples");
    let src = image::open(samples.join("skoda-hatchback-side.png"))
        .expect("sample image")
        .to_rgb8();
    let s = width as f64 / src.width() as f64;
    let h = (src.height() as f64 * s).round() as u32;
    let car = image::imageops::resize(&src, width, h, image::imageops::FilterType::Triangle);
    let mut img = image::RgbImage::from_pixel(width, height, image::Rgb([255, 255, 255]));
    let top = height.saturating_sub(h) / 2;
    image::imageops::overlay(&mut img, &car, 0, top as i64);
    let dy = top as f64;
    let file =
        restyle_host::curves_file::read_curves(&samples.join("skoda-hatchback-side.curves.json"))
            .expect("sample curves");
    let scale = |c: &BezierChain| {
        BezierChain::new(
            c.points()
                .iter()
                .map(|p| Point::new(p.x * s, p.y * s + dy))
                .collect(),
        )
        .expect("scaled")
    };
    let curves = file
        .curves
        .into_iter()
        .map(|mut c| {
            c.source = scale(&c.source);
            c.target = None;
            c
        })
        .collect();
    let image =
        Image::new(width, height, ColorLayout::Rgb, Pixels::U8(img.into_raw())).expect("size");
    (image, curves)
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn case(reg: &Registry, width: u32, height: u32) {
    let (image, curves) = scaled(width, height);
    let (w, h) = (image.width(), image.height());
    let params = single_step(reg, "warp", &[]).expect("warp is staged").steps[0]
        .params
        .clone();
    // Open: what happens between reading the picture and the first frame
    // that can show a preview (the texture upload itself is the GPU's).
    let t0 = Instant::now();
    let mut mesh = PreviewMesh::build(&curves, w, h);
    let t_mesh = t0.elapsed().as_secs_f64() * 1e3;
    let preview = restyle_gui::preview::preview_params(&params, w, h);
    let map = reg
        .open_map("warp", w, h, &curves, &preview)
        .expect("map opens");
    let t_open = t0.elapsed().as_secs_f64() * 1e3;

    let roof = curves
        .iter()
        .position(|c| c.label == "roof_line")
        .expect("roof");
    let lift = h as f64 * 0.03;
    let mut edited = curves.clone();
    let mut steps = Vec::with_capacity(STEPS);
    let mut folded = 0;
    let mut parts = [Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..STEPS {
        let t = Instant::now();
        edit::move_curve(
            &mut edited,
            Layer::Target,
            roof,
            Point::new(0.0, -lift / STEPS as f64),
        );
        let t1 = Instant::now();
        let nodes = map.update(&edited).expect("map update");
        let t2 = Instant::now();
        let warped = mesh.warp(&nodes, &edited);
        folded = mesh.folded(&warped).iter().filter(|f| **f).count();
        let t3 = Instant::now();
        steps.push((t3 - t).as_secs_f64() * 1e3);
        for (p, d) in parts.iter_mut().zip([t1 - t, t2 - t1, t3 - t2]) {
            p.push(d.as_secs_f64() * 1e3);
        }
    }
    let [e, m, v] = parts.map(|mut p| percentile(&mut p, 0.5));
    let median = percentile(&mut steps.clone(), 0.5);
    let p90 = percentile(&mut steps, 0.9);

    // How far the preview's coarser map is from the full-quality one, at
    // the mesh's vertices, for the final edit.
    let exact = reg
        .open_map("warp", w, h, &curves, &params)
        .expect("map opens");
    let a = mesh.warp(&map.update(&edited).expect("update"), &edited);
    let b = mesh.warp(&exact.update(&edited).expect("update"), &edited);
    let d: Vec<f64> = a.iter().zip(&b).map(|(p, q)| p.distance(*q)).collect();
    let dev_mean = d.iter().sum::<f64>() / d.len() as f64;
    let dev_max = d.iter().copied().fold(0.0, f64::max);
    let mut full = Vec::new();
    for _ in 0..FULL_RUNS {
        let mut doc = Document::new(image.clone());
        doc.curves = edited.clone();
        let services = Services::new("bench", std::sync::Arc::new(Quiet::default()));
        let t = Instant::now();
        reg.apply("warp", doc, &params, &services)
            .expect("warp runs");
        full.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let full_median = percentile(&mut full, 0.5);
    println!(
        "{w}×{h} ({:.1} MP): mesh {} vertices, {} triangles (built in {t_mesh:.0} ms; preview ready {t_open:.0} ms after reading)\n  \
         drag step median {median:.1} ms, p90 {p90:.1} ms over {STEPS} steps (edit {e:.1}, map re-solve {m:.1}, mesh {v:.1} ms; {folded} folded at the end)\n  \
         preview map vs the full-quality map at the vertices: mean {dev_mean:.2} px, max {dev_max:.2} px\n  \
         full warp median {full_median:.0} ms (of {FULL_RUNS}); ratio full/step {:.0}×; peak memory so far {:.0} MB",
        (w * h) as f64 / 1e6,
        mesh.source.len(),
        mesh.triangles.len(),
        full_median / median,
        peak_rss_mb()
    );
}

fn main() {
    let plugins = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(|d| d.join("plugins")))
        .filter(|p| p.is_dir())
        .expect("run `cargo xtask stage --release` first (plugins next to the binary)");
    let reg = Registry::load_from(vec![plugins]);
    println!(
        "preview-bench: threads {} (RAYON_NUM_THREADS={})",
        rayon_threads(),
        std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "unset".into())
    );
    for (w, h) in [(1500, 1000), (6000, 4000)] {
        case(&reg, w, h);
    }
}

fn rayon_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}
