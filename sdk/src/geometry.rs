//! Cubic Bézier chains: the plain-Rust geometry every plugin shares.
//!
//! Compiled into each plugin (never called across the ABI), so it is free to
//! grow. Coordinates follow the curves file: pixels, x right, y down.

use serde::{Deserialize, Serialize};

/// A point or vector in image pixels. Serialised as `[x, y]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 2]", into = "[f64; 2]")]
pub struct Point {
    /// Horizontal coordinate, to the right.
    pub x: f64,
    /// Vertical coordinate, downwards.
    pub y: f64,
}

impl Point {
    /// A point from its coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean length, treating the point as a vector.
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Distance to another point.
    pub fn distance(self, other: Point) -> f64 {
        (self - other).norm()
    }

    /// Both coordinates finite (not NaN, not infinite).
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }

    /// Linear interpolation: `self` at `t = 0`, `other` at `t = 1`.
    pub fn lerp(self, other: Point, t: f64) -> Point {
        self + (other - self) * t
    }
}

impl From<[f64; 2]> for Point {
    fn from([x, y]: [f64; 2]) -> Self {
        Self { x, y }
    }
}

impl From<Point> for [f64; 2] {
    fn from(p: Point) -> Self {
        [p.x, p.y]
    }
}

impl std::ops::Add for Point {
    type Output = Point;
    fn add(self, o: Point) -> Point {
        Point::new(self.x + o.x, self.y + o.y)
    }
}

impl std::ops::Sub for Point {
    type Output = Point;
    fn sub(self, o: Point) -> Point {
        Point::new(self.x - o.x, self.y - o.y)
    }
}

impl std::ops::Mul<f64> for Point {
    type Output = Point;
    fn mul(self, s: f64) -> Point {
        Point::new(self.x * s, self.y * s)
    }
}

/// An axis-aligned box, `min` top-left and `max` bottom-right.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingBox {
    /// Smallest x and y.
    pub min: Point,
    /// Largest x and y.
    pub max: Point,
}

impl BoundingBox {
    fn around(p: Point) -> Self {
        Self { min: p, max: p }
    }

    fn include(&mut self, p: Point) {
        self.min = Point::new(self.min.x.min(p.x), self.min.y.min(p.y));
        self.max = Point::new(self.max.x.max(p.x), self.max.y.max(p.y));
    }

    /// The smallest box holding both.
    pub fn union(mut self, other: BoundingBox) -> Self {
        self.include(other.min);
        self.include(other.max);
        self
    }

    /// Width and height.
    pub fn size(&self) -> Point {
        self.max - self.min
    }

    /// Whether the box touches a `width`×`height` image (edges count):
    /// a curve whose box does not lies wholly outside the picture.
    pub fn meets_image(&self, width: f64, height: f64) -> bool {
        self.max.x >= 0.0 && self.max.y >= 0.0 && self.min.x <= width && self.min.y <= height
    }
}

/// One cubic Bézier segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicBezier(pub [Point; 4]);

impl CubicBezier {
    /// The point at parameter `t` in `[0, 1]`.
    pub fn eval(&self, t: f64) -> Point {
        let [p0, p1, p2, p3] = self.0;
        let s = 1.0 - t;
        p0 * (s * s * s) + p1 * (3.0 * s * s * t) + p2 * (3.0 * s * t * t) + p3 * (t * t * t)
    }

    /// The first derivative (tangent, not normalised) at `t`.
    pub fn derivative(&self, t: f64) -> Point {
        let [p0, p1, p2, p3] = self.0;
        let s = 1.0 - t;
        (p1 - p0) * (3.0 * s * s) + (p2 - p1) * (6.0 * s * t) + (p3 - p2) * (3.0 * t * t)
    }

    /// The second derivative at `t`.
    pub fn second_derivative(&self, t: f64) -> Point {
        let [p0, p1, p2, p3] = self.0;
        (p2 - p1 * 2.0 + p0) * (6.0 * (1.0 - t)) + (p3 - p2 * 2.0 + p1) * (6.0 * t)
    }

    /// Arc length between parameters `t0` and `t1`.
    pub fn arc_length_between(&self, t0: f64, t1: f64) -> f64 {
        // Adaptive Gauss–Legendre: exact enough (1e-9 px) for pixel work and
        // robust near cusps, where a single fixed rule loses accuracy.
        adaptive_length(self, t0, t1, gauss_length(self, t0, t1), 12)
    }

    /// Arc length of the whole segment.
    pub fn arc_length(&self) -> f64 {
        self.arc_length_between(0.0, 1.0)
    }

