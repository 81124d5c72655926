//! Joints: where curve ends meet, and moving them together.
//!
//! Curves of a product outline share end points (the roof line ends where
//! the rear window starts). Every tool that edits curves — the semantic
//! rules, the window, `warp joints=follow` — must keep those lines met, so
//! the joint logic lives here once: find the joints (ends within
//! [`JOINT_TOLERANCE`] of each other), tell which are smooth (G1: the two
//! handles at the joint are collinear and opposite), move a joint with every
//! curve that ends there (each end's handle moves along, so the tangent is
//! kept), and restore G1 after one side's handle was turned.

use crate::curves::Curve;
use crate::geometry::{BezierChain, Point};

/// Ends closer than this (px) form one joint.
pub const JOINT_TOLERANCE: f64 = 0.5;

/// A joint counts as smooth (G1) when its handles are within this angle
/// (degrees) of collinear.
pub const G1_TOLERANCE_DEG: f64 = 2.0;

/// Which end of a chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// The first control point.
    Start,
    /// The last control point.
    End,
}

/// One curve end at a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct End {
    /// Index of the curve in the slice the joints were found in.
    pub curve: usize,
    /// Which of its ends.
    pub side: Side,
}

impl End {
    /// Index of this end's on-curve point in the chain.
    pub fn point_index(self, chain: &BezierChain) -> usize {
        match self.side {
            Side::Start => 0,
            Side::End => chain.points().len() - 1,
        }
    }

    /// Index of the handle next to this end.
    pub fn handle_index(self, chain: &BezierChain) -> usize {
        match self.side {
            Side::Start => 1,
            Side::End => chain.points().len() - 2,
        }
    }

    /// The end point.
    pub fn point(self, chain: &BezierChain) -> Point {
        chain.points()[self.point_index(chain)]
    }

    /// Unit direction from the end point into the curve (along its handle;
    /// the next control point that differs when the handle is degenerate).
    pub fn direction(self, chain: &BezierChain) -> Option<Point> {
        let pts = chain.points();
        let p = self.point(chain);
        let order: Vec<usize> = match self.side {
            Side::Start => (1..pts.len()).collect(),
            Side::End => (0..pts.len() - 1).rev().collect(),
        };
        order.into_iter().find_map(|i| {
            let d = pts[i] - p;
            let n = d.norm();
            (n > 1e-9).then(|| d * (1.0 / n))
        })
    }
}

/// Curve ends that coincide.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The ends meeting here (two or more, each from a different curve or
    /// the two ends of one open curve).
    pub ends: Vec<End>,
}

impl Joint {
    /// Mean position of the ends.
    pub fn position(&self, chains: &[BezierChain]) -> Point {
        let sum = self
            .ends
            .iter()
            .fold(Point::default(), |a, e| a + e.point(&chains[e.curve]));
        sum * (1.0 / self.ends.len() as f64)
    }

    /// Whether the joint holds this curve.
    pub fn has_curve(&self, curve: usize) -> bool {
        self.ends.iter().any(|e| e.curve == curve)
    }

    /// Pairs of ends whose handles are collinear and opposite (G1).
    pub fn smooth_pairs(&self, chains: &[BezierChain]) -> Vec<(End, End)> {
        let mut out = Vec::new();
        for (i, a) in self.ends.iter().enumerate() {
            for b in &self.ends[i + 1..] {
                if is_g1(*a, *b, chains) {
                    out.push((*a, *b));
                }
            }
        }
        out
    }
}

/// Angle (degrees) by which two ends at a joint miss being G1: 0 when the
/// handles point in exactly opposite directions.
pub fn g1_error_deg(a: End, b: End, chains: &[BezierChain]) -> Option<f64> {
    let da = a.direction(&chains[a.curve])?;
    let db = b.direction(&chains[b.curve])?;
    let cos = -(da.x * db.x + da.y * db.y);
    Some(cos.clamp(-1.0, 1.0).acos().to_degrees())
}

