//! Rasterising a [`Body`] into a scene: the view (mirror, up to 15° of
//! yaw in perspective, scale), the background, paint, wheels, a shadow and
//! occluders, with tiny-skia's anti-aliased fills. Every ground-truth point
//! goes through the same [`View::project`] as the drawing.

use tiny_skia::{
    Color, FillRule, GradientStop, LinearGradient, Mask, Paint, Path, PathBuilder, Pixmap, Point,
    SpreadMode, Stroke, Transform,
};

use super::body::{Body, P, Shape, Wheel};
use super::rng::Rng;

/// How body units become pixels.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// Front on the right instead.
    pub mirror: bool,
    /// Yaw off the side view, degrees.
    pub yaw: f64,
    /// Body x about which the yaw turns and the mirror flips.
    pub centre: f64,
    /// Camera distance, body units (perspective strength).
    pub distance: f64,
    /// Pixels per body unit and the pixel of body point (centre, 0).
    pub scale: f64,
    pub origin: P,
}

impl View {
    pub fn project(&self, p: P) -> P {
        let mut x = p[0] - self.centre;
        if self.mirror {
            x = -x;
        }
        let (s, c) = self.yaw.to_radians().sin_cos();
        let z = self.distance + x * s;
        let f = self.distance / z;
        [
            self.origin[0] + self.scale * x * c * f,
            self.origin[1] + self.scale * p[1] * f,
        ]
    }

    /// A wheel's tyre outline in pixels.
    pub fn tyre(&self, w: &Wheel, r: f64) -> Vec<P> {
        (0..96)
            .map(|k| {
                let a = k as f64 / 96.0 * std::f64::consts::TAU;
                self.project([w.c[0] + r * a.cos(), w.c[1] + r * a.sin()])
            })
            .collect()
    }
}

/// Centre (of the bounding box) and half width and height of an outline.
pub fn ellipse_of(pts: &[P]) -> (P, f64, f64) {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in pts {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    (
        [(x0 + x1) / 2.0, (y0 + y1) / 2.0],
        (x1 - x0) / 2.0,
        (y1 - y0) / 2.0,
    )
}

/// How the product is painted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// Gradients, a reflection, rims with spokes: a rendering or photo.
    Paint,
    /// Flat colours with black outlines: a cartoon.
    Flat,
    /// Black strokes on white, nothing filled: a stencil or drawing.
    Lines,
}

/// What lies behind the product.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Background {
    /// Transparent: a cut-out (alpha channel).
    Cutout,
    Plain,
    Studio,
    Street,
    Foliage,
}

/// What lies in front of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Occluder {
    Pole,
    Bush,
    /// Another vehicle's end entering from the side.
    Neighbour,
}

fn path(pts: &[P], close: bool) -> Option<Path> {
    let mut pb = PathBuilder::new();
    let (first, rest) = pts.split_first()?;
    pb.move_to(first[0] as f32, first[1] as f32);
    for p in rest {
        pb.line_to(p[0] as f32, p[1] as f32);
    }
    if close {
        pb.close();
    }
    pb.finish()
}

fn paint_rgb(c: [u8; 3]) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(c[0], c[1], c[2], 255);
    p.anti_alias = true;
    p
}

fn vertical(y0: f64, y1: f64, stops: &[(f32, [u8; 3])]) -> Paint<'static> {
    let mut p = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    let stops: Vec<GradientStop> = stops
        .iter()
        .map(|(t, c)| GradientStop::new(*t, Color::from_rgba8(c[0], c[1], c[2], 255)))
        .collect();
    if let Some(s) = LinearGradient::new(
        Point::from_xy(0.0, y0 as f32),
        Point::from_xy(0.0, y1 as f32 + 0.01),
        stops,
        SpreadMode::Pad,
        Transform::identity(),
    ) {
        p.shader = s;
    }
    p
}

fn shade(c: [u8; 3], f: f64) -> [u8; 3] {
    c.map(|v| (v as f64 * f).round().clamp(0.0, 255.0) as u8)
}

fn fill(pm: &mut Pixmap, pts: &[P], paint: &Paint, mask: Option<&Mask>) {
    if let Some(p) = path(pts, true) {
        pm.fill_path(&p, paint, FillRule::Winding, Transform::identity(), mask);
    }
}

fn stroke(pm: &mut Pixmap, pts: &[P], close: bool, width: f64, c: [u8; 3]) {
    if let Some(p) = path(pts, close) {
        let s = Stroke {
            width: width.max(0.6) as f32,
            ..Stroke::default()
        };
        pm.stroke_path(&p, &paint_rgb(c), &s, Transform::identity(), None);
    }
}

