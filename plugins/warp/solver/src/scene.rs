//! Synthetic scenes and measurements shared by the tests and the benchmark:
//! the character-line edit, the coordinate-ramp image, and the metrics of
//! `docs/benchmarks.md` (curve fidelity, border drift, far-field motion).

use restyle_sdk::geometry::{BezierChain, Point};
use restyle_sdk::{ColorLayout, Curve, Image, Pixels};

/// Three character lines on a `width × height` image (scaled from
/// 1500 × 1000), moved 20–60 px; `gain` multiplies the moves (3 for the
/// fold-stress scene).
pub fn character_lines(width: f64, height: f64, gain: f64) -> Vec<Curve> {
    let (sx, sy) = (width / 1500.0, height / 1000.0);
    let p = |x: f64, y: f64| Point::new(x * sx, y * sy);
    let chain = |pts: [(f64, f64); 4]| {
        BezierChain::new(pts.iter().map(|&(x, y)| p(x, y)).collect()).expect("4 points")
    };
    let moved = |c: &BezierChain, d: [(f64, f64); 4]| {
        let mut t = c.clone();
        for (q, (dx, dy)) in t.points_mut().iter_mut().zip(d) {
            *q = *q + Point::new(dx * gain * sx, dy * gain * sy);
        }
        t
    };
    // Roof line lowered 40–60 px in the middle, belt line raised 20–30 px
    // at the back, rocker line pushed 20 px down at the front.
    let roof = chain([
        (350.0, 330.0),
        (600.0, 180.0),
        (950.0, 170.0),
        (1200.0, 320.0),
    ]);
    let belt = chain([
        (250.0, 500.0),
        (600.0, 470.0),
        (900.0, 470.0),
        (1300.0, 490.0),
    ]);
    let rocker = chain([
        (300.0, 760.0),
        (600.0, 780.0),
        (900.0, 780.0),
        (1250.0, 760.0),
    ]);
    let mut out = Vec::new();
    for (id, src, d) in [
        (
            "roof",
            roof,
            [(0.0, 0.0), (0.0, 60.0), (0.0, 40.0), (0.0, 0.0)],
        ),
        (
            "belt",
            belt,
            [(0.0, 0.0), (0.0, 0.0), (0.0, -20.0), (0.0, -30.0)],
        ),
        (
            "rocker",
            rocker,
            [(0.0, 20.0), (0.0, 20.0), (0.0, 0.0), (0.0, 0.0)],
        ),
    ] {
        let mut c = Curve::new(id, src.clone());
        c.target = Some(moved(&src, d));
        out.push(c);
    }
    out
}

/// A 16-bit RGB ramp: R = x, G = y of each pixel centre, scaled so 0..65535
/// spans the image; B = 0. Warping it records any method's map.
pub fn coordinate_ramp(width: u32, height: u32) -> Image {
    let mut v = Vec::with_capacity(width as usize * height as usize * 3);
    for y in 0..height {
        for x in 0..width {
            v.push(((x as f64 + 0.5) / width as f64 * 65535.0).round() as u16);
            v.push(((y as f64 + 0.5) / height as f64 * 65535.0).round() as u16);
            v.push(0);
        }
    }
    Image::new(width, height, ColorLayout::Rgb, Pixels::U16(v)).expect("sized")
}

/// Read a warped ramp back as the source position at a point (bilinear
/// between pixel centres).
pub fn ramp_lookup(img: &Image, p: Point) -> Point {
    let Pixels::U16(v) = img.pixels() else {
        panic!("ramp images are 16-bit")
    };
    let (w, h) = (img.width() as usize, img.height() as usize);
    let ch = img.layout().channels();
    let (fx, fy) = (p.x - 0.5, p.y - 0.5);
    let (x0, y0) = (fx.floor(), fy.floor());
    let (ax, ay) = (fx - x0, fy - y0);
    let at = |x: f64, y: f64, c: usize| {
        let xi = (x as isize).clamp(0, w as isize - 1) as usize;
        let yi = (y as isize).clamp(0, h as isize - 1) as usize;
        v[(yi * w + xi) * ch + c] as f64
    };
    let mut out = [0.0; 2];
    for (c, o) in out.iter_mut().enumerate() {
        *o = at(x0, y0, c) * (1.0 - ax) * (1.0 - ay)
            + at(x0 + 1.0, y0, c) * ax * (1.0 - ay)
            + at(x0, y0 + 1.0, c) * (1.0 - ax) * ay
            + at(x0 + 1.0, y0 + 1.0, c) * ax * ay;
    }
    Point::new(out[0] / 65535.0 * w as f64, out[1] / 65535.0 * h as f64)
}

/// Mean and max of a set of distances.
pub fn mean_max(d: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut s, mut n, mut m) = (0.0, 0usize, 0.0f64);
    for x in d {
        s += x;
        n += 1;
        m = m.max(x);
    }
    (if n == 0 { 0.0 } else { s / n as f64 }, m)
}

/// Curve fidelity of a source-position lookup: for target points every
/// 0.25 px along each curve, the distance between where the map sends them
/// and their corresponding source point (mean, max).
pub fn curve_fidelity(curves: &[Curve], lookup: impl Fn(Point) -> Point) -> (f64, f64) {
    let mut d = Vec::new();
    for c in curves {
        let Some(t) = &c.target else { continue };
        for pair in crate::correspondence::arc_pairs(&c.source, t, 0.25) {
            d.push(lookup(pair.target).distance(pair.source));
        }
    }
    mean_max(d.into_iter())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_reads_back_pixel_centres() {
        let img = coordinate_ramp(300, 200);
        let p = ramp_lookup(&img, Point::new(120.5, 33.5));
        assert!(p.distance(Point::new(120.5, 33.5)) < 0.01, "{p:?}");
        let q = ramp_lookup(&img, Point::new(77.25, 150.8));
        assert!(q.distance(Point::new(77.25, 150.8)) < 0.01, "{q:?}");
    }
}
