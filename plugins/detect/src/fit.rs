//! Least-squares cubic Bézier fitting (the paper's last step: quadrics
//! refitted as Béziers, which CAD tools and the warp use).
//!
//! Schneider's scheme: chord-length parameters, the two inner control
//! points by linear least squares with the ends fixed, a few Newton steps
//! that move each parameter to the nearest point of the curve, and a split
//! at the worst point while the error is above tolerance. Inner joints are
//! made G1 (handles on one line) where they nearly are, so the chain reads
//! as one smooth line; sharper joints stay corners.

use restyle_sdk::geometry::{BezierChain, CubicBezier, Point};

fn p(a: [f64; 2]) -> Point {
    Point::new(a[0], a[1])
}

/// Distance between two points.
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Chord-length parameters of a point run, 0 at the first point and 1 at
/// the last: the starting parametrisation of every curve fit here.
pub fn chord_params(pts: &[[f64; 2]]) -> Vec<f64> {
    let mut t = Vec::with_capacity(pts.len());
    let mut s = 0.0;
    t.push(0.0);
    for w in pts.windows(2) {
        s += dist(w[0], w[1]);
        t.push(s);
    }
    let total = s.max(1e-12);
    t.iter_mut().for_each(|v| *v /= total);
    t
}

fn bern(t: f64) -> [f64; 4] {
    let u = 1.0 - t;
    [u * u * u, 3.0 * t * u * u, 3.0 * t * t * u, t * t * t]
}

/// Fitting rounds: point-distance least squares first (robust from chord
/// lengths), then tangent-distance rounds, which let points slide along
/// the curve and so converge in a few rounds where alternating point
/// fits crawl.
const ROUNDS: usize = 12;
const POINT_ROUNDS: usize = 2;
/// Curve samples checked against the point run in each round.
const EXCURSION_SAMPLES: usize = 32;

/// Distance from `q` to the polyline through `pts`, and the index of the
/// nearer end of the nearest segment.
pub fn to_run(q: Point, pts: &[[f64; 2]]) -> (usize, f64) {
    if pts.len() == 1 {
        return (0, q.distance(p(pts[0])));
    }
    let mut best = (0, f64::INFINITY);
    for (i, w) in pts.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            (((q.x - a[0]) * dx + (q.y - a[1]) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = q.distance(Point::new(a[0] + t * dx, a[1] + t * dy));
        if d < best.1 {
            best = (if t < 0.5 { i } else { i + 1 }, d);
        }
    }
    best
}

fn solve4(mut m: [[f64; 5]; 4]) -> Option<[f64; 4]> {
    for c in 0..4 {
        let piv = (c..4).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))?;
        if m[piv][c].abs() < 1e-12 {
            return None;
        }
        m.swap(c, piv);
        let pivot = m[c];
        for (r, row) in m.iter_mut().enumerate() {
            if r != c {
                let f = row[c] / pivot[c];
                for (v, pv) in row.iter_mut().zip(&pivot).skip(c) {
                    *v -= f * pv;
                }
            }
        }
    }
    Some([
        m[0][4] / m[0][0],
        m[1][4] / m[1][1],
        m[2][4] / m[2][2],
        m[3][4] / m[3][3],
    ])
}

