//! Quadric pieces (paper Fig. 3): chains split into low-curvature runs,
//! each fitted by a quadratic Bézier (a parabola arc) by least squares,
//! within a fitting error (3 px when splitting, 5 px when merging).

use crate::chains::Chain;
use crate::fit::{chord_params, dist};

/// A run of chain points and the parabola arc through them.
#[derive(Clone, Debug)]
pub struct Piece {
    /// The points, in chain order.
    pub points: Vec<[f64; 2]>,
    /// Quadratic Bézier control points.
    pub ctrl: [[f64; 2]; 3],
    /// Largest distance from a point to the arc.
    pub error: f64,
}

impl Piece {
    /// Point on the arc.
    pub fn eval(&self, t: f64) -> [f64; 2] {
        quad(&self.ctrl, t)
    }

    /// Unit tangent of the arc at the parameter nearest to each point.
    pub fn tangents(&self) -> Vec<[f64; 2]> {
        let params = chord_params(&self.points);
        self.points
            .iter()
            .zip(params)
            .map(|(&x, t0)| {
                let t = newton(&self.ctrl, x, newton(&self.ctrl, x, t0));
                let d = deriv(&self.ctrl, t);
                let n = d[0].hypot(d[1]).max(1e-12);
                [d[0] / n, d[1] / n]
            })
            .collect()
    }

    /// Length of the point run.
    pub fn length(&self) -> f64 {
        self.points.windows(2).map(|w| dist(w[0], w[1])).sum()
    }
}

fn quad(c: &[[f64; 2]; 3], t: f64) -> [f64; 2] {
    let (u, v, w) = ((1.0 - t) * (1.0 - t), 2.0 * t * (1.0 - t), t * t);
    [
        u * c[0][0] + v * c[1][0] + w * c[2][0],
        u * c[0][1] + v * c[1][1] + w * c[2][1],
    ]
}

/// Least-squares parabola arc through `pts` with its ends on the first
/// and last point; the error is each point's distance to the arc.
///
/// Like [`crate::fit`]'s cubics: chord-length parameters, a point-distance
/// round, then tangent-distance rounds with Newton reparametrisation.
pub fn fit(pts: &[[f64; 2]]) -> Piece {
    let (p0, p2) = (pts[0], pts[pts.len() - 1]);
    let mut t = chord_params(pts);
    let mut ctrl = [p0, [(p0[0] + p2[0]) * 0.5, (p0[1] + p2[1]) * 0.5], p2];
    for round in 0..6 {
        let w = if round == 0 { 1.0 } else { 1e-4 };
        let mut m = [[0.0f64; 2]; 2];
        let mut v = [0.0f64; 2];
        for (x, &t) in pts.iter().zip(&t) {
            let b = 2.0 * t * (1.0 - t);
            let (u, ww) = ((1.0 - t) * (1.0 - t), t * t);
            let c = [x[0] - u * p0[0] - ww * p2[0], x[1] - u * p0[1] - ww * p2[1]];
            for k in 0..2 {
                m[k][k] += w * b * b;
                v[k] += w * b * c[k];
            }
            if round > 0 {
                let d = deriv(&ctrl, t);
                let l = d[0].hypot(d[1]);
                if l > 1e-12 {
                    let n = [-d[1] / l, d[0] / l];
                    let row = [b * n[0], b * n[1]];
                    let rhs = c[0] * n[0] + c[1] * n[1];
                    for i in 0..2 {
                        for j in 0..2 {
                            m[i][j] += row[i] * row[j];
                        }
                        v[i] += row[i] * rhs;
                    }
                }
            }
        }
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        if det.abs() > 1e-12 {
            ctrl[1] = [
                (m[1][1] * v[0] - m[0][1] * v[1]) / det,
                (m[0][0] * v[1] - m[1][0] * v[0]) / det,
            ];
        }
        let steps = if round == 5 { 3 } else { 1 };
        for _ in 0..steps {
            for (x, ti) in pts.iter().zip(t.iter_mut()) {
                *ti = newton(&ctrl, *x, *ti);
            }
        }
    }
    let error = pts
        .iter()
        .zip(&t)
        .map(|(x, &t)| dist(*x, quad(&ctrl, t)))
        .fold(0.0, f64::max);
    Piece {
        points: pts.to_vec(),
        ctrl,
        error,
    }
}