/// Whether two ends meet smoothly (within [`G1_TOLERANCE_DEG`]).
pub fn is_g1(a: End, b: End, chains: &[BezierChain]) -> bool {
    g1_error_deg(a, b, chains).is_some_and(|e| e <= G1_TOLERANCE_DEG)
}

/// The joints among these chains: ends within `tolerance` of each other,
/// grouped transitively. A closed chain's own two ends are not a joint.
pub fn find_joints(chains: &[BezierChain], tolerance: f64) -> Vec<Joint> {
    let mut ends = Vec::new();
    for (i, c) in chains.iter().enumerate() {
        ends.push(End {
            curve: i,
            side: Side::Start,
        });
        if !c.is_closed() {
            ends.push(End {
                curve: i,
                side: Side::End,
            });
        }
    }
    // Union-find over ends; candidates by a sweep along x, so many curves
    // cost n log n, not n².
    let mut parent: Vec<usize> = (0..ends.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let at: Vec<Point> = ends.iter().map(|e| e.point(&chains[e.curve])).collect();
    let mut order: Vec<usize> = (0..ends.len()).collect();
    order.sort_by(|&a, &b| at[a].x.total_cmp(&at[b].x));
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if at[j].x - at[i].x > tolerance {
                break;
            }
            if at[i].distance(at[j]) <= tolerance {
                let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
                parent[ri] = rj;
            }
        }
    }
    let mut groups: Vec<(usize, Vec<End>)> = Vec::new();
    for (i, end) in ends.iter().enumerate() {
        let r = root(&mut parent, i);
        match groups.iter_mut().find(|(g, _)| *g == r) {
            Some((_, v)) => v.push(*end),
            None => groups.push((r, vec![*end])),
        }
    }
    groups
        .into_iter()
        .filter(|(_, v)| v.len() >= 2)
        .map(|(_, ends)| Joint { ends })
        .collect()
}

/// Move every end of `joint` to `to`; each end's handle moves by the same
/// amount, so each curve's tangent at the joint is kept.
pub fn move_joint(chains: &mut [BezierChain], joint: &Joint, to: Point) {
    for e in &joint.ends {
        let chain = &mut chains[e.curve];
        let (pi, hi) = (e.point_index(chain), e.handle_index(chain));
        let delta = to - chain.points()[pi];
        let pts = chain.points_mut();
        pts[pi] = to;
        pts[hi] = pts[hi] + delta;
    }
}

/// After some curves were edited, put every joint back together: where an
/// edited curve's end moved, the other ends there move by as much (with
/// their handles); where a joint was G1 in `before` and is not now, the handles
/// of the curves not in `edited` turn to line up with the edited ones (if
/// every curve there was edited, both turn to their mean direction). Handle
/// lengths are kept.
pub fn follow(before: &[BezierChain], after: &mut [BezierChain], edited: &[bool]) {
    follow_at(&find_joints(before, JOINT_TOLERANCE), before, after, edited);
}

/// [`follow`] with the joints of `before` already found (an editor that
/// tries many edits of the same curves finds them once).
pub fn follow_at(
    joints: &[Joint],
    before: &[BezierChain],
    after: &mut [BezierChain],
    edited: &[bool],
) {
    for joint in joints {
        if !joint.ends.iter().any(|e| edited[e.curve]) {
            continue;
        }
        // How far the edited ends moved; the others follow by their mean,
        // each keeping its own (sub-tolerance) offset.
        let moved: Vec<Point> = joint
            .ends
            .iter()
            .filter(|e| edited[e.curve])
            .map(|e| e.point(&after[e.curve]) - e.point(&before[e.curve]))
            .collect();
        if moved.iter().any(|d| d.norm() > 1e-12) {
            let delta =
                moved.iter().fold(Point::default(), |a, p| a + *p) * (1.0 / moved.len() as f64);
            for e in joint.ends.iter().filter(|e| !edited[e.curve]) {
                let chain = &mut after[e.curve];
                let (pi, hi) = (e.point_index(chain), e.handle_index(chain));
                let pts = chain.points_mut();
                pts[pi] = pts[pi] + delta;
                pts[hi] = pts[hi] + delta;
            }
        }
        for (a, b) in joint.smooth_pairs(before) {
            if is_g1(a, b, after) {
                continue;
            }
            let (Some(da), Some(db)) = (a.direction(&after[a.curve]), b.direction(&after[b.curve]))
            else {
                continue;
            };
            // The direction along which `a` leaves the joint.
            let along = match (edited[a.curve], edited[b.curve]) {
                (true, false) => da,
                (false, true) => db * -1.0,
                _ => {
                    let m = da - db;
                    let n = m.norm();
                    if n < 1e-12 {
                        continue;
                    }
                    m * (1.0 / n)
                }
            };
            for (e, dir) in [(a, along), (b, along * -1.0)] {
                let chain = &mut after[e.curve];
                let (pi, hi) = (e.point_index(chain), e.handle_index(chain));
                let pts = chain.points_mut();
                let len = (pts[hi] - pts[pi]).norm();
                if len > 1e-9 {
                    pts[hi] = pts[pi] + dir * len;
                }
            }
        }
    }
}

