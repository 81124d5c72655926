//! Debug images, one per stage, like the paper's Figs. 2–5: edges, chains
//! in colours, quadric pieces, wheel circles, the registered template over
//! the edge points, and the final curves with their key points. Written
//! only when `debug=DIR` is given; a failure to write is a warning, never
//! an error of the detection itself.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use restyle_sdk::template::Template;
use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::chains::Chain;
use crate::detect::Detection;
use crate::edges::Edges;
use crate::hough::{Circle, WheelPair};
use crate::quadric::Piece;
use crate::raster::Rgbf;
use crate::register::Deformation;
use crate::select::PointIndex;

/// The stage images this folder got from `detect debug=`, one name a line:
/// only those are ever replaced, so a picture of the user's that happens to
/// be named like a stage image (`1-edges.png`: perhaps the very input) is
/// left alone.
const MANIFEST: &str = ".restyle-debug";

fn ours(dir: &Path, name: &str) -> bool {
    use std::io::Read;
    let mut text = String::new();
    let read = std::fs::File::open(dir.join(MANIFEST))
        .and_then(|f| f.take(1 << 20).read_to_string(&mut text));
    read.is_ok() && text.lines().any(|l| l == name)
}

fn claim(dir: &Path, name: &str) {
    use std::io::Write;
    if ours(dir, name) {
        return;
    }
    // One short append: whole lines even with several writers.
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.join(MANIFEST))
    {
        let _ = f.write_all(format!("{name}\n").as_bytes());
    }
}

/// Write `img` as `dir/name` through a temp file beside it. The temp's
/// name is unpredictable (process, time, a counter; the host's
/// `.restyle-<pid>-…tmp` pattern, so its stale-temp sweep knows it) and it
/// is created exclusively, which never follows a link planted there; the
/// rename then replaces `name` itself, never what a link there points to.
fn write_new(dir: &Path, name: &str, img: &image::RgbaImage) -> Result<(), String> {
    use std::io::Write;
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(
        ".restyle-{}-{nanos:08x}{n}-{name}.tmp",
        std::process::id()
    ));
    let target = dir.join(name);
    if target.symlink_metadata().is_ok() && !ours(dir, name) {
        return Err(format!(
            "{} exists and is no stage image an earlier debug run wrote: not replaced \
             (choose an empty folder for debug=)",
            target.display()
        ));
    }
    let result = (|| {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| e.to_string())?;
        let mut out = std::io::BufWriter::new(file);
        img.write_to(&mut out, image::ImageFormat::Png)
            .map_err(|e| e.to_string())?;
        out.flush().map_err(|e| e.to_string())?;
        drop(out);
        std::fs::rename(&tmp, &target).map_err(|e| e.to_string())
    })();
    match &result {
        Ok(()) => claim(dir, name),
        Err(_) => {
            let _ = std::fs::remove_file(&tmp);
        }
    }
    result
}

/// Where stage images go, if anywhere.
pub struct Debug {
    dir: Option<PathBuf>,
    errors: RefCell<Vec<String>>,
}

struct Canvas(Pixmap);

fn palette(k: usize) -> Color {
    // Golden-angle hues: neighbours in the list get distinct colours.
    let h = (k as f32 * 137.508) % 360.0;
    let (s, v) = (0.85f32, 0.95f32);
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    Color::from_rgba(r + m, g + m, b + m, 1.0).expect("in range")
}

impl Canvas {
    fn blank(w: u32, h: u32, grey: u8) -> Self {
        let mut p = Pixmap::new(w, h).expect("non-empty");
        p.fill(Color::from_rgba8(grey, grey, grey, 255));
        Canvas(p)
    }

    /// The image, faded towards white so drawings stand out.
    fn faded(rgb: &Rgbf) -> Self {
        let mut c = Self::blank(rgb.width(), rgb.height(), 255);
        for (px, src) in c.0.pixels_mut().iter_mut().zip(rgb.pixels()) {
            let f = |v: f32| ((0.35 * v + 0.65) * 255.0) as u8;
            *px = tiny_skia::PremultipliedColorU8::from_rgba(
                f(src.0[0]),
                f(src.0[1]),
                f(src.0[2]),
                255,
            )
            .expect("opaque");
        }
        c
    }

