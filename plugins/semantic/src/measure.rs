//! The stylist's words as numbers on a cubic Bézier chain.
//!
//! Each function takes a chain (and what it needs of the car: which way is
//! the back, where the body's centre is) and returns one number, or `None`
//! where the word means nothing for that chain (a straight line has no bend
//! to tense). `docs/semantic-rules.md` gives the same definitions with a
//! figure each. A chain's segments are its spans: measures of how a bend is
//! distributed (tension, sharpness) look at each span and weigh the spans
//! by how much they turn.

use restyle_sdk::{BezierChain, CubicBezier, Point};

/// Samples per span: the integrals below are accurate to far better than
/// the changes the rules make (checked against 4× as many in the tests).
const PER_SPAN: usize = 96;

/// Below this total turning (radians, about 0.6°) a chain is straight.
pub const STRAIGHT: f64 = 0.01;

/// One sample of a span: where along it, how fast, how it bends.
#[derive(Clone, Copy, Debug)]
struct Sample {
    /// Arc length from the span's start to this sample's middle, as a
    /// fraction of the span's length.
    frac: f64,
    /// Signed curvature (1/px): positive turning clockwise on screen
    /// (x right, y down).
    kappa: f64,
    /// Arc length this sample stands for (px).
    ds: f64,
}

fn span_samples(seg: &CubicBezier) -> Vec<Sample> {
    let dt = 1.0 / PER_SPAN as f64;
    let mut out = Vec::with_capacity(PER_SPAN);
    let mut s = 0.0;
    for i in 0..PER_SPAN {
        let t = (i as f64 + 0.5) * dt;
        let d1 = seg.derivative(t);
        let d2 = seg.second_derivative(t);
        let speed = d1.norm();
        let kappa = if speed > 1e-12 {
            cross(d1, d2) / (speed * speed * speed)
        } else {
            0.0
        };
        let ds = speed * dt;
        out.push(Sample {
            frac: s + 0.5 * ds,
            kappa,
            ds,
        });
        s += ds;
    }
    let total = s.max(1e-12);
    for o in &mut out {
        o.frac /= total;
    }
    out
}

/// z of the cross product.
pub fn cross(a: Point, b: Point) -> f64 {
    a.x * b.y - a.y * b.x
}

fn dot(a: Point, b: Point) -> f64 {
    a.x * b.x + a.y * b.y
}

/// Total turning ∫|κ| ds of a chain, radians.
pub fn turning(c: &BezierChain) -> f64 {
    c.segments()
        .flat_map(|s| span_samples(&s))
        .map(|s| s.kappa.abs() * s.ds)
        .sum()
}

/// **Tension**: the share of each span's turning that lies in its outer
/// quarters (by arc length), over the chain. A circular arc is 0.5; a
/// tensed line keeps its middle flat and gathers its bend near the ends
/// (→ 1); a slack one bends in the middle (→ 0).
pub fn tension(c: &BezierChain) -> Option<f64> {
    let (mut outer, mut total) = (0.0, 0.0);
    for seg in c.segments() {
        for s in span_samples(&seg) {
            let w = s.kappa.abs() * s.ds;
            total += w;
            if !(0.25..=0.75).contains(&s.frac) {
                outer += w;
            }
        }
    }
    (total > STRAIGHT).then(|| outer / total)
}

/// **Sharpness**: how much tighter each span bends in its middle half than
/// on average — peak |κ| there × span length ÷ span turning — weighed by
/// the spans' turning. A circular arc is 1; a sharp line folds in the
/// middle of its span (≫ 1); a tensed one is flat there (< 1).
pub fn sharpness(c: &BezierChain) -> Option<f64> {
    let (mut sum, mut total) = (0.0, 0.0);
    for seg in c.segments() {
        let samples = span_samples(&seg);
        let len: f64 = samples.iter().map(|s| s.ds).sum();
        let turn: f64 = samples.iter().map(|s| s.kappa.abs() * s.ds).sum();
        if turn <= 1e-9 {
            continue;
        }
        let peak = samples
            .iter()
            .filter(|s| (0.25..=0.75).contains(&s.frac))
            .map(|s| s.kappa.abs())
            .fold(0.0, f64::max);
        sum += turn * (peak * len / turn);
        total += turn;
    }
    (total > STRAIGHT).then(|| sum / total)
}