/// One cubic through the first and last point, fitted to all; returns it
/// with its largest error and where that is.
pub fn fit_one(pts: &[[f64; 2]]) -> (CubicBezier, f64, usize) {
    let (a, d) = (p(pts[0]), p(pts[pts.len() - 1]));
    let mut t = chord_params(pts);
    let mut bez = CubicBezier([a, a.lerp(d, 1.0 / 3.0), a.lerp(d, 2.0 / 3.0), d]);
    // Tangent-distance rounds can overshoot on noisy points: keep the best
    // curve seen (by its largest error after reparametrisation).
    let mut best: Option<(CubicBezier, f64, usize)> = None;
    for round in 0..ROUNDS {
        // Unknowns (p1.x, p1.y, p2.x, p2.y). Each point adds its squared
        // distance along the curve normal, plus `w` × its full squared
        // distance (all of it in the first rounds).
        let w = if round < POINT_ROUNDS { 1.0 } else { 1e-4 };
        let mut m = [[0.0f64; 5]; 4];
        let mut add = |row: [f64; 4], rhs: f64, wt: f64| {
            for i in 0..4 {
                for j in 0..4 {
                    m[i][j] += wt * row[i] * row[j];
                }
                m[i][4] += wt * row[i] * rhs;
            }
        };
        for (x, &ti) in pts.iter().zip(&t) {
            let b = bern(ti);
            let c = [
                x[0] - b[0] * a.x - b[3] * d.x,
                x[1] - b[0] * a.y - b[3] * d.y,
            ];
            add([b[1], 0.0, b[2], 0.0], c[0], w);
            add([0.0, b[1], 0.0, b[2]], c[1], w);
            if round >= POINT_ROUNDS {
                let tan = bez.derivative(ti);
                let l = tan.norm();
                if l > 1e-12 {
                    let n = [-tan.y / l, tan.x / l];
                    add(
                        [b[1] * n[0], b[1] * n[1], b[2] * n[0], b[2] * n[1]],
                        c[0] * n[0] + c[1] * n[1],
                        1.0,
                    );
                }
            }
        }
        if let Some(v) = solve4(m) {
            bez = CubicBezier([a, Point::new(v[0], v[1]), Point::new(v[2], v[3]), d]);
        }
        // Newton: move each parameter to the foot of its point (three
        // steps after the last fit, so errors are true distances).
        let steps = if round + 1 == ROUNDS { 3 } else { 1 };
        for _ in 0..steps {
            for (x, ti) in pts.iter().zip(t.iter_mut()) {
                let q = bez.eval(*ti);
                let d1 = bez.derivative(*ti);
                let d2 = bez.second_derivative(*ti);
                let diff = Point::new(q.x - x[0], q.y - x[1]);
                let num = diff.x * d1.x + diff.y * d1.y;
                let den = d1.x * d1.x + d1.y * d1.y + diff.x * d2.x + diff.y * d2.y;
                if den.abs() > 1e-12 {
                    *ti = (*ti - num / den).clamp(0.0, 1.0);
                }
            }
        }
        let (mut worst, mut at) = (0.0, pts.len() / 2);
        for (i, (x, &ti)) in pts.iter().zip(&t).enumerate() {
            let e = bez.eval(ti).distance(p(*x));
            if e > worst {
                worst = e;
                at = i;
            }
        }
        // The points can all sit near the curve while a stretch of it,
        // matched by none, swings far out (an ill-conditioned solve on a
        // short, stepped run sent a handle 17 000 px away): the curve's own
        // distance from the points counts too.
        for k in 0..=EXCURSION_SAMPLES {
            let (i, e) = to_run(bez.eval(k as f64 / EXCURSION_SAMPLES as f64), pts);
            if e > worst {
                worst = e;
                at = i;
            }
        }
        if best.is_none_or(|b| worst < b.1) {
            best = Some((bez, worst, at));
        }
    }
    best.expect("at least one round")
}

/// A chain of at most `max_segments` cubics within `tol` of the points
/// (or as close as that many segments get), G1 at inner joints.
pub fn fit_chain(pts: &[[f64; 2]], tol: f64, max_segments: usize) -> BezierChain {
    if pts.len() < 4 {
        // Too few points for a fit: the straight segment between the ends.
        let (a, d) = (p(pts[0]), p(pts[pts.len() - 1]));
        return BezierChain::new(vec![a, a.lerp(d, 1.0 / 3.0), a.lerp(d, 2.0 / 3.0), d])
            .expect("four points");
    }
    let mut parts: Vec<(usize, usize)> = vec![(0, pts.len())];
    loop {
        let fits: Vec<(CubicBezier, f64, usize)> =
            parts.iter().map(|&(a, b)| fit_one(&pts[a..b])).collect();
        let worst = fits
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.1.total_cmp(&y.1.1))
            .map(|(i, f)| (i, f.1, f.2));
        let split = match worst {
            Some((i, e, at))
                if e > tol && parts.len() < max_segments && parts[i].1 - parts[i].0 >= 8 =>
            {
                let (a, b) = parts[i];
                Some((i, (a + at).clamp(a + 3, b - 4)))
            }
            _ => None,
        };
        let Some((i, cut)) = split else {
            return join(fits.into_iter().map(|f| f.0).collect());
        };
        let (a, b) = parts[i];
        parts.splice(i..=i, [(a, cut + 1), (cut, b)]);
    }
}

