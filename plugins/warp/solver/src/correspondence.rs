//! Which source point each target-curve point comes from (paper §3.1).
//!
//! The paper pairs points by their distance from the curve's first point,
//! normalised by the distance between the endpoints (eq. 1). That divides by
//! zero on a closed curve and is ambiguous on a curve that doubles back
//! (distance from the start is not monotonic). Restyle pairs points by
//! normalised arc length instead: the same on a straight curve, defined for
//! closed and doubling-back curves, and evaluated exactly on the source
//! Bézier rather than snapped to its nearest sample. [`paper_pairs`] keeps
//! eq. 1 for the reference mode.

use restyle_sdk::geometry::{ArcSample, BezierChain, Point};

/// A target point and the source point that must land on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    /// Where the point is in the warped image.
    pub target: Point,
    /// Where it comes from in the source image.
    pub source: Point,
}

/// Point at normalised arc length `u` in `[0, 1]` of a chain, given its
/// arc samples.
pub(crate) fn at_fraction(chain: &BezierChain, samples: &[ArcSample], u: f64) -> Point {
    chain.at_arc_fraction(samples, u)
}

/// Pairs by normalised arc length, target sampled every `step` px or finer.
pub fn arc_pairs(source: &BezierChain, target: &BezierChain, step: f64) -> Vec<Pair> {
    let tgt = target.sample_by_arc_step(step);
    // The source is sampled finely so the arc-length lookup is exact to
    // far below a pixel, then evaluated on the curve itself.
    let src = source.sample_by_arc_step(step.min(0.5));
    let total = tgt.last().map_or(0.0, |s| s.arc);
    tgt.iter()
        .map(|t| Pair {
            target: t.point,
            source: at_fraction(source, &src, if total > 0.0 { t.arc / total } else { 0.0 }),
        })
        .collect()
}

/// The paper's eq. 1: each target sample `Q_j` takes the source sample
/// `P_i` whose normalised distance from the start is closest to `Q_j`'s.
/// A closed curve (Begin = End) falls back to normalised arc length, since
/// eq. 1 is undefined there.
pub fn paper_pairs(source: &BezierChain, target: &BezierChain, step: f64) -> Vec<Pair> {
    let q = target.sample_by_arc_step(step);
    let p = source.sample_by_arc_step(step);
    let ratio = |pts: &[ArcSample], chain: &BezierChain| -> Option<Vec<f64>> {
        let d = chain.start().distance(chain.end());
        if d < 1e-6 {
            return None;
        }
        Some(
            pts.iter()
                .map(|s| s.point.distance(chain.start()) / d)
                .collect(),
        )
    };
    let (Some(rq), Some(rp)) = (ratio(&q, target), ratio(&p, source)) else {
        return arc_pairs(source, target, step);
    };
    q.iter()
        .zip(&rq)
        .map(|(qj, &r)| {
            let i = (0..p.len())
                .min_by(|&a, &b| (rp[a] - r).abs().total_cmp(&(rp[b] - r).abs()))
                .expect("a chain has at least one sample");
            Pair {
                target: qj.point,
                source: p[i].point,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(pts: &[(f64, f64)]) -> BezierChain {
        BezierChain::new(pts.iter().map(|&(x, y)| Point::new(x, y)).collect()).unwrap()
    }

    #[test]
    fn open_curve_translation_pairs_shifted_points() {
        let s = chain(&[(0.0, 0.0), (30.0, 10.0), (60.0, 10.0), (90.0, 0.0)]);
        let mut t = s.clone();
        t.points_mut().iter_mut().for_each(|p| p.y += 20.0);
        for pair in arc_pairs(&s, &t, 1.0) {
            assert!((pair.target.y - pair.source.y - 20.0).abs() < 1e-6);
            assert!((pair.target.x - pair.source.x).abs() < 1e-6);
        }
    }

    #[test]
    fn closed_curve_is_defined_where_eq1_divides_by_zero() {
        let k = 0.552_284_75 * 50.0;
        let circle = |r: f64| {
            let s = r / 50.0;
            chain(&[
                (50.0 * s, 0.0),
                (50.0 * s, k * s),
                (k * s, 50.0 * s),
                (0.0, 50.0 * s),
                (-k * s, 50.0 * s),
                (-50.0 * s, k * s),
                (-50.0 * s, 0.0),
                (-50.0 * s, -k * s),
                (-k * s, -50.0 * s),
                (0.0, -50.0 * s),
                (k * s, -50.0 * s),
                (50.0 * s, -k * s),
                (50.0 * s, 0.0),
            ])
        };
        let (s, t) = (circle(50.0), circle(60.0));
        let pairs = arc_pairs(&s, &t, 1.0);
        for p in &pairs {
            assert!(p.source.is_finite());
            // Same angle on both circles.
            let cross = p.source.x * p.target.y - p.source.y * p.target.x;
            assert!(cross.abs() < 0.5 * 60.0, "angles differ: {p:?}");
            assert!((p.source.norm() - 50.0).abs() < 0.05);
        }
        assert_eq!(paper_pairs(&s, &t, 1.0).len(), pairs.len());
    }

    #[test]
    fn curve_that_doubles_back_keeps_order() {
        // A hairpin whose return arm gets shorter. Distance from the start
        // is not monotonic along it, so eq. 1 sends return-arm target points
        // to outgoing-arm source points (a jump); arc length never jumps.
        let s = chain(&[(0.0, 0.0), (140.0, 0.0), (140.0, 20.0), (10.0, 20.0)]);
        let t = chain(&[(0.0, 0.0), (140.0, 0.0), (140.0, 20.0), (60.0, 20.0)]);
        let max_jump = |pairs: &[Pair]| {
            pairs
                .windows(2)
                .map(|w| w[0].source.distance(w[1].source))
                .fold(0.0, f64::max)
        };
        let arc = max_jump(&arc_pairs(&s, &t, 1.0));
        assert!(arc < 3.0, "arc-length pairing moves smoothly: {arc}");
        let paper = max_jump(&paper_pairs(&s, &t, 1.0));
        assert!(paper > 10.0, "eq. 1 jumps between the arms: {paper}");
    }

    #[test]
    fn reversed_curve_pairs_start_with_start() {
        let s = chain(&[(90.0, 0.0), (60.0, 10.0), (30.0, 10.0), (0.0, 0.0)]);
        let t = chain(&[(95.0, 5.0), (60.0, 30.0), (30.0, 30.0), (-5.0, 5.0)]);
        let pairs = arc_pairs(&s, &t, 1.0);
        assert_eq!(pairs[0].source, Point::new(90.0, 0.0));
        assert!(pairs.last().unwrap().source.distance(Point::new(0.0, 0.0)) < 1e-9);
    }
}