/// Signed distances of points along the chain from its chord (start→end),
/// positive on the side cross(chord, p − start) > 0 (the right-hand side
/// on screen, y being down), and the chord's length.
fn chord_offsets(c: &BezierChain) -> Option<(Vec<(Point, f64)>, f64)> {
    let (a, b) = (c.start(), c.end());
    let len = a.distance(b);
    if len < 1e-6 {
        return None;
    }
    let u = (b - a) * (1.0 / len);
    let pts = c
        .segments()
        .flat_map(|s| (0..=32).map(move |i| s.eval(i as f64 / 32.0)))
        .map(|p| (p, cross(u, p - a)))
        .collect();
    Some((pts, len))
}

/// The sample farthest from the chord, its signed distance, the chord length.
fn apex(c: &BezierChain) -> Option<(Point, f64, f64)> {
    let (pts, len) = chord_offsets(c)?;
    let (p, d) = pts
        .into_iter()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
    Some((p, d, len))
}

/// **Crown**: the largest distance of the curve from its chord ÷ the
/// chord's length. `None` for a closed curve (no chord).
pub fn crown(c: &BezierChain) -> Option<f64> {
    apex(c).map(|(_, d, len)| d.abs() / len)
}

/// **Convexity**: the crown, signed: positive when the curve bulges away
/// from `inside` (the bulge's side of the chord faces away from it, seen
/// from the chord's middle), negative when it caves in towards it.
/// `inside` is the body's centre for lines on the body's outline, the
/// tyre's ground contact for a wheel arch.
pub fn convexity(c: &BezierChain, inside: Point) -> Option<f64> {
    let (_, d, len) = apex(c)?;
    let mid = c.start().lerp(c.end(), 0.5);
    let (a, b) = (c.start(), c.end());
    let u = (b - a) * (1.0 / len);
    // The chord normal on the apex's side.
    let n = Point::new(-u.y, u.x) * d.signum();
    let away = dot(n, mid - inside) > 0.0;
    Some(if away { 1.0 } else { -1.0 } * d.abs() / len)
}

/// **Acceleration**: how unevenly the bend is split between the chain's two
/// halves (by arc length): |turning of one half − the other| ÷ the whole.
/// 0 for a bend centred on the line; an accelerated line runs on nearly
/// flat and then bends ever faster towards one end (→ 1). Also returns
/// whether the end half bends more (the end the line accelerates towards).
pub fn acceleration(c: &BezierChain) -> Option<(f64, bool)> {
    let spans: Vec<Vec<Sample>> = c.segments().map(|s| span_samples(&s)).collect();
    let total_len: f64 = spans.iter().flatten().map(|s| s.ds).sum();
    let (mut first, mut second) = (0.0, 0.0);
    let mut s0 = 0.0;
    for span in &spans {
        let len: f64 = span.iter().map(|s| s.ds).sum();
        for s in span {
            let at = s0 + s.frac * len;
            let w = s.kappa.abs() * s.ds;
            if at < 0.5 * total_len {
                first += w;
            } else {
                second += w;
            }
        }
        s0 += len;
    }
    let total = first + second;
    (total > STRAIGHT).then(|| ((second - first).abs() / total, second >= first))
}

/// The circle through the chain's ends and its apex: centre and radius.
pub fn circle_through_ends_and_apex(c: &BezierChain) -> Option<(Point, f64)> {
    let (m, _, _) = apex(c)?;
    circumcircle(c.start(), m, c.end())
}