/// Where each curve is asked to go: its target, but its source when it is
/// fixed (a pinned curve ignores its target, as the warp does).
fn held_targets(curves: &[Curve]) -> Vec<BezierChain> {
    curves
        .iter()
        .map(|c| {
            if c.fixed {
                c.source.clone()
            } else {
                c.target_or_source().clone()
            }
        })
        .collect()
}

/// Give every curve that meets a moved curve (in the sources) a target
/// that follows it, as [`follow`] does for shapes: the ends there move with
/// the moved ends, smooth joints stay smooth. Pinned (`fixed`) curves are
/// left alone (see [`disagreements`]). Returns how many curves got a new
/// target. This is `warp joints=follow`, and what the window does while a
/// curve is dragged.
pub fn follow_targets(curves: &mut [Curve]) -> usize {
    let before: Vec<BezierChain> = curves.iter().map(|c| c.source.clone()).collect();
    let mut after = held_targets(curves);
    let edited: Vec<bool> = curves
        .iter()
        .zip(&after)
        .map(|(c, a)| !c.fixed && *a != c.source)
        .collect();
    if !edited.iter().any(|e| *e) {
        return 0;
    }
    follow(&before, &mut after, &edited);
    let mut n = 0;
    for ((c, a), e) in curves.iter_mut().zip(after).zip(&edited) {
        if !c.fixed && !e && a != c.source {
            c.target = Some(a);
            n += 1;
        }
    }
    n
}

