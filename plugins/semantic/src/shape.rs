//! The edits the rules make to a chain, each driven by one number (the
//! knob), 0 leaving the chain exactly as it was.
//!
//! Each measure of [`crate::measure`] has its edit (see
//! [`crate::rules::Measure::edit`]); [`crate::edit`] turns the knob until the
//! measure reaches the value a rule asks for. Edits that only reshape a
//! line keep its end points; those that change proportions move end points
//! and leave the curves that meet there to [`restyle_sdk::joints::follow`].

use restyle_sdk::{BezierChain, Point};

use crate::measure::{self, cross};

/// Every handle (the control points next to an on-curve point) scaled by
/// `e^k` along its own direction: k < 0 tenses the line (its bend gathers
/// at the on-curve points), k > 0 slackens and sharpens it. Directions are
/// kept, so every G1 joint stays G1.
pub fn scale_handles(c: &BezierChain, k: f64) -> BezierChain {
    let f = k.exp();
    let mut out = c.clone();
    let src = c.points();
    let pts = out.points_mut();
    for s in 0..c.segment_count() {
        let i = 3 * s;
        pts[i + 1] = src[i] + (src[i + 1] - src[i]) * f;
        pts[i + 2] = src[i + 3] + (src[i + 2] - src[i + 3]) * f;
    }
    out
}

/// The curve's inside slid along its chord towards one end (the chain's
/// last point when `to_end`) by `k` × chord × 4u(1 − u) (u as in
/// [`bulge`]): its bend moves towards that end, so the line runs on
/// gently and then bends ever faster — it accelerates. End points stay.
pub fn slide(c: &BezierChain, k: f64, to_end: bool) -> BezierChain {
    let (a, b) = (c.start(), c.end());
    let len = a.distance(b).max(1e-9);
    let dir = (b - a) * (if to_end { 1.0 } else { -1.0 } / len);
    bulge(c, k, dir)
}

/// The unit normal of the chord pointing to the side the curve bulges to
/// (its apex side), and the chord's length.
pub fn bulge_normal(c: &BezierChain) -> Option<(Point, f64)> {
    let (a, b) = (c.start(), c.end());
    let len = a.distance(b);
    if len < 1e-6 {
        return None;
    }
    let u = (b - a) * (1.0 / len);
    // The side where cross(u, p - a) > 0.
    let pos = Point::new(-u.y, u.x);
    let mut side: f64 = 0.0;
    for s in c.segments() {
        for i in 1..32 {
            let d = cross(u, s.eval(i as f64 / 32.0) - a);
            if d.abs() > side.abs() {
                side = d;
            }
        }
    }
    let n = if side < 0.0 { pos * -1.0 } else { pos };
    Some((n, len))
}

/// The curve pushed off its chord along `normal`: each control point by
/// `k` × chord × 4u(1 − u), u its place in the chain (0, 1/3, 2/3, 1 for
/// one span; the Greville abscissae of the chain), so the end points stay
/// and the middle moves most. Interior on-curve points carry their handles
/// along, so joints inside the chain keep their tangents.
pub fn bulge(c: &BezierChain, k: f64, normal: Point) -> BezierChain {
    let len = c.start().distance(c.end()).max(1e-9);
    let src = c.points();
    let n = src.len();
    let weight = |i: usize| {
        let u = i as f64 / (n - 1) as f64;
        4.0 * u * (1.0 - u)
    };
    let mut out = c.clone();
    let pts = out.points_mut();
    for i in 1..n - 1 {
        // A handle beside an interior on-curve point moves with that point.
        let anchor = match i % 3 {
            1 if i > 1 => i - 1,
            2 if i + 1 < n - 1 => i + 1,
            _ => i,
        };
        pts[i] = src[i] + normal * (k * len * weight(anchor));
    }
    out
}