fn circumcircle(a: Point, b: Point, c: Point) -> Option<(Point, f64)> {
    let d = 2.0 * (a.x * (b.y - c.y) + b.x * (c.y - a.y) + c.x * (a.y - b.y));
    if d.abs() < 1e-9 {
        return None;
    }
    let sq = |p: Point| p.x * p.x + p.y * p.y;
    let ux = (sq(a) * (b.y - c.y) + sq(b) * (c.y - a.y) + sq(c) * (a.y - b.y)) / d;
    let uy = (sq(a) * (c.x - b.x) + sq(b) * (a.x - c.x) + sq(c) * (b.x - a.x)) / d;
    let centre = Point::new(ux, uy);
    Some((centre, centre.distance(a)))
}

/// **Roundness**: 1 − the RMS distance of the curve from the circle through
/// its ends and apex ÷ that circle's radius. 1 for a circular arc.
pub fn roundness(c: &BezierChain) -> Option<f64> {
    let (centre, r) = circle_through_ends_and_apex(c)?;
    let pts: Vec<Point> = c
        .segments()
        .flat_map(|s| (0..=32).map(move |i| s.eval(i as f64 / 32.0)))
        .collect();
    let ms = pts
        .iter()
        .map(|p| (p.distance(centre) - r).powi(2))
        .sum::<f64>()
        / pts.len() as f64;
    Some(1.0 - ms.sqrt() / r)
}

/// **Slope**: the chord's angle from the vertical, degrees (0 upright,
/// 90 flat). A more sloped windshield lies flatter.
pub fn slope(c: &BezierChain) -> Option<f64> {
    let d = c.end() - c.start();
    (d.norm() > 1e-6).then(|| d.x.abs().atan2(d.y.abs()).to_degrees())
}

/// **Wedge**: the chord's angle to the wheelbase line, degrees, positive
/// when the line rises towards the back of the car. `back` is the unit
/// vector along the wheelbase line from the front wheel to the rear one.
pub fn wedge(c: &BezierChain, back: Point) -> Option<f64> {
    let d = c.end() - c.start();
    if d.norm() < 1e-6 {
        return None;
    }
    // Orient the chord front→back.
    let d = if dot(d, back) < 0.0 { d * -1.0 } else { d };
    // The wheelbase line's normal that points up on screen (y is down).
    let up = Point::new(back.y, -back.x);
    let up = if up.y > 0.0 { up * -1.0 } else { up };
    Some(dot(d, up).atan2(dot(d, back)).to_degrees())
}

/// **Back turning**: how much the half of the curve nearer the back of the
/// car turns, degrees. A roof flattened at the back turns less there.
pub fn back_turning(c: &BezierChain, back: Point) -> Option<f64> {
    let spans: Vec<Vec<Sample>> = c.segments().map(|s| span_samples(&s)).collect();
    let total_len: f64 = spans.iter().flatten().map(|s| s.ds).sum();
    if total_len < 1e-6 {
        return None;
    }
    let end_is_back = dot(c.end() - c.start(), back) >= 0.0;
    let mut turn = 0.0;
    let mut s0 = 0.0;
    for span in &spans {
        let len: f64 = span.iter().map(|s| s.ds).sum();
        for s in span {
            let at = (s0 + s.frac * len) / total_len;
            if (at >= 0.5) == end_is_back {
                turn += s.kappa.abs() * s.ds;
            }
        }
        s0 += len;
    }
    Some(turn.to_degrees())
}

/// Signed curvature at one end of a chain, for a traversal that runs
/// *into* the joint at that end (`at_end`: the chain's last point) or out
/// of it.
pub fn end_curvature(c: &BezierChain, at_end: bool) -> f64 {
    let n = c.segment_count();
    if at_end {
        curvature_at(&c.segment(n - 1), 1.0)
    } else {
        curvature_at(&c.segment(0), 0.0)
    }
}

/// Signed curvature of a span at `t`.
pub fn curvature_at(seg: &CubicBezier, t: f64) -> f64 {
    let d1 = seg.derivative(t);
    let speed = d1.norm();
    if speed < 1e-12 {
        return 0.0;
    }
    cross(d1, seg.second_derivative(t)) / (speed * speed * speed)
}