    fn polyline(&mut self, pts: &[[f64; 2]], color: Color, width: f32) {
        let mut pb = PathBuilder::new();
        for (i, p) in pts.iter().enumerate() {
            if i == 0 {
                pb.move_to(p[0] as f32, p[1] as f32);
            } else {
                pb.line_to(p[0] as f32, p[1] as f32);
            }
        }
        if let Some(path) = pb.finish() {
            let mut paint = Paint::default();
            paint.set_color(color);
            paint.anti_alias = true;
            let stroke = Stroke {
                width,
                ..Default::default()
            };
            self.0
                .stroke_path(&path, &paint, &stroke, Transform::identity(), None);
        }
    }

    fn circle(&mut self, c: [f64; 2], r: f64, color: Color, width: f32) {
        let pts: Vec<[f64; 2]> = (0..=96)
            .map(|k| {
                let a = k as f64 / 96.0 * std::f64::consts::TAU;
                [c[0] + r * a.cos(), c[1] + r * a.sin()]
            })
            .collect();
        self.polyline(&pts, color, width);
    }

    fn dot(&mut self, c: [f64; 2], r: f32, color: Color) {
        if let Some(path) = PathBuilder::from_circle(c[0] as f32, c[1] as f32, r) {
            let mut paint = Paint::default();
            paint.set_color(color);
            paint.anti_alias = true;
            self.0.fill_path(
                &path,
                &paint,
                tiny_skia::FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }
}

fn red() -> Color {
    Color::from_rgba8(220, 30, 30, 255)
}

impl Debug {
    /// Stage images into `dir` (created if missing), or nowhere.
    pub fn new(dir: Option<&Path>) -> Self {
        let mut d = Self {
            dir: dir.map(Path::to_owned),
            errors: RefCell::new(Vec::new()),
        };
        if let Some(dir) = &d.dir
            && let Err(e) = std::fs::create_dir_all(dir)
        {
            // One warning, then no more attempts.
            d.errors.borrow_mut().push(format!(
                "debug images: cannot create {}: {e}",
                dir.display()
            ));
            d.dir = None;
        }
        d
    }

    /// Problems met while writing, for the detection's warnings.
    pub fn errors(&self) -> Vec<String> {
        std::mem::take(&mut self.errors.borrow_mut())
    }

    fn on(&self) -> bool {
        self.dir.is_some()
    }

    fn save(&self, name: &str, c: Canvas) {
        let Some(dir) = &self.dir else { return };
        let path = dir.join(name);
        let (w, h) = (c.0.width(), c.0.height());
        let rgba = c.0.data().to_vec();
        let written = image::RgbaImage::from_raw(w, h, rgba)
            .ok_or_else(|| "buffer size".to_string())
            .and_then(|img| write_new(dir, name, &img));
        if let Err(e) = written {
            self.errors.borrow_mut().push(format!(
                "debug images: cannot write {}: {e}",
                path.display()
            ));
        }
    }

    /// Stage 1: edge pixels, white on black.
    pub fn edges(&self, e: &Edges) {
        if !self.on() {
            return;
        }
        let mut c = Canvas::blank(e.width as u32, e.height as u32, 0);
        for (px, &on) in c.0.pixels_mut().iter_mut().zip(&e.edge) {
            if on {
                *px =
                    tiny_skia::PremultipliedColorU8::from_rgba(255, 255, 255, 255).expect("opaque");
            }
        }
        self.save("1-edges.png", c);
    }

    /// Stage 2: chains, one colour each.
    pub fn chains(&self, rgb: &Rgbf, chains: &[Chain]) {
        if !self.on() {
            return;
        }
        let mut c = Canvas::blank(rgb.width(), rgb.height(), 255);
        for (k, ch) in chains.iter().enumerate() {
            c.polyline(ch, palette(k), 2.0);
        }
        self.save("2-chains.png", c);
    }

    /// Stage 3: circle candidates (grey) and the wheel pair (red).
    pub fn wheels(&self, rgb: &Rgbf, cands: &[Circle], pair: Option<&WheelPair>) {
        if !self.on() {
            return;
        }
        let mut c = Canvas::faded(rgb);
        for k in cands {
            c.circle(
                [k.cx, k.cy],
                k.r,
                Color::from_rgba8(120, 120, 120, 255),
                1.0,
            );
        }
        if let Some(p) = pair {
            for k in [p.left, p.right] {
                c.circle([k.cx, k.cy], k.r, red(), 4.0);
                c.dot([k.cx, k.cy], 5.0, red());
            }
        }
        self.save("3-wheels.png", c);
    }

    /// Stage 4: merged quadric pieces, one colour each (inner wheel
    /// chains removed).
    pub fn quadrics(&self, rgb: &Rgbf, pieces: &[Piece]) {
        if !self.on() {
            return;
        }
        let mut c = Canvas::blank(rgb.width(), rgb.height(), 255);
        for (k, p) in pieces.iter().enumerate() {
            let arc: Vec<[f64; 2]> = (0..=32).map(|i| p.eval(i as f64 / 32.0)).collect();
            c.polyline(&arc, palette(k), 3.0);
        }
        self.save("4-quadrics.png", c);
    }

    /// Stage 5: edge points (blue) and the registered template (red).
    pub fn registration(
        &self,
        rgb: &Rgbf,
        index: &PointIndex,
        template: &Template,
        frame: &crate::frame::Frame,
        deformation: &Deformation,
    ) {
        if !self.on() {
            return;
        }
        let mut c = Canvas::blank(rgb.width(), rgb.height(), 255);
        for p in index.points.iter().step_by(2) {
            c.dot(p.pos, 1.2, Color::from_rgba8(40, 90, 220, 255));
        }
        for tc in &template.curves {
            let pts: Vec<[f64; 2]> = tc
                .chain()
                .sample_by_arc_step(0.01)
                .iter()
                .map(|s| deformation.apply(frame.apply([s.point.x, s.point.y])))
                .collect();
            c.polyline(&pts, red(), 3.0);
        }
        for p in template.keypoints.values() {
            c.dot(deformation.apply(frame.apply(*p)), 5.0, Color::BLACK);
        }
        self.save("5-registration.png", c);
    }

    /// Stage 6: the final curves (green) and key points (black).
    pub fn curves(&self, rgb: &Rgbf, d: &Detection, scale: f64) {
        if !self.on() {
            return;
        }
        let mut c = Canvas::faded(rgb);
        for w in &d.wheels {
            c.circle([w.cx / scale, w.cy / scale], w.r / scale, red(), 3.0);
        }
        for curve in &d.curves {
            let ch = &curve.source;
            let n = ch.segment_count() as f64;
            let pts: Vec<[f64; 2]> = (0..=200)
                .map(|k| {
                    let q = ch.eval(k as f64 / 200.0 * n);
                    [q.x / scale, q.y / scale]
                })
                .collect();
            c.polyline(&pts, Color::from_rgba8(20, 170, 60, 255), 4.0);
        }
        for p in d.keypoints.values() {
            c.dot([p[0] / scale, p[1] / scale], 6.0, Color::BLACK);
        }
        self.save("6-curves.png", c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn a_stage_image_never_writes_through_a_planted_link() {
        let dir = std::env::temp_dir().join(format!("restyle-debug-links-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, "keep me").unwrap();
        // A link where the old fixed temp name was, at the victim.
        std::os::unix::fs::symlink(&victim, dir.join(".1-edges.png.tmp")).unwrap();
        let img = image::RgbaImage::from_pixel(4, 3, image::Rgba([9, 8, 7, 255]));
        write_new(&dir, "1-edges.png", &img).unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
        // A link, or a file of the user's, at a stage image's name is not
        // replaced: only what an earlier run wrote is.
        std::os::unix::fs::symlink(&victim, dir.join("2-chains.png")).unwrap();
        let e = write_new(&dir, "2-chains.png", &img).unwrap_err();
        assert!(e.contains("not replaced"), "{e}");
        std::fs::write(dir.join("3-pieces.png"), "the user's").unwrap();
        assert!(write_new(&dir, "3-pieces.png", &img).is_err());
        assert_eq!(
            std::fs::read_to_string(dir.join("3-pieces.png")).unwrap(),
            "the user's"
        );
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
        // A second run replaces its own stage image.
        write_new(&dir, "1-edges.png", &img).unwrap();
        let written = dir.join("1-edges.png");
        assert!(!written.symlink_metadata().unwrap().file_type().is_symlink());
        assert_eq!(image::open(&written).unwrap().to_rgba8(), img);
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with(".restyle-") && n.ends_with(".tmp")
            })
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