/// The chain blended towards the circular arc through its ends and apex
/// (`s` = 1: that arc, with the same number of spans; `s` < 0: away from
/// it). `None` when the three points are on a line.
pub fn toward_circle(c: &BezierChain, s: f64) -> Option<BezierChain> {
    let (centre, r) = measure::circle_through_ends_and_apex(c)?;
    let (a, b) = (c.start(), c.end());
    let ang = |p: Point| (p.y - centre.y).atan2(p.x - centre.x);
    let a0 = ang(a);
    // The sweep from a to b that passes the apex side.
    let mid = c.eval(c.segment_count() as f64 * 0.5);
    let mut sweep = ang(b) - a0;
    let wrap = |x: f64| {
        let tau = std::f64::consts::TAU;
        (x % tau + tau) % tau
    };
    let via = wrap(ang(mid) - a0);
    let fwd = wrap(sweep);
    sweep = if via <= fwd {
        fwd
    } else {
        fwd - std::f64::consts::TAU
    };
    let n = c.segment_count();
    let step = sweep / n as f64;
    let h = 4.0 / 3.0 * (step / 4.0).tan() * r;
    let on = |t: f64| centre + Point::new(t.cos(), t.sin()) * r;
    let tangent = |t: f64| Point::new(-t.sin(), t.cos());
    let mut arc = Vec::with_capacity(3 * n + 1);
    for i in 0..n {
        let t0 = a0 + step * i as f64;
        let t1 = t0 + step;
        if i == 0 {
            arc.push(on(t0));
        }
        arc.push(on(t0) + tangent(t0) * h);
        arc.push(on(t1) - tangent(t1) * h);
        arc.push(on(t1));
    }
    // Exact end points, whatever the rounding.
    arc[0] = a;
    arc[3 * n] = b;
    let pts: Vec<Point> = c
        .points()
        .iter()
        .zip(&arc)
        .map(|(p, q)| p.lerp(*q, s))
        .collect();
    BezierChain::new(pts).ok()
}

/// Every control point turned by `angle` (radians, screen orientation)
/// about the chord's middle.
pub fn rotate(c: &BezierChain, angle: f64) -> BezierChain {
    let m = c.start().lerp(c.end(), 0.5);
    let (s, co) = angle.sin_cos();
    let mut out = c.clone();
    for p in out.points_mut() {
        let d = *p - m;
        *p = m + Point::new(d.x * co - d.y * s, d.x * s + d.y * co);
    }
    out
}

/// A horizontal shear that moves the chain's upper end by `dx` px and keeps
/// its lower end: each point moves in proportion to its height above the
/// lower end. Turns a windshield about its base.
pub fn shear_top(c: &BezierChain, dx: f64) -> BezierChain {
    let (a, b) = (c.start(), c.end());
    let (low, high) = if a.y >= b.y { (a, b) } else { (b, a) };
    let h = (low.y - high.y).max(1e-9);
    let mut out = c.clone();
    for p in out.points_mut() {
        p.x += dx * ((low.y - p.y) / h);
    }
    out
}

/// The handle at the back end of the chain (the end further along `back`)
/// turned by `s` × the angle between it and the back half's chord: s = 1
/// lays it along that chord (the back half runs straight), s < 0 turns it
/// away (the back drops harder). Its length is kept.
pub fn turn_back_handle(c: &BezierChain, s: f64, back: Point) -> BezierChain {
    let end_is_back = (c.end() - c.start()).x * back.x + (c.end() - c.start()).y * back.y >= 0.0;
    let n = c.points().len();
    let (pi, hi) = if end_is_back { (n - 1, n - 2) } else { (0, 1) };
    let p = c.points()[pi];
    let h = c.points()[hi] - p;
    let mid = c.eval(c.segment_count() as f64 * 0.5);
    let want = mid - p;
    if h.norm() < 1e-9 || want.norm() < 1e-9 {
        return c.clone();
    }
    let ang = cross(h, want).atan2(h.x * want.x + h.y * want.y) * s;
    let (sn, co) = ang.sin_cos();
    let mut out = c.clone();
    out.points_mut()[hi] = p + Point::new(h.x * co - h.y * sn, h.x * sn + h.y * co);
    out
}

