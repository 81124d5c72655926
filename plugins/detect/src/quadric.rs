//! Quadric pieces (paper Fig. 3): chains split into low-curvature runs,
//! each fitted by a quadratic Bézier (a parabola arc) by least squares,
//! within a fitting error (3 px when splitting, 5 px when merging). Merging
//! joins neighbours along a chain ([`merge`]), then pieces of different
//! chains that continue each other across a small gap ([`link`]).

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

/// An end of a piece: where it is and the way it leaves the piece.
#[derive(Clone, Copy)]
struct End {
    piece: usize,
    /// The piece's last point (or its first).
    last: bool,
    at: [f64; 2],
    out: [f64; 2],
}

fn unit(a: [f64; 2]) -> [f64; 2] {
    let n = a[0].hypot(a[1]).max(1e-12);
    [a[0] / n, a[1] / n]
}

/// Joins pieces of *different* chains that continue each other: ends at
/// most `gap` apart, leaving their pieces in opposite directions within
/// `max_turn` (radians) and along the gap, and one parabola arc through
/// both within `tol`. [`merge`] only joins neighbours along one chain;
/// where texture touches a long edge (foliage above a roof), the edge is
/// cut into chains at every junction, and only this puts it back together.
/// Greedy, nearest ends first; repeated until nothing joins.
pub fn link(mut pieces: Vec<Piece>, tol: f64, gap: f64, max_turn: f64) -> Vec<Piece> {
    let cos = max_turn.cos();
    loop {
        let ends: Vec<End> = pieces
            .iter()
            .enumerate()
            .filter(|(_, p)| p.points.len() >= 2)
            .flat_map(|(i, p)| {
                [
                    End {
                        piece: i,
                        last: false,
                        at: p.points[0],
                        out: unit([p.ctrl[0][0] - p.ctrl[1][0], p.ctrl[0][1] - p.ctrl[1][1]]),
                    },
                    End {
                        piece: i,
                        last: true,
                        at: p.points[p.points.len() - 1],
                        out: unit([p.ctrl[2][0] - p.ctrl[1][0], p.ctrl[2][1] - p.ctrl[1][1]]),
                    },
                ]
            })
            .collect();
        // Ends bucketed on a `gap` grid: neighbours are in the 3×3 cells.
        let cell = |p: [f64; 2]| ((p[0] / gap).floor() as i64, (p[1] / gap).floor() as i64);
        let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> =
            std::collections::HashMap::new();
        for (k, e) in ends.iter().enumerate() {
            grid.entry(cell(e.at)).or_default().push(k);
        }
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (k, a) in ends.iter().enumerate() {
            let (cx, cy) = cell(a.at);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for &l in grid.get(&(cx + dx, cy + dy)).into_iter().flatten() {
                        let b = &ends[l];
                        if l <= k || b.piece == a.piece {
                            continue;
                        }
                        let d = dist(a.at, b.at);
                        if d > gap || a.out[0] * b.out[0] + a.out[1] * b.out[1] > -cos {
                            continue;
                        }
                        // Across a real gap, the gap itself runs along the edge.
                        if d > 1.5 {
                            let g = [(b.at[0] - a.at[0]) / d, (b.at[1] - a.at[1]) / d];
                            if g[0] * a.out[0] + g[1] * a.out[1] < cos {
                                continue;
                            }
                        }
                        pairs.push((d, k, l));
                    }
                }
            }
        }
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut used = vec![false; pieces.len()];
        let mut joined = 0;
        for (_, k, l) in pairs {
            let (a, b) = (ends[k], ends[l]);
            if used[a.piece] || used[b.piece] {
                continue;
            }
            // a's piece ending at the joint, then b's starting there.
            let mut pts = pieces[a.piece].points.clone();
            if !a.last {
                pts.reverse();
            }
            let mut tail = pieces[b.piece].points.clone();
            if b.last {
                tail.reverse();
            }
            pts.extend(tail);
            let merged = fit(&pts);
            if merged.error <= tol {
                used[a.piece] = true;
                used[b.piece] = true;
                pieces[a.piece] = merged;
                pieces[b.piece].points.clear();
                joined += 1;
            }
        }
        pieces.retain(|p| !p.points.is_empty());
        if joined == 0 {
            return pieces;
        }
    }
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

    fn piece(pts: Vec<[f64; 2]>) -> Piece {
        fit(&pts)
    }

    #[test]
    fn pieces_of_one_edge_cut_by_junctions_are_linked() {
        // One gentle arc cut into three runs (2–3 px gaps, the middle run
        // reversed, as chains come out), and a crossing stroke nearby.
        let arc = |x: f64| [x, 100.0 + 0.002 * (x - 150.0) * (x - 150.0)];
        let a = piece((0..=90).map(|i| arc(i as f64)).collect());
        let b = piece((93..=180).rev().map(|i| arc(i as f64)).collect());
        let c = piece((183..=300).map(|i| arc(i as f64)).collect());
        let cross = piece((0..=40).map(|i| [92.0, 60.0 + i as f64 * 2.0]).collect());
        let out = link(vec![a, cross, b, c], 5.0, 6.0, 0.5);
        assert_eq!(out.len(), 2, "the arc in one piece, the stroke apart");
        let long = out
            .iter()
            .max_by(|x, y| x.length().total_cmp(&y.length()))
            .unwrap();
        assert!(
            long.length() > 290.0 && long.error < 1.0,
            "{}",
            long.length()
        );
    }

    #[test]
    fn a_corner_or_a_wide_gap_is_not_linked() {
        let a = piece((0..=60).map(|i| [i as f64, 0.0]).collect());
        let down = piece((0..=60).map(|i| [62.0, 2.0 + i as f64]).collect());
        let far = piece((75..=140).map(|i| [i as f64, 0.0]).collect());
        assert_eq!(
            link(vec![a.clone(), down], 5.0, 6.0, 0.5).len(),
            2,
            "corner"
        );
        assert_eq!(link(vec![a, far], 5.0, 6.0, 0.5).len(), 2, "15 px gap");
    }
}