fn join(segs: Vec<CubicBezier>) -> BezierChain {
    let mut pts: Vec<Point> = vec![segs[0].0[0]];
    for (k, s) in segs.iter().enumerate() {
        let mut c1 = s.0[1];
        if k > 0 {
            // G1: the incoming and outgoing handles on one line through
            // the joint, each keeping its length.
            let j = s.0[0];
            let n = pts.len();
            let c_in = pts[n - 2];
            let (vin, vout) = (
                Point::new(j.x - c_in.x, j.y - c_in.y),
                Point::new(c1.x - j.x, c1.y - j.y),
            );
            let (li, lo) = (vin.norm().max(1e-9), vout.norm().max(1e-9));
            let dir = Point::new(vin.x / li + vout.x / lo, vin.y / li + vout.y / lo);
            let ld = dir.norm();
            // Only smooth joints are made G1; a real corner (handles more
            // than ~35° apart) stays a corner.
            let cos = (vin.x * vout.x + vin.y * vout.y) / (li * lo);
            if ld > 1e-9 && cos > 0.82 {
                let u = Point::new(dir.x / ld, dir.y / ld);
                pts[n - 2] = Point::new(j.x - u.x * li, j.y - u.y * li);
                c1 = Point::new(j.x + u.x * lo, j.y + u.y * lo);
            }
        }
        pts.extend([c1, s.0[2], s.0[3]]);
    }
    BezierChain::new(pts).expect("3n + 1 points")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest distance from the chain (sampled) to the point run.
    fn excursion(chain: &BezierChain, pts: &[[f64; 2]]) -> f64 {
        let n = chain.segment_count() as f64;
        (0..=400)
            .map(|k| to_run(chain.eval(k as f64 / 400.0 * n), pts).1)
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_staircase_trace_does_not_throw_the_curve_off() {
        // A traced roof from a perturbed run of the orchard photo: runs
        // joined by short steps, one stepping back. A fit once sent a
        // control point hundreds of pixels away (900 % of the car's length).
        let pts: Vec<[f64; 2]> = vec![
            [314.13911464209605, 274.44821088305696],
            [315.8791018765992, 274.453614340923],
            [317.6195229538785, 274.4961258603138],
            [319.41187229629014, 274.58344158075926],
            [321.1988865694324, 274.1501843517433],
            [322.94543089636045, 274.31972966005037],
            [324.8342350864804, 273.9836217667464],
            [326.5817526777667, 274.2480683988855],
            [328.425312007698, 274.0016168177698],
            [330.3799082535561, 273.8273540737881],
            [332.25770922319305, 273.6900688074208],
            [334.1456729543297, 273.60170361752944],
            [336.16458417191905, 273.60858075851957],
            [338.07287921503473, 273.6326082034864],
            [340.12016039790535, 273.7611607315467],
            [342.03755372180467, 273.8953196822199],
            [344.09593978553977, 274.14194868471117],
            [343.7922890355681, 279.249792595227],
            [343.315599330682, 284.3276923398192],
            [345.07341145444656, 284.5857476234174],
            [346.8341717821879, 284.8912970778567],
            [348.6040530479598, 285.2404868693979],
            [350.65040028866565, 285.14100440367434],
            [352.4312724491751, 285.57412539564297],
            [354.18372695749866, 286.0224538785216],
            [355.64155619790836, 286.981784031067],
            [354.5316122267456, 291.6695551533272],
            [353.35358652982706, 296.3306868171593],
            [355.02959923035354, 296.8161752102736],
            [356.3986832239068, 297.78207272806077],
            [358.92135041200913, 297.1500040176934],
            [361.4464592891352, 296.51284686231537],
            [363.16456409051744, 297.01353431057487],
            [364.8844764882523, 297.48786652060784],
            [366.6033064470364, 297.9206969963671],
            [369.0190932215576, 297.07336305688915],
            [371.3252977841142, 296.0918414290829],
            [372.5304246505864, 296.6787105148068],
            [374.01526062515256, 296.6648941721299],
            [375.0536327536135, 296.97523579998034],
            [376.0298650489676, 296.58473733191585],
            [376.7755792756132, 296.6209403667889],
            [377.4584950051053, 296.54045698133444],
            [378.1395697640419, 296.33291761069376],
        ];
        let chain = fit_chain(&pts, 1.5 * 845.0 / 1500.0, 4);
        let e = excursion(&chain, &pts);
        assert!(
            e < 6.0,
            "the curve leaves the points by {e} px: {:?}",
            chain.points()
        );
    }

    #[test]
    fn a_known_cubic_is_refitted() {
        let truth = CubicBezier([
            Point::new(10.0, 200.0),
            Point::new(150.0, 20.0),
            Point::new(420.0, 40.0),
            Point::new(500.0, 180.0),
        ]);
        let pts: Vec<[f64; 2]> = (0..=200)
            .map(|i| {
                let q = truth.eval((i as f64 / 200.0).powf(1.3));
                [q.x, q.y]
            })
            .collect();
        let chain = fit_chain(&pts, 0.5, 4);
        assert_eq!(chain.segment_count(), 1, "one cubic suffices");
        let s = chain.segment(0);
        for (a, b) in [(s.0[1], truth.0[1]), (s.0[2], truth.0[2])] {
            assert!(a.distance(b) < 1.0, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn an_s_with_a_corner_needs_more_segments_within_tolerance() {
        let mut pts: Vec<[f64; 2]> = (0..100).map(|i| [i as f64, 0.0]).collect();
        pts.extend((1..100).map(|i| [99.0 + i as f64, i as f64]));
        let chain = fit_chain(&pts, 1.0, 6);
        assert!(chain.segment_count() >= 2);
        let worst = pts
            .iter()
            .map(|x| {
                (0..=400)
                    .map(|k| {
                        chain
                            .eval(k as f64 / 400.0 * chain.segment_count() as f64)
                            .distance(p(*x))
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max);
        assert!(worst < 1.5, "{worst}");
    }
}