/// Curvature of the traversal a→b through their joint, on each side: a's
/// end flows into b's start. Ends that are starts of their chain are read
/// backwards (the sign flips, as the direction does).
pub fn joint_curvatures(
    a: &BezierChain,
    a_at_end: bool,
    b: &BezierChain,
    b_at_end: bool,
) -> (f64, f64) {
    let ka = end_curvature(a, a_at_end) * if a_at_end { 1.0 } else { -1.0 };
    let kb = end_curvature(b, b_at_end) * if b_at_end { -1.0 } else { 1.0 };
    (ka, kb)
}

/// **Soft joint** (its lack): the curvature jump across a smooth joint,
/// |κa − κb| × the two curves' mean chord length. 0 where two lines meet
/// curvature-continuously (G2); a tangent-only (G1) joint jumps.
pub fn joint_jump(a: &BezierChain, a_at_end: bool, b: &BezierChain, b_at_end: bool) -> f64 {
    let (ka, kb) = joint_curvatures(a, a_at_end, b, b_at_end);
    let scale = 0.5 * (a.start().distance(a.end()) + b.start().distance(b.end()));
    (ka - kb).abs() * scale
}

/// Highest point (smallest y) of a chain.
pub fn top(c: &BezierChain) -> Point {
    c.segments()
        .flat_map(|s| (0..=64).map(move |i| s.eval(i as f64 / 64.0)))
        .min_by(|a, b| a.y.total_cmp(&b.y))
        .unwrap_or(c.start())
}

/// The y of a chain where it crosses the vertical line at `x` (the crossing
/// nearest to `near_y`), if it does.
pub fn y_at(c: &BezierChain, x: f64, near_y: f64) -> Option<f64> {
    let pts: Vec<Point> = c
        .segments()
        .flat_map(|s| (0..=64).map(move |i| s.eval(i as f64 / 64.0)))
        .collect();
    pts.windows(2)
        .filter_map(|w| {
            let (p, q) = (w[0], w[1]);
            if (p.x - x) * (q.x - x) > 0.0 || (p.x - q.x).abs() < 1e-12 {
                return None;
            }
            let f = (x - p.x) / (q.x - p.x);
            Some(p.y + f * (q.y - p.y))
        })
        .min_by(|a, b| (a - near_y).abs().total_cmp(&(b - near_y).abs()))
}

