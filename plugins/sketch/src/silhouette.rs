//! The product's silhouette in the sketch: where the rendering is shown.
//!
//! With no alpha in the rendering, the silhouette is the closed outline the
//! sketch's matched curves bound. A template's curves rarely close exactly
//! (a car's profile ends at the bumper bottom, its wheel arch starts a few
//! centimetres behind), so the outline is the morphological closing of the
//! curves: every curve point is grown by a gap radius, the region the grown
//! strokes enclose is filled, and the result shrunk back by the same
//! radius. When the curves enclose nothing (a roof and a belt line only),
//! their convex hull is used instead. Wheels `detect` reported for the
//! sketch (`meta.wheels`) are added as discs: a car's outline curves run
//! above its tyres.

use std::collections::VecDeque;

use restyle_sdk::{BezierChain, Point};

/// How far curve ends may be apart and still close the outline, as a
/// share of the diagonal of the curves' bounding box. Not tuned on a
/// picture: the widest break between consecutive outline curves of the car
/// template (`front_profile` ends at `front_bottom`, the front arch at
/// `front_arch_end`: 0.13 wheelbase, 7.7 % of the template's diagonal) must
/// close, which needs a radius of half of it; 5 % leaves a margin.
pub const GAP: f64 = 0.05;

/// Below this share of the curves' convex hull, the filled outline is
/// taken as "the curves do not close" and the hull is used. Not tuned: it
/// sits in the wide gap between closed and open outlines measured on the
/// two bundled cars (`meta.sketch.silhouette_fill`). Closed, the checked
/// curves of `docs/samples/` fill 0.83 (cartoon) and 0.92 (hatchback) of
/// their hull; open at one end, what stays filled is the part closed on
/// its own: 0.45 without the cartoon's front profile, 0.36 without its
/// rear profile, 0.35 with the curves `detect` finds on it (no rear
/// profile), 0.01 with roof, belt, rocker and arches only.
pub const MIN_FILL: f64 = 0.7;

/// How the silhouette was made (reported in `meta.sketch.silhouette`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// The rendering's own alpha, warped.
    Alpha,
    /// The closed outline of the sketch's curves.
    Outline,
    /// The convex hull of the sketch's curves (they enclose nothing).
    Hull,
}

impl Source {
    /// The name in `meta`.
    pub fn name(self) -> &'static str {
        match self {
            Source::Alpha => "alpha",
            Source::Outline => "outline",
            Source::Hull => "hull",
        }
    }
}

/// Coverage in `0..=1` per pixel, row-major.
#[derive(Clone, Debug)]
pub struct Mask {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Coverage per pixel.
    pub data: Vec<f32>,
    /// The filled outline's share of the curves' convex hull (0 when
    /// nothing was filled).
    pub fill: f64,
}

impl Mask {
    /// Coverage at a pixel.
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }
}

/// Squared Euclidean distance transform, one dimension (Felzenszwalb and
/// Huttenlocher's lower envelope of parabolas): `f` holds 0 at sites,
/// infinity elsewhere; only sites enter the envelope.
fn edt_1d(f: &[f64], out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let mut k: Option<usize> = None;
    for q in 0..f.len() {
        if f[q].is_infinite() {
            continue;
        }
        let Some(mut kk) = k else {
            k = Some(0);
            v[0] = q;
            z[0] = f64::NEG_INFINITY;
            z[1] = f64::INFINITY;
            continue;
        };
        let qf = q as f64;
        loop {
            let p = v[kk];
            let pf = p as f64;
            let s = ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf));
            if s <= z[kk] && kk > 0 {
                kk -= 1;
                continue;
            }
            kk += 1;
            v[kk] = q;
            z[kk] = s;
            z[kk + 1] = f64::INFINITY;
            break;
        }
        k = Some(kk);
    }
    if k.is_none() {
        out.fill(f64::INFINITY);
        return;
    }
    let mut k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let d = q as f64 - v[k] as f64;
        *o = d * d + f[v[k]];
    }
}