fn deriv(c: &[[f64; 2]; 3], t: f64) -> [f64; 2] {
    [
        2.0 * (1.0 - t) * (c[1][0] - c[0][0]) + 2.0 * t * (c[2][0] - c[1][0]),
        2.0 * (1.0 - t) * (c[1][1] - c[0][1]) + 2.0 * t * (c[2][1] - c[1][1]),
    ]
}

fn newton(c: &[[f64; 2]; 3], x: [f64; 2], t: f64) -> f64 {
    let q = quad(c, t);
    let d1 = deriv(c, t);
    let d2 = [
        2.0 * (c[2][0] - 2.0 * c[1][0] + c[0][0]),
        2.0 * (c[2][1] - 2.0 * c[1][1] + c[0][1]),
    ];
    let diff = [q[0] - x[0], q[1] - x[1]];
    let num = diff[0] * d1[0] + diff[1] * d1[1];
    let den = d1[0] * d1[0] + d1[1] * d1[1] + diff[0] * d2[0] + diff[1] * d2[1];
    if den.abs() > 1e-12 {
        (t - num / den).clamp(0.0, 1.0)
    } else {
        t
    }
}

/// Split a chain into pieces that each fit within `tol`, splitting at the
/// worst point; runs shorter than `min_len` points are not split further.
pub fn split(chain: &Chain, tol: f64, min_len: usize) -> Vec<Piece> {
    let mut out = Vec::new();
    let mut stack = vec![(0usize, chain.len())];
    while let Some((a, b)) = stack.pop() {
        let piece = fit(&chain[a..b]);
        if piece.error <= tol || b - a < 2 * min_len {
            out.push((a, piece));
            continue;
        }
        // Split where the chord is farthest from the run: the corner.
        let (p, q) = (chain[a], chain[b - 1]);
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let n = dx.hypot(dy).max(1e-12);
        let far = (a + min_len..b - min_len)
            .max_by(|&i, &j| {
                let di = ((chain[i][0] - p[0]) * dy - (chain[i][1] - p[1]) * dx).abs() / n;
                let dj = ((chain[j][0] - p[0]) * dy - (chain[j][1] - p[1]) * dx).abs() / n;
                di.total_cmp(&dj)
            })
            .unwrap_or((a + b) / 2);
        stack.push((far, b));
        stack.push((a, far + 1));
    }
    out.sort_by_key(|(a, _)| *a);
    out.into_iter().map(|(_, p)| p).collect()
}

/// Merge neighbouring pieces of one chain while the union still fits
/// within `tol`.
pub fn merge(pieces: Vec<Piece>, tol: f64) -> Vec<Piece> {
    let mut out: Vec<Piece> = Vec::new();
    for p in pieces {
        if let Some(last) = out.last_mut() {
            let mut pts = last.points.clone();
            pts.extend_from_slice(&p.points[1..]);
            let merged = fit(&pts);
            if merged.error <= tol {
                *last = merged;
                continue;
            }
        }
        out.push(p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sampled_parabola_is_fitted_within_a_tenth_of_a_pixel() {
        let ctrl = [[10.0, 50.0], [60.0, -20.0], [120.0, 45.0]];
        let truth = Piece {
            points: vec![],
            ctrl,
            error: 0.0,
        };
        let pts: Vec<[f64; 2]> = (0..=80).map(|i| truth.eval(i as f64 / 80.0)).collect();
        let f = fit(&pts);
        assert!(f.error < 0.1, "error {}", f.error);
        // The middle control point is recovered.
        assert!(dist(f.ctrl[1], ctrl[1]) < 0.1, "{:?}", f.ctrl[1]);
    }

    #[test]
    fn a_corner_splits_into_two_pieces() {
        let mut chain: Chain = (0..40).map(|i| [i as f64, 0.0]).collect();
        chain.extend((1..40).map(|i| [39.0, i as f64]));
        let pieces = split(&chain, 3.0, 5);
        assert_eq!(pieces.len(), 2);
        assert!(pieces.iter().all(|p| p.error <= 3.0));
        assert_eq!(merge(pieces, 5.0).len(), 2, "a right angle does not merge");
    }
}
