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

/// Where stage images go, if anywhere, and those drawn so far.
pub struct Debug {
    dir: Option<PathBuf>,
    images: RefCell<Vec<(PathBuf, restyle_sdk::Image)>>,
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
    /// Stage images for `dir`, or none.
    pub fn new(dir: Option<&Path>) -> Self {
        Self {
            dir: dir.map(Path::to_owned),
            images: RefCell::new(Vec::new()),
        }
    }

    /// The stage images drawn, each with the path it is to be written to.
    pub fn take_images(&self) -> Vec<(PathBuf, restyle_sdk::Image)> {
        std::mem::take(&mut self.images.borrow_mut())
    }

    fn on(&self) -> bool {
        self.dir.is_some()
    }

    fn save(&self, name: &str, c: Canvas) {
        let Some(dir) = &self.dir else { return };
        let (w, h) = (c.0.width(), c.0.height());
        // Opaque canvases: premultiplied equals straight RGBA.
        let img = restyle_sdk::Image::new(
            w,
            h,
            restyle_sdk::ColorLayout::Rgba,
            restyle_sdk::Pixels::U8(c.0.data().to_vec()),
        )
        .expect("a canvas's own size");
        self.images.borrow_mut().push((dir.join(name), img));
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