/// Background of a `w`×`h` picture whose ground line is at `ground` px.
fn background(pm: &mut Pixmap, bg: Background, ground: f64, rng: &mut Rng) {
    let (w, h) = (pm.width() as f64, pm.height() as f64);
    let rect = |x0: f64, y0: f64, x1: f64, y1: f64| vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
    let grey = |v: u8| [v, v, v];
    match bg {
        Background::Cutout => {}
        Background::Plain => {
            let c = [
                rng.below(256) as u8,
                rng.below(256) as u8,
                rng.below(256) as u8,
            ];
            fill(pm, &rect(0.0, 0.0, w, h), &paint_rgb(c), None);
        }
        Background::Studio => {
            let top = (rng.range(0.6, 1.0) * 255.0) as u8;
            let bottom = (rng.range(0.3, 0.9) * 255.0) as u8;
            fill(
                pm,
                &rect(0.0, 0.0, w, h),
                &vertical(0.0, h, &[(0.0, grey(top)), (1.0, grey(bottom))]),
                None,
            );
        }
        Background::Street | Background::Foliage => {
            let sky = if rng.chance(0.5) {
                [150, 190, 235]
            } else {
                [200, 205, 210]
            };
            fill(
                pm,
                &rect(0.0, 0.0, w, ground),
                &vertical(0.0, ground, &[(0.0, sky), (1.0, shade(sky, 1.1))]),
                None,
            );
            let road = if bg == Background::Street {
                grey(rng.range(70.0, 140.0) as u8)
            } else {
                [90, 120, 60]
            };
            fill(pm, &rect(0.0, ground - 2.0, w, h), &paint_rgb(road), None);
            let n = 8 + rng.below(25);
            for _ in 0..n {
                if bg == Background::Street {
                    // Buildings, windows, kerb lines.
                    let (x, bw) = (rng.range(-0.1, 1.0) * w, rng.range(0.05, 0.3) * w);
                    let top = rng.range(0.0, 0.7) * ground;
                    let c = grey(rng.range(60.0, 220.0) as u8);
                    fill(
                        pm,
                        &rect(x, top, x + bw, ground * rng.range(0.8, 1.0)),
                        &paint_rgb(c),
                        None,
                    );
                    for k in 0..rng.below(6) {
                        let wy = top + (k as f64 + 0.5) * 0.1 * ground;
                        fill(
                            pm,
                            &rect(x + 0.1 * bw, wy, x + 0.4 * bw, wy + 0.04 * ground),
                            &paint_rgb(shade(c, 0.5)),
                            None,
                        );
                    }
                } else {
                    // Tree crowns and trunks.
                    let (x, y) = (rng.range(0.0, 1.0) * w, rng.range(0.1, 0.9) * ground);
                    let r = rng.range(0.03, 0.12) * w;
                    let g = [
                        rng.range(20.0, 80.0) as u8,
                        rng.range(70.0, 150.0) as u8,
                        rng.range(20.0, 60.0) as u8,
                    ];
                    let pts: Vec<P> = (0..24)
                        .map(|k| {
                            let a = k as f64 / 24.0 * std::f64::consts::TAU;
                            let rr = r * rng.range(0.7, 1.1);
                            [x + rr * a.cos(), y + rr * a.sin()]
                        })
                        .collect();
                    fill(pm, &pts, &paint_rgb(g), None);
                    fill(
                        pm,
                        &rect(x - 0.05 * r, y, x + 0.05 * r, ground),
                        &paint_rgb([70, 50, 30]),
                        None,
                    );
                }
            }
        }
    }
}

/// A soft shadow on the ground under the body.
fn shadow(pm: &mut Pixmap, x0: f64, x1: f64, ground: f64, h: f64) {
    for k in 0..6 {
        let f = 1.0 + k as f64 * 0.06;
        let (cx, rx, ry) = ((x0 + x1) / 2.0, (x1 - x0) / 2.0 * f, h * f);
        let pts: Vec<P> = (0..48)
            .map(|i| {
                let a = i as f64 / 48.0 * std::f64::consts::TAU;
                [cx + rx * a.cos(), ground + ry * a.sin()]
            })
            .collect();
        let mut p = Paint::default();
        p.set_color_rgba8(0, 0, 0, 30);
        p.anti_alias = true;
        fill(pm, &pts, &p, None);
    }
}