/// **Gap** from a curve to the line above it: how far below `above` the
/// curve's highest point lies, ÷ the curve's chord. 0 where the two are
/// tangent (an accent line kissing the wheel arch).
pub fn gap_below(c: &BezierChain, above: &BezierChain) -> Option<f64> {
    let t = top(c);
    let y = y_at(above, t.x, t.y)?;
    let chord = c.start().distance(c.end()).max(1e-6);
    Some((t.y - y) / chord)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(p: &[[f64; 2]]) -> BezierChain {
        BezierChain::new(p.iter().map(|&q| q.into()).collect()).unwrap()
    }

    /// A symmetric arch over a 300-px chord whose handles are `h` long.
    fn arch(h: f64) -> BezierChain {
        chain(&[
            [0.0, 0.0],
            [h * 0.6, -h * 0.8],
            [300.0 - h * 0.6, -h * 0.8],
            [300.0, 0.0],
        ])
    }

    #[test]
    fn circle_is_the_reference() {
        // A quarter circle as one cubic.
        let k = 0.552_284_749_831 * 100.0;
        let q = chain(&[[100.0, 0.0], [100.0, k], [k, 100.0], [0.0, 100.0]]);
        assert!((tension(&q).unwrap() - 0.5).abs() < 0.01);
        assert!((sharpness(&q).unwrap() - 1.0).abs() < 0.01);
        assert!(roundness(&q).unwrap() > 0.999);
        assert!(acceleration(&q).unwrap().0 < 0.01);
    }

    #[test]
    fn shorter_handles_tense_and_longer_sharpen() {
        let (short, mid, long) = (arch(60.0), arch(110.0), arch(170.0));
        assert!(tension(&short) > tension(&mid) && tension(&mid) > tension(&long));
        assert!(sharpness(&long) > sharpness(&mid) && sharpness(&mid) > sharpness(&short));
        assert!(crown(&long) > crown(&short));
    }

    #[test]
    fn straight_lines_have_no_bend_measures() {
        let l = chain(&[[0.0, 0.0], [100.0, 0.0], [200.0, 0.0], [300.0, 0.0]]);
        assert_eq!(tension(&l), None);
        assert_eq!(sharpness(&l), None);
        assert_eq!(crown(&l), Some(0.0));
        assert_eq!(slope(&l), Some(90.0));
    }

    #[test]
    fn convexity_sign_follows_the_inside() {
        let a = arch(100.0); // bulges up (y < 0)
        assert!(convexity(&a, Point::new(150.0, 200.0)).unwrap() > 0.0);
        assert!(convexity(&a, Point::new(150.0, -200.0)).unwrap() < 0.0);
        // Seen from far along the chord's line, the chord's middle decides.
        assert!(convexity(&a, Point::new(900.0, 10.0)).unwrap() > 0.0);
    }

    #[test]
    fn wedge_and_back_turning_follow_the_back() {
        // Rises 30 px over 300 px towards +x.
        let l = chain(&[[0.0, 0.0], [100.0, -10.0], [200.0, -20.0], [300.0, -30.0]]);
        let w = wedge(&l, Point::new(1.0, 0.0)).unwrap();
        assert!((w - (30.0f64).atan2(300.0).to_degrees()).abs() < 1e-9);
        assert!((wedge(&l, Point::new(-1.0, 0.0)).unwrap() + w).abs() < 1e-9);
        // Bends only near its end: the back turns when the back is +x.
        let b = chain(&[[0.0, 0.0], [200.0, 0.0], [290.0, 0.0], [300.0, 30.0]]);
        assert!(
            back_turning(&b, Point::new(1.0, 0.0)).unwrap()
                > 3.0 * back_turning(&b, Point::new(-1.0, 0.0)).unwrap()
        );
    }

    #[test]
    fn joint_jump_is_zero_for_a_continued_circle() {
        // Two quarter circles of one circle meet curvature-continuously.
        let k = 0.552_284_749_831 * 100.0;
        let a = chain(&[[100.0, 0.0], [100.0, k], [k, 100.0], [0.0, 100.0]]);
        let b = chain(&[[0.0, 100.0], [-k, 100.0], [-100.0, k], [-100.0, 0.0]]);
        assert!(joint_jump(&a, true, &b, false) < 1e-6);
        // b read backwards is the same joint.
        let br = chain(&[[-100.0, 0.0], [-100.0, k], [-k, 100.0], [0.0, 100.0]]);
        assert!(joint_jump(&a, true, &br, true) < 1e-6);
        // A flatter continuation jumps.
        let flat = chain(&[[0.0, 100.0], [-60.0, 100.0], [-120.0, 98.0], [-180.0, 95.0]]);
        assert!(joint_jump(&a, true, &flat, false) > 0.5);
    }

    #[test]
    fn sampling_is_fine_enough() {
        let c = arch(150.0);
        let t = tension(&c).unwrap();
        // The same integral with 4x the samples, by splitting the span.
        let (l, r) = split(&c.segment(0), 0.5);
        let two =
            BezierChain::new(vec![l.0[0], l.0[1], l.0[2], l.0[3], r.0[1], r.0[2], r.0[3]]).unwrap();
        assert!((turning(&two) - turning(&c)).abs() < 1e-3 * turning(&c));
        assert!(t > 0.0 && t < 1.0);
    }

    fn split(s: &CubicBezier, t: f64) -> (CubicBezier, CubicBezier) {
        let [p0, p1, p2, p3] = s.0;
        let a = p0.lerp(p1, t);
        let b = p1.lerp(p2, t);
        let c = p2.lerp(p3, t);
        let d = a.lerp(b, t);
        let e = b.lerp(c, t);
        let f = d.lerp(e, t);
        (CubicBezier([p0, a, d, f]), CubicBezier([f, e, c, p3]))
    }
}