    /// Exact bounding box (extremes from the derivative's roots).
    pub fn bounding_box(&self) -> BoundingBox {
        let [p0, p1, p2, p3] = self.0;
        let mut bb = BoundingBox::around(p0);
        bb.include(p3);
        for axis in 0..2 {
            let c = |p: Point| if axis == 0 { p.x } else { p.y };
            // d/dt of the cubic is a quadratic a t² + b t + c.
            let (a0, a1, a2, a3) = (c(p0), c(p1), c(p2), c(p3));
            let a = 3.0 * (-a0 + 3.0 * a1 - 3.0 * a2 + a3);
            let b = 6.0 * (a0 - 2.0 * a1 + a2);
            let cc = 3.0 * (a1 - a0);
            for t in quadratic_roots(a, b, cc) {
                if t > 0.0 && t < 1.0 {
                    bb.include(self.eval(t));
                }
            }
        }
        bb
    }
}

const GAUSS5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_47),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_47),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

fn gauss_length(seg: &CubicBezier, t0: f64, t1: f64) -> f64 {
    let half = 0.5 * (t1 - t0);
    let mid = 0.5 * (t1 + t0);
    GAUSS5
        .iter()
        .map(|&(x, w)| w * seg.derivative(mid + half * x).norm())
        .sum::<f64>()
        * half
}

fn adaptive_length(seg: &CubicBezier, t0: f64, t1: f64, whole: f64, depth: u32) -> f64 {
    let mid = 0.5 * (t0 + t1);
    let left = gauss_length(seg, t0, mid);
    let right = gauss_length(seg, mid, t1);
    if depth == 0 || (left + right - whole).abs() <= 1e-10 * (1.0 + whole) {
        left + right
    } else {
        adaptive_length(seg, t0, mid, left, depth - 1)
            + adaptive_length(seg, mid, t1, right, depth - 1)
    }
}

fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a.abs() < 1e-12 {
        if b.abs() < 1e-12 {
            return vec![];
        }
        return vec![-c / b];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return vec![];
    }
    let sq = disc.sqrt();
    vec![(-b + sq) / (2.0 * a), (-b - sq) / (2.0 * a)]
}

/// A sample taken along a chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArcSample {
    /// Where the sample lies.
    pub point: Point,
    /// Chain parameter: segment index plus local `t` (so `0..=n`).
    pub param: f64,
    /// Arc length from the chain's first point to this sample.
    pub arc: f64,
}

/// Why a list of control points is not a Bézier chain.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// Not `3n + 1` points with `n ≥ 1`.
    #[error("expected 3n + 1 control points (4, 7, 10, ...), found {0}")]
    PointCount(usize),
    /// A coordinate is NaN or infinite.
    #[error("control point {index} is not finite: [{x}, {y}]")]
    NotFinite {
        /// Which control point.
        index: usize,
        /// Its x.
        x: f64,
        /// Its y.
        y: f64,
    },
}

/// A chain of cubic Bézier segments sharing endpoints: `3n + 1` control
/// points for `n` segments. Serialised as a list of `[x, y]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct BezierChain {
    points: Vec<Point>,
}

impl BezierChain {
    /// A chain from its control points, checked.
    pub fn new(points: Vec<Point>) -> Result<Self, ChainError> {
        let chain = Self { points };
        chain.validate()?;
        Ok(chain)
    }

    /// Check point count and finiteness (deserialisation does not).
    pub fn validate(&self) -> Result<(), ChainError> {
        let n = self.points.len();
        if n < 4 || (n - 1) % 3 != 0 {
            return Err(ChainError::PointCount(n));
        }
        if let Some((index, p)) = self.points.iter().enumerate().find(|(_, p)| !p.is_finite()) {
            return Err(ChainError::NotFinite {
                index,
                x: p.x,
                y: p.y,
            });
        }
        Ok(())
    }

    /// The control points.
    pub fn points(&self) -> &[Point] {
        &self.points
    }

    /// The control points, to edit in place (count must stay `3n + 1`).
    pub fn points_mut(&mut self) -> &mut [Point] {
        &mut self.points
    }

    /// Number of cubic segments.
    pub fn segment_count(&self) -> usize {
        self.points.len().saturating_sub(1) / 3
    }

    /// Segment `i`.
    pub fn segment(&self, i: usize) -> CubicBezier {
        let p = &self.points[3 * i..3 * i + 4];
        CubicBezier([p[0], p[1], p[2], p[3]])
    }