/// The handle next to one end scaled by `f` along its direction.
pub fn scale_end_handle(c: &BezierChain, at_end: bool, f: f64) -> BezierChain {
    let n = c.points().len();
    let (pi, hi) = if at_end { (n - 1, n - 2) } else { (0, 1) };
    let mut out = c.clone();
    let p = c.points()[pi];
    out.points_mut()[hi] = p + (c.points()[hi] - p) * f;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure;

    fn chain(p: &[[f64; 2]]) -> BezierChain {
        BezierChain::new(p.iter().map(|&q| q.into()).collect()).unwrap()
    }

    fn arch() -> BezierChain {
        chain(&[[0.0, 0.0], [40.0, -60.0], [260.0, -70.0], [300.0, 0.0]])
    }

    #[test]
    fn zero_knob_is_identity() {
        let c = arch();
        let back = Point::new(1.0, 0.0);
        let (n, _) = bulge_normal(&c).unwrap();
        assert_eq!(scale_handles(&c, 0.0), c);
        assert_eq!(slide(&c, 0.0, true), c);
        assert_eq!(bulge(&c, 0.0, n), c);
        assert_eq!(toward_circle(&c, 0.0).unwrap(), c);
        assert_eq!(rotate(&c, 0.0), c);
        assert_eq!(shear_top(&c, 0.0), c);
        assert_eq!(turn_back_handle(&c, 0.0, back), c);
    }

    #[test]
    fn bulge_moves_the_middle_along_the_normal_in_proportion() {
        let c = arch();
        let (n, _) = bulge_normal(&c).unwrap();
        assert!(n.y < 0.0, "the arch bulges up: {n:?}");
        let d1 = bulge(&c, 0.1, n).eval(0.5) - c.eval(0.5);
        let d2 = bulge(&c, 0.2, n).eval(0.5) - c.eval(0.5);
        assert!(d1.x.abs() < 1e-9 && d1.y < 0.0, "{d1:?}");
        assert!((d2.y - 2.0 * d1.y).abs() < 1e-9);
        assert!(measure::crown(&bulge(&c, 0.1, n)) > measure::crown(&c));
        let b = bulge(&c, 0.1, n);
        assert_eq!((b.start(), b.end()), (c.start(), c.end()));
    }

    #[test]
    fn full_blend_to_circle_is_round() {
        let c = arch();
        let r0 = measure::roundness(&c).unwrap();
        let r1 = measure::roundness(&toward_circle(&c, 1.0).unwrap()).unwrap();
        assert!(r1 > 0.999 && r1 > r0, "{r0} -> {r1}");
        // Two spans blend too (the arch's apex becomes a joint on the circle).
        let two = chain(&[
            [0.0, 0.0],
            [0.0, -50.0],
            [60.0, -90.0],
            [150.0, -90.0],
            [240.0, -90.0],
            [300.0, -50.0],
            [300.0, 0.0],
        ]);
        let r = measure::roundness(&toward_circle(&two, 1.0).unwrap()).unwrap();
        assert!(r > 0.999, "{r}");
    }

    #[test]
    fn shear_keeps_the_base_and_moves_the_top() {
        let w = chain(&[[0.0, 100.0], [20.0, 70.0], [40.0, 30.0], [60.0, 0.0]]);
        let s = shear_top(&w, 15.0);
        assert_eq!(s.start(), w.start());
        assert_eq!(s.end(), Point::new(75.0, 0.0));
        assert!(measure::slope(&s).unwrap() > measure::slope(&w).unwrap());
    }

    #[test]
    fn turning_the_back_handle_flattens_the_back() {
        let roof = chain(&[[0.0, 0.0], [100.0, -30.0], [250.0, -30.0], [300.0, 20.0]]);
        let back = Point::new(1.0, 0.0);
        let t0 = measure::back_turning(&roof, back).unwrap();
        let t1 = measure::back_turning(&turn_back_handle(&roof, 0.5, back), back).unwrap();
        assert!(t1 < t0, "{t0} -> {t1}");
    }
}
