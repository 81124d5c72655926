//! Pixels: the rendering read through the map, laid into the sketch inside
//! the silhouette, and the sketch's lines put back on top.

use rayon::prelude::*;
use restyle_sdk::{ColorLayout, Image, Pixels, Point};
use restyle_warp_solver::solve::NodeMap;

use crate::silhouette::Mask;

/// How the sketch's lines are kept over the rendering.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lines {
    /// Multiply by the sketch's value (its brightest channel): dark
    /// strokes stay dark, white paper and coloured fills leave the
    /// rendering as it is.
    Multiply,
    /// Paint the strokes over, in their own colour, as opaque as they
    /// are dark.
    Over,
    /// Not kept.
    None,
}

/// An image read as RGBA in `0..=1`, gray spread to RGB, no alpha as 1.
pub struct Reader<'a> {
    image: &'a Image,
    channels: usize,
    scale: f32,
}

impl<'a> Reader<'a> {
    /// View an image.
    pub fn new(image: &'a Image) -> Self {
        Self {
            image,
            channels: image.layout().channels(),
            scale: 1.0 / image.max_value() as f32,
        }
    }

    fn raw(&self, i: usize) -> f32 {
        match self.image.pixels() {
            Pixels::U8(v) => v[i] as f32,
            Pixels::U16(v) => v[i] as f32,
        }
    }

    /// The pixel at integer coordinates (in range).
    pub fn get(&self, x: usize, y: usize) -> [f32; 4] {
        let i = (y * self.image.width() as usize + x) * self.channels;
        let s = self.scale;
        match self.image.layout() {
            ColorLayout::Gray => {
                let g = self.raw(i) * s;
                [g, g, g, 1.0]
            }
            ColorLayout::GrayAlpha => {
                let g = self.raw(i) * s;
                [g, g, g, self.raw(i + 1) * s]
            }
            ColorLayout::Rgb => [
                self.raw(i) * s,
                self.raw(i + 1) * s,
                self.raw(i + 2) * s,
                1.0,
            ],
            ColorLayout::Rgba => [
                self.raw(i) * s,
                self.raw(i + 1) * s,
                self.raw(i + 2) * s,
                self.raw(i + 3) * s,
            ],
        }
    }

    /// Bilinear sample at a point (pixel centres at k + 0.5), with
    /// premultiplied colour so transparent pixels do not bleed, and how
    /// much of the sample lies inside the image (0 far outside, soft over
    /// the last pixel).
    pub fn sample(&self, p: Point) -> ([f32; 4], f32) {
        let (w, h) = (self.image.width() as f64, self.image.height() as f64);
        let inside = (p.x.min(w - p.x).min(p.y).min(h - p.y) + 0.5).clamp(0.0, 1.0) as f32;
        if inside == 0.0 {
            return ([0.0; 4], 0.0);
        }
        let (fx, fy) = (p.x - 0.5, p.y - 0.5);
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = ((fx - x0) as f32, (fy - y0) as f32);
        let clamp = |v: f64, n: f64| v.clamp(0.0, n - 1.0) as usize;
        let (xa, xb) = (clamp(x0, w), clamp(x0 + 1.0, w));
        let (ya, yb) = (clamp(y0, h), clamp(y0 + 1.0, h));
        let mut acc = [0.0f32; 4];
        for (x, y, wt) in [
            (xa, ya, (1.0 - tx) * (1.0 - ty)),
            (xb, ya, tx * (1.0 - ty)),
            (xa, yb, (1.0 - tx) * ty),
            (xb, yb, tx * ty),
        ] {
            let c = self.get(x, y);
            for k in 0..3 {
                acc[k] += c[k] * c[3] * wt;
            }
            acc[3] += c[3] * wt;
        }
        (acc, inside)
    }
}

/// Share of the sketch's pixels taken to be at least as bright as its
/// paper: a sketch is mostly paper, so its 80th percentile of value is the
/// paper's, and a scanned off-white sheet does not darken the rendering
/// under `lines=multiply`.
pub const PAPER_PERCENTILE: f64 = 0.8;