    /// All segments in order.
    pub fn segments(&self) -> impl Iterator<Item = CubicBezier> + '_ {
        (0..self.segment_count()).map(|i| self.segment(i))
    }

    /// First control point.
    pub fn start(&self) -> Point {
        self.points[0]
    }

    /// Last control point.
    pub fn end(&self) -> Point {
        self.points[self.points.len() - 1]
    }

    /// First point equals last point (within a thousandth of a pixel).
    pub fn is_closed(&self) -> bool {
        self.start().distance(self.end()) < 1e-3
    }

    fn split_param(&self, u: f64) -> (usize, f64) {
        let n = self.segment_count();
        let u = u.clamp(0.0, n as f64);
        let i = (u.floor() as usize).min(n - 1);
        (i, u - i as f64)
    }

    /// The point at chain parameter `u` in `[0, n]` (segment index + local t).
    pub fn eval(&self, u: f64) -> Point {
        let (i, t) = self.split_param(u);
        self.segment(i).eval(t)
    }

    /// The derivative with respect to `u` at chain parameter `u`.
    pub fn derivative(&self, u: f64) -> Point {
        let (i, t) = self.split_param(u);
        self.segment(i).derivative(t)
    }

    /// Total arc length.
    pub fn arc_length(&self) -> f64 {
        self.segments().map(|s| s.arc_length()).sum()
    }

    /// Exact bounding box of the curve (not of the control polygon).
    pub fn bounding_box(&self) -> BoundingBox {
        self.segments()
            .map(|s| s.bounding_box())
            .reduce(BoundingBox::union)
            .unwrap_or(BoundingBox::around(self.start()))
    }

    /// The point at normalised arc length `u` in `[0, 1]`, given this
    /// chain's arc samples (from [`Self::sample_by_arc_step`], fine enough
    /// for the accuracy wanted): the parameter is interpolated between the
    /// samples, then evaluated, so the point is exactly on the curve. How
    /// the warp pairs source and target points, and how the preview places
    /// mesh vertices on a target.
    pub fn at_arc_fraction(&self, samples: &[ArcSample], u: f64) -> Point {
        let total = samples.last().map_or(0.0, |s| s.arc);
        if total <= 0.0 || samples.len() < 2 {
            return self.start();
        }
        let s = u.clamp(0.0, 1.0) * total;
        let k = samples
            .partition_point(|a| a.arc < s)
            .clamp(1, samples.len() - 1);
        let (a, b) = (samples[k - 1], samples[k]);
        let f = if b.arc > a.arc {
            (s - a.arc) / (b.arc - a.arc)
        } else {
            0.0
        };
        self.eval(a.param + (b.param - a.param) * f)
    }

    /// Samples from start to end, consecutive ones at most `step` apart
    /// along the curve and spaced evenly in arc length. Always includes both
    /// endpoints; a zero-length chain gives just its start.
    pub fn sample_by_arc_step(&self, step: f64) -> Vec<ArcSample> {
        assert!(step > 0.0, "arc step must be positive");
        // A fine table of (param, arc), then invert it by interpolation:
        // accurate to far below a pixel and cheap.
        let per_seg = 64;
        let mut table: Vec<(f64, f64)> = vec![(0.0, 0.0)];
        let mut arc = 0.0;
        for (i, seg) in self.segments().enumerate() {
            for k in 1..=per_seg {
                let t0 = (k - 1) as f64 / per_seg as f64;
                let t1 = k as f64 / per_seg as f64;
                arc += seg.arc_length_between(t0, t1);
                table.push((i as f64 + t1, arc));
            }
        }
        let total = arc;
        if total <= 0.0 {
            return vec![ArcSample {
                point: self.start(),
                param: 0.0,
                arc: 0.0,
            }];
        }
        let count = (total / step).ceil().max(1.0) as usize;
        let mut out = Vec::with_capacity(count + 1);
        let mut j = 0;
        for k in 0..=count {
            let s = total * k as f64 / count as f64;
            while j + 1 < table.len() - 1 && table[j + 1].1 < s {
                j += 1;
            }
            let (u0, a0) = table[j];
            let (u1, a1) = table[j + 1];
            let f = if a1 > a0 { (s - a0) / (a1 - a0) } else { 0.0 };
            let mut param = u0 + (u1 - u0) * f.clamp(0.0, 1.0);
            // Newton on the arc length inside the cell: exact even where the
            // curve's speed changes fast (linear interpolation is not).
            let seg_index = (u0.floor() as usize).min(self.segment_count() - 1);
            let seg = self.segment(seg_index);
            let base = seg_index as f64;
            for _ in 0..4 {
                let err = a0 + seg.arc_length_between(u0 - base, param - base) - s;
                let speed = seg.derivative(param - base).norm();
                if err.abs() < 1e-9 || speed < 1e-12 {
                    break;
                }
                param = (param - err / speed).clamp(u0, u1);
            }
            out.push(ArcSample {
                point: self.eval(param),
                param,
                arc: s,
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(a: Point, b: Point) -> BezierChain {
        BezierChain::new(vec![a, a.lerp(b, 1.0 / 3.0), a.lerp(b, 2.0 / 3.0), b]).unwrap()
    }

    #[test]
    fn a_box_meets_the_image_when_it_touches_it() {
        let boxed = |a, b| line(a, b).bounding_box();
        let p = Point::new;
        assert!(
            boxed(p(-5.0, 5.0), p(0.0, 6.0)).meets_image(10.0, 10.0),
            "on the edge"
        );
        assert!(
            boxed(p(-5.0, -5.0), p(20.0, 20.0)).meets_image(10.0, 10.0),
            "around it"
        );
        assert!(
            !boxed(p(-5.0, 5.0), p(-0.1, 6.0)).meets_image(10.0, 10.0),
            "left of it"
        );
        assert!(
            !boxed(p(3.0, 10.5), p(4.0, 12.0)).meets_image(10.0, 10.0),
            "below it"
        );
    }

    #[test]
    fn straight_segment_length_and_midpoint() {
        let c = line(Point::new(0.0, 0.0), Point::new(30.0, 40.0));
        assert!((c.arc_length() - 50.0).abs() < 1e-9);
        let m = c.eval(0.5);
        assert!((m.x - 15.0).abs() < 1e-12 && (m.y - 20.0).abs() < 1e-12);
    }

    #[test]
    fn quarter_circle_length() {
        // The classic 4/3·tan(π/8) approximation of a unit quarter circle.
        let k = 0.552_284_749_831;
        let r = 100.0;
        let c = BezierChain::new(vec![
            Point::new(r, 0.0),
            Point::new(r, k * r),
            Point::new(k * r, r),
            Point::new(0.0, r),
        ])
        .unwrap();
        let quarter = std::f64::consts::FRAC_PI_2 * r;
        assert!((c.arc_length() - quarter).abs() < 0.01 * r / 100.0 * 5.0);
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let s = CubicBezier([
            Point::new(0.0, 0.0),
            Point::new(10.0, 50.0),
            Point::new(60.0, -20.0),
            Point::new(90.0, 10.0),
        ]);
        for t in [0.1, 0.4, 0.77] {
            let h = 1e-6;
            let fd = (s.eval(t + h) - s.eval(t - h)) * (0.5 / h);
            let d = s.derivative(t);
            assert!((fd - d).norm() < 1e-5);
        }
    }

    #[test]
    fn bounding_box_includes_bulge() {
        let c = BezierChain::new(vec![
            Point::new(0.0, 0.0),
            Point::new(0.0, -100.0),
            Point::new(100.0, -100.0),
            Point::new(100.0, 0.0),
        ])
        .unwrap();
        let bb = c.bounding_box();
        assert!((bb.min.y - (-75.0)).abs() < 1e-9, "{bb:?}");
        assert_eq!(bb.max, Point::new(100.0, 0.0));
    }

    #[test]
    fn arc_sampling_is_even_and_below_step() {
        let c = BezierChain::new(vec![
            Point::new(0.0, 0.0),
            Point::new(200.0, 0.0),
            Point::new(0.0, 100.0),
            Point::new(200.0, 100.0),
            Point::new(250.0, 100.0),
            Point::new(300.0, 50.0),
            Point::new(310.0, 0.0),
        ])
        .unwrap();
        let samples = c.sample_by_arc_step(1.5);
        assert_eq!(samples.first().unwrap().point, c.start());
        assert!(samples.last().unwrap().point.distance(c.end()) < 1e-9);
        for w in samples.windows(2) {
            let chord = w[0].point.distance(w[1].point);
            assert!(chord <= 1.5 + 1e-6, "chord {chord}");
            assert!((w[1].arc - w[0].arc - (samples[1].arc)).abs() < 1e-9);
        }
        // Arc values agree with the real arc length.
        let total = c.arc_length();
        assert!((samples.last().unwrap().arc - total).abs() < 1e-6);
    }

    #[test]
    fn chain_validation() {
        assert_eq!(
            BezierChain::new(vec![Point::default(); 5]).unwrap_err(),
            ChainError::PointCount(5)
        );
        let mut pts = vec![Point::default(); 4];
        pts[2].y = f64::NAN;
        assert!(matches!(
            BezierChain::new(pts).unwrap_err(),
            ChainError::NotFinite { index: 2, .. }
        ));
    }

    #[test]
    fn closed_and_zero_length() {
        let p = Point::new(5.0, 5.0);
        let c = BezierChain::new(vec![p; 4]).unwrap();
        assert!(c.is_closed());
        assert_eq!(c.sample_by_arc_step(1.0).len(), 1);
    }
}