/// Curve ends that meet in the sources but whose targets are further apart
/// than [`JOINT_TOLERANCE`]: `(id, id, distance)`. A fixed curve's target
/// is its source. The warp then has to tear the picture there.
pub fn disagreements(curves: &[Curve]) -> Vec<(String, String, f64)> {
    let sources: Vec<BezierChain> = curves.iter().map(|c| c.source.clone()).collect();
    let targets = held_targets(curves);
    let mut out = Vec::new();
    for j in find_joints(&sources, JOINT_TOLERANCE) {
        for (k, a) in j.ends.iter().enumerate() {
            for b in &j.ends[k + 1..] {
                let d = a
                    .point(&targets[a.curve])
                    .distance(b.point(&targets[b.curve]));
                if d > JOINT_TOLERANCE {
                    out.push((curves[a.curve].id.clone(), curves[b.curve].id.clone(), d));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(p: &[[f64; 2]]) -> BezierChain {
        BezierChain::new(p.iter().map(|&q| q.into()).collect()).unwrap()
    }

    /// A roof, a windshield meeting it smoothly and a rear window at a corner.
    fn outline() -> Vec<BezierChain> {
        vec![
            chain(&[[0.0, 100.0], [30.0, 70.0], [60.0, 40.0], [100.0, 20.0]]),
            chain(&[[100.0, 20.0], [140.0, 0.0], [260.0, 0.0], [300.0, 20.0]]),
            chain(&[[300.2, 20.1], [320.0, 40.0], [340.0, 70.0], [360.0, 100.0]]),
        ]
    }

    #[test]
    fn joints_are_found_and_classified() {
        let c = outline();
        let joints = find_joints(&c, JOINT_TOLERANCE);
        assert_eq!(joints.len(), 2, "{joints:?}");
        let smooth: Vec<usize> = joints.iter().map(|j| j.smooth_pairs(&c).len()).collect();
        // windshield→roof is G1 (both handles on the line through (100, 20)
        // with slope -1/2), roof→rear window a corner.
        assert_eq!(smooth, vec![1, 0]);
        // Ends farther apart than the tolerance are no joint.
        assert!(find_joints(&c, 0.1).len() == 1);
    }

    #[test]
    fn moving_a_joint_moves_every_end_and_keeps_tangents() {
        let mut c = outline();
        let j = find_joints(&c, JOINT_TOLERANCE).remove(0);
        let before = c.clone();
        move_joint(&mut c, &j, Point::new(110.0, 10.0));
        assert_eq!(c[0].end(), Point::new(110.0, 10.0));
        assert_eq!(c[1].start(), Point::new(110.0, 10.0));
        assert!(is_g1(j.ends[0], j.ends[1], &c));
        // The far ends do not move.
        assert_eq!(c[0].start(), before[0].start());
        assert_eq!(c[1].end(), before[1].end());
    }

    fn curve(id: &str, c: BezierChain) -> Curve {
        Curve::new(id, c)
    }

    #[test]
    fn targets_follow_a_moved_curve_and_pinned_ones_disagree() {
        let o = outline();
        let mut curves: Vec<Curve> = ["windshield", "roof", "rear"]
            .iter()
            .zip(&o)
            .map(|(id, c)| curve(id, c.clone()))
            .collect();
        // The roof raised 15 px, the others keep their targets.
        let mut t = o[1].clone();
        for p in t.points_mut() {
            p.y -= 15.0;
        }
        curves[1].target = Some(t);
        assert_eq!(disagreements(&curves).len(), 2);
        let mut pinned = curves.clone();
        pinned[2].fixed = true;
        assert_eq!(follow_targets(&mut pinned), 1);
        assert_eq!(
            pinned[0].target.as_ref().unwrap().end(),
            Point::new(100.0, 5.0)
        );
        assert!(pinned[2].target.is_none());
        let d = disagreements(&pinned);
        assert_eq!(d.len(), 1);
        assert_eq!((d[0].0.as_str(), d[0].1.as_str()), ("roof", "rear"));
        assert!((d[0].2 - 15.0).abs() < 0.5, "{d:?}");
        assert_eq!(follow_targets(&mut curves), 2);
        assert!(disagreements(&curves).is_empty());
        // Nothing moved: nothing to follow.
        let mut still: Vec<Curve> = o.iter().map(|c| curve("c", c.clone())).collect();
        assert_eq!(follow_targets(&mut still), 0);
    }

    #[test]
    fn follow_drags_neighbours_and_restores_g1() {
        let before = outline();
        let mut after = before.clone();
        // Edit the roof: lift its front end and turn its front handle.
        {
            let p = after[1].points_mut();
            p[0] = Point::new(100.0, 10.0);
            p[1] = Point::new(140.0, -20.0);
        }
        follow(&before, &mut after, &[false, true, false]);
        assert_eq!(after[0].end(), Point::new(100.0, 10.0));
        let j = find_joints(&after, JOINT_TOLERANCE);
        assert!(j.iter().any(|j| j.smooth_pairs(&after).len() == 1));
        // The windshield's handle kept its length and turned.
        let h = after[0].points()[2].distance(after[0].end());
        let h0 = before[0].points()[2].distance(before[0].end());
        assert!((h - h0).abs() < 1e-9);
        // The edited roof handle is untouched; the rear window untouched.
        assert_eq!(after[1].points()[1], Point::new(140.0, -20.0));
        assert_eq!(after[2], before[2]);
    }
}