/// The value (brightest channel, over white) of the sketch's paper.
fn paper_value(sk: &Reader<'_>, w: usize, h: usize) -> f32 {
    let mut hist = [0usize; 256];
    let step = ((w * h) / 200_000).max(1);
    let mut n = 0;
    for i in (0..w * h).step_by(step) {
        let s = sk.get(i % w, i / w);
        let v = (0..3).map(|k| s[k] * s[3] + 1.0 - s[3]).fold(0.0, f32::max);
        hist[(v * 255.0).round().clamp(0.0, 255.0) as usize] += 1;
        n += 1;
    }
    let want = (n as f64 * (1.0 - PAPER_PERCENTILE)).ceil() as usize;
    let mut seen = 0;
    for v in (0..256).rev() {
        seen += hist[v];
        if seen >= want.max(1) {
            // A dark "paper" is a picture, not a sheet: never brighten more
            // than twofold.
            return (v as f32 / 255.0).max(0.5);
        }
    }
    1.0
}

/// What the composite is made of.
pub struct Layers<'a> {
    /// The rendering (source of paint, glass and wheels).
    pub rendering: &'a Image,
    /// The sketch (size, background and lines of the result).
    pub sketch: &'a Image,
    /// Sketch pixel → rendering point.
    pub map: &'a NodeMap,
    /// The silhouette, when the rendering has no alpha; with alpha, the
    /// rendering's own (warped) alpha is the silhouette.
    pub silhouette: Option<&'a Mask>,
    /// How the sketch's lines are kept.
    pub lines: Lines,
}

/// The composite, the size of the sketch: RGB, or RGBA when the sketch has
/// alpha; 16-bit when either input is.
pub fn compose(l: &Layers<'_>) -> Image {
    let (w, h) = (l.sketch.width() as usize, l.sketch.height() as usize);
    let alpha_out = l.sketch.layout().has_alpha();
    let layout = if alpha_out {
        ColorLayout::Rgba
    } else {
        ColorLayout::Rgb
    };
    let ch = layout.channels();
    let depth = l.rendering.bit_depth().max(l.sketch.bit_depth());
    let (rend, sk) = (Reader::new(l.rendering), Reader::new(l.sketch));
    let paper = paper_value(&sk, w, h);
    // Written straight into the output's sample type, row by row: no
    // float copy of the whole picture.
    let pixel = |x: usize, y: usize, out: &mut [f32; 4]| {
        let s = sk.get(x, y);
        let q = l.map.eval(Point::new(x as f64 + 0.5, y as f64 + 0.5));
        let (c, inside) = rend.sample(q);
        // Coverage of the product here: the silhouette (or the rendering's
        // alpha), and only where the map lands in the rendering.
        let m = inside
            * match l.silhouette {
                Some(mask) => mask.at(x, y),
                None => c[3],
            };
        // The rendering's colour, un-premultiplied.
        let p = if c[3] > 1e-6 {
            [c[0] / c[3], c[1] / c[3], c[2] / c[3]]
        } else {
            [0.0; 3]
        };
        // The sketch's value over white where it is transparent (a
        // transparent sketch has no lines), relative to its paper's.
        let over_white = |k: usize| s[k] * s[3] + (1.0 - s[3]);
        let value = (over_white(0).max(over_white(1)).max(over_white(2)) / paper).min(1.0);
        let dressed: [f32; 3] = std::array::from_fn(|k| match l.lines {
            Lines::Multiply => p[k] * value,
            Lines::Over => p[k] * value + s[k] * (1.0 - value),
            Lines::None => p[k],
        });
        // Straight-alpha "over": the product on top of the sketch.
        let a = m + s[3] * (1.0 - m);
        for k in 0..3 {
            out[k] = if a > 1e-6 {
                (dressed[k] * m + s[k] * s[3] * (1.0 - m)) / a
            } else {
                0.0
            };
        }
        out[3] = a;
    };
    fn rows<T: Copy + Default + Send>(
        (w, h, ch): (usize, usize, usize),
        max: f32,
        from: fn(f32) -> T,
        pixel: &(dyn Fn(usize, usize, &mut [f32; 4]) + Sync),
    ) -> Vec<T> {
        let mut buf = vec![T::default(); w * h * ch];
        buf.par_chunks_mut(w * ch).enumerate().for_each(|(y, row)| {
            let mut px = [0.0f32; 4];
            for (x, out) in row.chunks_exact_mut(ch).enumerate() {
                pixel(x, y, &mut px);
                for (o, v) in out.iter_mut().zip(px) {
                    *o = from(v.clamp(0.0, 1.0) * max + 0.5);
                }
            }
        });
        buf
    }
    let dims = (w, h, ch);
    let pixels = if depth > 8 {
        Pixels::U16(rows(dims, 65535.0, |v| v as u16, &pixel))
    } else {
        Pixels::U8(rows(dims, 255.0, |v| v as u8, &pixel))
    };
    Image::new(w as u32, h as u32, layout, pixels).expect("sized to the sketch")
}