/// Everything about one picture except the post-processing.
pub struct Scene<'a> {
    pub body: &'a Body,
    pub view: View,
    pub size: (u32, u32),
    pub style: Style,
    pub background: Background,
    pub occluders: &'a [Occluder],
    pub colour: [u8; 3],
}

/// Draw the scene.
pub fn render(scene: &Scene<'_>, rng: &mut Rng) -> Pixmap {
    let (w, h) = scene.size;
    let mut pm = Pixmap::new(w.max(1), h.max(1)).expect("non-empty picture");
    let v = &scene.view;
    let ground_px = v.project([v.centre, scene.body.ground])[1];
    let bg = if scene.style == Style::Lines && scene.background != Background::Cutout {
        Background::Plain
    } else {
        scene.background
    };
    if scene.style == Style::Lines && bg == Background::Plain {
        pm.fill(Color::WHITE);
    } else {
        background(&mut pm, bg, ground_px, rng);
    }
    let b = scene.body.bounds();
    let (bx0, bx1) = {
        let (a, c) = (v.project([b[0], 0.0])[0], v.project([b[2], 0.0])[0]);
        (a.min(c), a.max(c))
    };
    let line_w = (0.006 * v.scale).max(1.0);
    if scene.style == Style::Paint && bg != Background::Cutout && scene.body.eval != "negative" {
        shadow(&mut pm, bx0, bx1, ground_px, 0.04 * v.scale);
    }
    let proj = |pts: &[P]| -> Vec<P> { pts.iter().map(|&p| v.project(p)).collect() };
    let top_px = v.project([v.centre, b[1]])[1];
    let colour = scene.colour;
    for s in &scene.body.shapes {
        match (s, scene.style) {
            (Shape::Body(pts), Style::Paint) => {
                let pts = proj(pts);
                let paint = vertical(
                    top_px,
                    ground_px,
                    &[
                        (0.0, shade(colour, 1.25)),
                        (0.45, colour),
                        (1.0, shade(colour, 0.55)),
                    ],
                );
                fill(&mut pm, &pts, &paint, None);
                // A reflection band across the side, inside the body only.
                if let Some(p) = path(&pts, true) {
                    let mut mask = Mask::new(w.max(1), h.max(1)).expect("non-empty");
                    mask.fill_path(&p, FillRule::Winding, true, Transform::identity());
                    let y = top_px + (ground_px - top_px) * rng.range(0.35, 0.55);
                    let t = (ground_px - top_px) * rng.range(0.03, 0.08);
                    let band = [
                        [bx0 - 10.0, y],
                        [bx1 + 10.0, y - t],
                        [bx1 + 10.0, y + t],
                        [bx0 - 10.0, y + 2.0 * t],
                    ];
                    let mut light = Paint::default();
                    light.set_color_rgba8(255, 255, 255, 70);
                    light.anti_alias = true;
                    fill(&mut pm, &band, &light, Some(&mask));
                }
            }
            (Shape::Body(pts), Style::Flat) => {
                let pts = proj(pts);
                fill(&mut pm, &pts, &paint_rgb(colour), None);
                stroke(&mut pm, &pts, true, line_w * 1.5, [0, 0, 0]);
            }
            (Shape::Glass(pts), Style::Paint) => {
                let pts = proj(pts);
                let g = [40, 50, 60];
                let paint = vertical(
                    top_px,
                    top_px + (ground_px - top_px) * 0.5,
                    &[(0.0, shade(g, 1.8)), (1.0, g)],
                );
                fill(&mut pm, &pts, &paint, None);
            }
            (Shape::Glass(pts), Style::Flat) => {
                let pts = proj(pts);
                fill(&mut pm, &pts, &paint_rgb([150, 200, 230]), None);
                stroke(&mut pm, &pts, true, line_w, [0, 0, 0]);
            }
            (Shape::Panel(pts, c), Style::Paint | Style::Flat) => {
                let pts = proj(pts);
                fill(&mut pm, &pts, &paint_rgb(*c), None);
                if scene.style == Style::Flat {
                    stroke(&mut pm, &pts, true, line_w, [0, 0, 0]);
                }
            }
            (Shape::Line(pts), Style::Paint | Style::Flat) => {
                stroke(&mut pm, &proj(pts), false, line_w * 0.7, shade(colour, 0.4));
            }
            (Shape::Body(pts) | Shape::Glass(pts) | Shape::Panel(pts, _), Style::Lines) => {
                stroke(&mut pm, &proj(pts), true, line_w, [0, 0, 0]);
            }
            (Shape::Line(pts), Style::Lines) => {
                stroke(&mut pm, &proj(pts), false, line_w, [0, 0, 0])
            }
            (Shape::Well(pts), Style::Paint | Style::Flat) => {
                fill(&mut pm, &proj(pts), &paint_rgb([18, 18, 20]), None);
            }
            (Shape::Well(_), Style::Lines) => {}
        }
    }
    for wheel in &scene.body.wheels {
        let tyre = v.tyre(wheel, wheel.r);
        let rim = v.tyre(wheel, wheel.rim);
        match scene.style {
            Style::Lines => {
                stroke(&mut pm, &tyre, true, line_w, [0, 0, 0]);
                stroke(&mut pm, &rim, true, line_w, [0, 0, 0]);
            }
            _ => {
                let t = rng.range(12.0, 45.0) as u8;
                fill(&mut pm, &tyre, &paint_rgb([t, t, t]), None);
                let (c, _, ry) = ellipse_of(&rim);
                let m = rng.range(110.0, 220.0) as u8;
                let paint = if scene.style == Style::Paint {
                    vertical(
                        c[1] - ry,
                        c[1] + ry,
                        &[(0.0, [m, m, m]), (1.0, shade([m, m, m], 0.55))],
                    )
                } else {
                    paint_rgb([m, m, m])
                };
                fill(&mut pm, &rim, &paint, None);
                for k in 0..wheel.spokes {
                    let a = k as f64 / wheel.spokes as f64 * std::f64::consts::TAU + 0.3;
                    let e = [
                        wheel.c[0] + 0.95 * wheel.rim * a.cos(),
                        wheel.c[1] + 0.95 * wheel.rim * a.sin(),
                    ];
                    stroke(
                        &mut pm,
                        &[v.project(wheel.c), v.project(e)],
                        false,
                        0.08 * wheel.rim * v.scale,
                        shade([m, m, m], 0.4),
                    );
                }
                let hub = v.tyre(wheel, 0.2 * wheel.rim);
                fill(&mut pm, &hub, &paint_rgb(shade([m, m, m], 0.7)), None);
                if scene.style == Style::Flat {
                    stroke(&mut pm, &tyre, true, line_w * 1.5, [0, 0, 0]);
                }
            }
        }
    }
    let height_px = ground_px - top_px;
    for o in scene.occluders {
        match o {
            Occluder::Pole => {
                let x = rng.range(bx0 + 0.2 * (bx1 - bx0), bx1 - 0.2 * (bx1 - bx0));
                let pw = rng.range(0.015, 0.04) * (bx1 - bx0);
                let g = rng.range(40.0, 160.0) as u8;
                fill(
                    &mut pm,
                    &[[x, 0.0], [x + pw, 0.0], [x + pw, h as f64], [x, h as f64]],
                    &paint_rgb([g, g, g]),
                    None,
                );
            }
            Occluder::Bush => {
                let x = rng.range(bx0 + 0.25 * (bx1 - bx0), bx0 + 0.6 * (bx1 - bx0));
                let bw = rng.range(0.12, 0.25) * (bx1 - bx0);
                for _ in 0..12 {
                    let (cx, cy) = (
                        x + rng.range(0.0, bw),
                        ground_px - rng.range(0.0, 0.35) * height_px,
                    );
                    let r = rng.range(0.05, 0.12) * height_px;
                    let pts: Vec<P> = (0..20)
                        .map(|k| {
                            let a = k as f64 / 20.0 * std::f64::consts::TAU;
                            [cx + r * a.cos(), cy + r * a.sin()]
                        })
                        .collect();
                    let g = [
                        rng.range(20.0, 70.0) as u8,
                        rng.range(80.0, 140.0) as u8,
                        30,
                    ];
                    fill(&mut pm, &pts, &paint_rgb(g), None);
                }
            }
            Occluder::Neighbour => {
                let cover = rng.range(0.06, 0.14) * (bx1 - bx0);
                let (x0, x1) = if rng.chance(0.5) {
                    (0.0, bx0 + cover)
                } else {
                    (bx1 - cover, w as f64)
                };
                let c = [
                    rng.below(256) as u8,
                    rng.below(256) as u8,
                    rng.below(256) as u8,
                ];
                let y0 = ground_px - rng.range(0.5, 0.8) * height_px;
                fill(
                    &mut pm,
                    &[[x0, y0], [x1, y0], [x1, ground_px], [x0, ground_px]],
                    &paint_rgb(c),
                    None,
                );
            }
        }
    }
    pm
}