/// Distance (px) from every pixel to the nearest pixel where `site` holds.
pub fn distance(site: &[bool], w: usize, h: usize) -> Vec<f32> {
    // Squared distances are stored as f32 (a quarter of a 24 MP sketch's
    // f64 cost); each line is worked in f64.
    let mut d: Vec<f32> = site
        .iter()
        .map(|&s| if s { 0.0 } else { f32::INFINITY })
        .collect();
    let n = w.max(h);
    let (mut f, mut out) = (vec![0.0f64; n], vec![0.0f64; n]);
    let (mut v, mut z) = (vec![0usize; n], vec![0.0f64; n + 1]);
    for x in 0..w {
        for y in 0..h {
            f[y] = d[y * w + x] as f64;
        }
        edt_1d(&f[..h], &mut out[..h], &mut v, &mut z);
        for y in 0..h {
            d[y * w + x] = out[y] as f32;
        }
    }
    for y in 0..h {
        for x in 0..w {
            f[x] = d[y * w + x] as f64;
        }
        edt_1d(&f[..w], &mut out[..w], &mut v, &mut z);
        for x in 0..w {
            d[y * w + x] = out[x].sqrt() as f32;
        }
    }
    d
}

/// The convex hull of points, counter-clockwise in y-down coordinates'
/// mirror (Andrew's monotone chain); fewer than 3 distinct points give
/// what there is.
pub fn convex_hull(points: &[Point]) -> Vec<Point> {
    let mut p: Vec<Point> = points.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross =
        |o: Point, a: Point, b: Point| (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
    let mut hull: Vec<Point> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// Signed distance (positive inside) from `p` to a convex polygon given by
/// [`convex_hull`]: the smallest distance to an edge line.
fn inside_distance(hull: &[Point], p: Point) -> f64 {
    if hull.len() < 3 {
        return f64::NEG_INFINITY;
    }
    let mut d = f64::INFINITY;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        let e = b - a;
        let len = e.norm().max(1e-12);
        // Counter-clockwise in this orientation: inside is to the left.
        let s = (e.x * (p.y - a.y) - e.y * (p.x - a.x)) / len;
        d = d.min(s);
    }
    d
}

/// Coverage from a signed distance (px, positive inside) over a soft edge
/// `feather` px wide.
fn soft(d: f64, feather: f64) -> f32 {
    (d / feather.max(1e-3) + 0.5).clamp(0.0, 1.0) as f32
}

/// The silhouette of these sketch-space curves in a `w × h` picture, with
/// wheel discs `(centre, radius)` added; the soft edge is `feather` px.
pub fn from_curves(
    curves: &[BezierChain],
    wheels: &[(Point, f64)],
    w: usize,
    h: usize,
    feather: f64,
) -> (Mask, Source) {
    let points: Vec<Point> = curves
        .iter()
        .flat_map(|c| c.sample_by_arc_step(1.0).into_iter().map(|s| s.point))
        .collect();
    let hull = convex_hull(&points);
    let mut data = vec![0.0f32; w * h];
    let mut source = Source::Hull;
    let mut fill = 0.0;
    if hull.len() >= 3 && w > 0 && h > 0 {
        let (lo, hi) = points.iter().fold(
            (
                Point::new(f64::MAX, f64::MAX),
                Point::new(f64::MIN, f64::MIN),
            ),
            |(lo, hi), p| {
                (
                    Point::new(lo.x.min(p.x), lo.y.min(p.y)),
                    Point::new(hi.x.max(p.x), hi.y.max(p.y)),
                )
            },
        );
        let gap = (GAP * (hi - lo).norm()).max(2.0);
        let mut site = vec![false; w * h];
        for p in &points {
            let (x, y) = (p.x.floor(), p.y.floor());
            if x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < h {
                site[y as usize * w + x as usize] = true;
            }
        }
        let to_curve = distance(&site, w, h);
        // Fill the outside from the border, through pixels farther than
        // the gap radius from every curve.
        let free = |i: usize| to_curve[i] > gap as f32;
        let mut outside = vec![false; w * h];
        let mut queue = VecDeque::new();
        for x in 0..w {
            for y in [0, h - 1] {
                queue.push_back(y * w + x);
            }
        }
        for y in 0..h {
            for x in [0, w - 1] {
                queue.push_back(y * w + x);
            }
        }
        while let Some(i) = queue.pop_front() {
            if outside[i] || !free(i) {
                continue;
            }
            outside[i] = true;
            let (x, y) = (i % w, i / w);
            if x > 0 {
                queue.push_back(i - 1);
            }
            if x + 1 < w {
                queue.push_back(i + 1);
            }
            if y > 0 {
                queue.push_back(i - w);
            }
            if y + 1 < h {
                queue.push_back(i + w);
            }
        }
        // Shrink the filled region back by the gap radius.
        let to_outside = distance(&outside, w, h);
        let mut filled = 0usize;
        for (d, o) in data.iter_mut().zip(&to_outside) {
            *d = soft(*o as f64 - gap, feather);
            if *d >= 0.5 {
                filled += 1;
            }
        }
        let hull_area = polygon_area(&hull);
        if hull_area >= 1.0 {
            fill = filled as f64 / hull_area;
        }
        if filled > 0 && hull_area >= 1.0 && fill >= MIN_FILL {
            source = Source::Outline;
        }
    }
    if source == Source::Hull && polygon_area(&hull) >= 1.0 {
        for y in 0..h {
            for x in 0..w {
                let p = Point::new(x as f64 + 0.5, y as f64 + 0.5);
                data[y * w + x] = soft(inside_distance(&hull, p), feather);
            }
        }
    }
    for &(c, r) in wheels {
        let reach = r + feather + 1.0;
        let span = |lo: f64, hi: f64, n: usize| {
            (lo.floor().max(0.0) as usize).min(n)..(hi.ceil().max(0.0) as usize).min(n)
        };
        for y in span(c.y - reach, c.y + reach, h) {
            for x in span(c.x - reach, c.x + reach, w) {
                let p = Point::new(x as f64 + 0.5, y as f64 + 0.5);
                let v = soft(r - p.distance(c), feather);
                let d = &mut data[y * w + x];
                *d = d.max(v);
            }
        }
    }
    (
        Mask {
            width: w,
            height: h,
            data,
            fill,
        },
        source,
    )
}

fn polygon_area(p: &[Point]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        .abs()
        / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(a: Point, b: Point) -> BezierChain {
        BezierChain::new(vec![a, a.lerp(b, 1.0 / 3.0), a.lerp(b, 2.0 / 3.0), b]).unwrap()
    }

    #[test]
    fn distance_transform_is_euclidean() {
        let (w, h) = (9, 7);
        let mut site = vec![false; w * h];
        site[3 * w + 4] = true;
        let d = distance(&site, w, h);
        assert_eq!(d[3 * w + 4], 0.0);
        assert!((d[0] - (16.0f32 + 9.0).sqrt()).abs() < 1e-5);
        assert!((d[3 * w + 8] - 4.0).abs() < 1e-6);
    }

    #[test]
    fn a_box_with_gaps_closes_and_open_lines_fall_back_to_the_hull() {
        let p = Point::new;
        // A 60×40 box whose corners are open by 4 px.
        let sides = [
            line(p(22.0, 20.0), p(78.0, 20.0)),
            line(p(80.0, 22.0), p(80.0, 58.0)),
            line(p(78.0, 60.0), p(22.0, 60.0)),
            line(p(20.0, 58.0), p(20.0, 22.0)),
        ];
        let (m, src) = from_curves(&sides, &[], 100, 80, 1.0);
        assert_eq!(src, Source::Outline);
        assert_eq!(m.at(50, 40), 1.0);
        assert_eq!(m.at(5, 5), 0.0);
        assert_eq!(m.at(50, 70), 0.0);
        // One line encloses nothing and has no hull.
        let (m, src) = from_curves(&sides[..1], &[], 100, 80, 1.0);
        assert_eq!(src, Source::Hull);
        assert_eq!(m.at(50, 40), 0.0);
        // Two parallel lines enclose nothing either: their hull is the box.
        let open = [sides[0].clone(), sides[2].clone()];
        let (m, _) = from_curves(&open, &[(p(50.0, 75.0), 4.0)], 100, 80, 1.0);
        assert_eq!(m.at(50, 40), 1.0);
        assert_eq!(m.at(50, 75), 1.0, "wheel disc added");
        assert_eq!(m.at(10, 40), 0.0);
    }
}
