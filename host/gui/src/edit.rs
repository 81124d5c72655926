//! Curve editing: picking, dragging control points and whole curves,
//! adding and deleting curves and segments, pinning.
//!
//! Edits act on one [`Layer`]: the targets (where lines should go — the
//! usual case) or the sources (correcting what `detect` found). Lines that
//! meet stay met: after every edit, the sdk's joint logic
//! ([`restyle_sdk::joints::follow`], the one `semantic` and `warp
//! joints=follow` use) moves the ends of the neighbours and turns their
//! handles so G1 joints stay G1. Pinned (`fixed`) curves never follow.

use restyle_sdk::Curve;
use restyle_sdk::geometry::{BezierChain, CubicBezier, Point};
use restyle_sdk::joints;

/// Which chain of each curve an edit changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Layer {
    /// Where the lines should go.
    #[default]
    Target,
    /// Where the lines are in the picture.
    Source,
}

/// What is under the pointer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hit {
    /// Control point `point` of curve `curve`.
    Point {
        /// Curve index.
        curve: usize,
        /// Control point index in the chain.
        point: usize,
    },
    /// The curve itself, at chain parameter `u` (segment + t).
    Curve {
        /// Curve index.
        curve: usize,
        /// Chain parameter.
        u: f64,
    },
}

/// The chain of `c` in `layer` (a target falls back to the source).
pub fn chain(c: &Curve, layer: Layer) -> &BezierChain {
    match layer {
        Layer::Target => c.target_or_source(),
        Layer::Source => &c.source,
    }
}

fn chain_mut(c: &mut Curve, layer: Layer) -> &mut BezierChain {
    match layer {
        Layer::Target => {
            if c.target.is_none() {
                c.target = Some(c.source.clone());
            }
            c.target.as_mut().expect("just set")
        }
        Layer::Source => &mut c.source,
    }
}

/// The nearest control point within `radius` (anchors win over handles at
/// equal distance), else the nearest curve within `radius`.
pub fn hit_test(curves: &[Curve], layer: Layer, at: Point, radius: f64) -> Option<Hit> {
    let mut best: Option<(f64, Hit)> = None;
    for (ci, c) in curves.iter().enumerate() {
        for (pi, p) in chain(c, layer).points().iter().enumerate() {
            // Anchors are a hair closer, so they win ties with a handle.
            let d = p.distance(at) - if pi % 3 == 0 { 0.01 } else { 0.0 };
            if d <= radius && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((
                    d,
                    Hit::Point {
                        curve: ci,
                        point: pi,
                    },
                ));
            }
        }
    }
    if best.is_some() {
        return best.map(|(_, h)| h);
    }
    for (ci, c) in curves.iter().enumerate() {
        let ch = chain(c, layer);
        let n = ch.segment_count();
        let steps = 48 * n;
        for k in 0..=steps {
            let u = n as f64 * k as f64 / steps as f64;
            let d = ch.eval(u).distance(at);
            if d <= radius && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, Hit::Curve { curve: ci, u }));
            }
        }
    }
    best.map(|(_, h)| h)
}

/// The chains of every curve in `layer`, a pinned curve's being its source.
fn held(curves: &[Curve], layer: Layer) -> Vec<BezierChain> {
    curves
        .iter()
        .map(|c| match layer {
            Layer::Target if c.fixed => c.source.clone(),
            _ => chain(c, layer).clone(),
        })
        .collect()
}

/// Apply `change` to curve `index`'s chain in `layer`, then let its
/// neighbours follow (ends with handles, G1 kept); pinned curves do not.
fn edit_with_joints(
    curves: &mut [Curve],
    layer: Layer,
    index: usize,
    change: impl FnOnce(&mut BezierChain),
) {
    if index >= curves.len() {
        return;
    }
    let before = held(curves, layer);
    let mut after = before.clone();
    change(&mut after[index]);
    let mut edited = vec![false; curves.len()];
    edited[index] = true;
    joints::follow(&before, &mut after, &edited);
    for (i, (c, a)) in curves.iter_mut().zip(after).enumerate() {
        if layer == Layer::Target && c.fixed && i != index {
            continue;
        }
        if a != before[i] || i == index {
            *chain_mut(c, layer) = a;
        }
    }
}

/// Move control point `point` of curve `curve` to `to`. An anchor takes
/// its two handles along (the shape around it is kept); a joint's other
/// curves follow.
pub fn move_point(curves: &mut [Curve], layer: Layer, curve: usize, point: usize, to: Point) {
    edit_with_joints(curves, layer, curve, |ch| {
        let n = ch.points().len();
        if point >= n || !to.is_finite() {
            return;
        }
        let pts = ch.points_mut();
        let delta = to - pts[point];
        pts[point] = to;
        if point % 3 == 0 {
            if point > 0 {
                pts[point - 1] = pts[point - 1] + delta;
            }
            if point + 1 < n {
                pts[point + 1] = pts[point + 1] + delta;
            }
        }
    });
}

/// Move a whole curve by `delta`; its neighbours' ends come along.
pub fn move_curve(curves: &mut [Curve], layer: Layer, curve: usize, delta: Point) {
    if !delta.is_finite() {
        return;
    }
    edit_with_joints(curves, layer, curve, |ch| {
        for p in ch.points_mut() {
            *p = *p + delta;
        }
    });
}

/// Split segment `u.floor()` of a curve at its parameter `u.fract()` (de
/// Casteljau): the shape is unchanged, one more anchor to drag.
pub fn split_segment(curves: &mut [Curve], layer: Layer, curve: usize, u: f64) {
    let Some(c) = curves.get_mut(curve) else {
        return;
    };
    let ch = chain_mut(c, layer);
    let n = ch.segment_count();
    let seg = (u.floor().max(0.0) as usize).min(n - 1);
    let t = (u - seg as f64).clamp(0.05, 0.95);
    let [p0, p1, p2, p3] = ch.segment(seg).0;
    let (a, b, c2) = (p0.lerp(p1, t), p1.lerp(p2, t), p2.lerp(p3, t));
    let (d, e) = (a.lerp(b, t), b.lerp(c2, t));
    let m = d.lerp(e, t);
    let mut pts = ch.points().to_vec();
    let i = seg * 3;
    pts.splice(i + 1..i + 3, [a, d, m, e, c2]);
    if let Ok(new) = BezierChain::new(pts) {
        *ch = new;
    }
}

/// Remove the anchor between segments `anchor/3 - 1` and `anchor/3`,
/// merging them (a chain keeps at least one segment). Returns whether it
/// did.
pub fn delete_anchor(curves: &mut [Curve], layer: Layer, curve: usize, anchor: usize) -> bool {
    let Some(c) = curves.get_mut(curve) else {
        return false;
    };
    let ch = chain_mut(c, layer);
    let n = ch.points().len();
    if anchor % 3 != 0 || anchor == 0 || anchor + 1 >= n || ch.segment_count() < 2 {
        return false;
    }
    let mut pts = ch.points().to_vec();
    pts.drain(anchor - 1..anchor + 2);
    match BezierChain::new(pts) {
        Ok(new) => {
            *ch = new;
            true
        }
        Err(_) => false,
    }
}

/// A new straight curve from `a` to `b` (source and target alike), with
/// an id no other curve has.
pub fn add_curve(curves: &mut Vec<Curve>, label: &str, a: Point, b: Point) -> usize {
    let chain = BezierChain::new(vec![a, a.lerp(b, 1.0 / 3.0), a.lerp(b, 2.0 / 3.0), b])
        .expect("four points make a segment");
    let base = if label.is_empty() { "curve" } else { label };
    let mut k = curves.len() + 1;
    let id = loop {
        let id = format!("{base}_{k}");
        if curves.iter().all(|c| c.id != id) {
            break id;
        }
        k += 1;
    };
    let mut c = Curve::new(id, chain);
    c.label = label.to_owned();
    curves.push(c);
    curves.len() - 1
}

/// Toggle whether a curve is pinned (stays where it is in the warp).
pub fn toggle_fixed(curves: &mut [Curve], curve: usize) {
    if let Some(c) = curves.get_mut(curve) {
        c.fixed = !c.fixed;
    }
}

/// Give a curve its source as target again (nothing moves it).
pub fn reset_target(curves: &mut [Curve], curve: usize) {
    if let Some(c) = curves.get_mut(curve) {
        c.target = None;
    }
}

/// The segment of a chain at parameter `u`.
pub fn segment_at(ch: &BezierChain, u: f64) -> CubicBezier {
    ch.segment((u.floor().max(0.0) as usize).min(ch.segment_count() - 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(id: &str, a: (f64, f64), b: (f64, f64)) -> Curve {
        let (a, b) = (Point::new(a.0, a.1), Point::new(b.0, b.1));
        Curve::new(
            id,
            BezierChain::new(vec![a, a.lerp(b, 1.0 / 3.0), a.lerp(b, 2.0 / 3.0), b]).unwrap(),
        )
    }

    /// Roof from (100,50) to (300,50), windshield from (300,50) down to
    /// (400,150): they meet at (300,50), G1 not required.
    fn roof_and_glass() -> Vec<Curve> {
        vec![
            line("roof", (100.0, 50.0), (300.0, 50.0)),
            line("glass", (300.0, 50.0), (400.0, 150.0)),
        ]
    }

    #[test]
    fn dragging_a_joint_moves_every_curve_that_ends_there() {
        let mut c = roof_and_glass();
        move_point(&mut c, Layer::Target, 0, 3, Point::new(310.0, 40.0));
        let roof = c[0].target.as_ref().unwrap();
        let glass = c[1].target.as_ref().unwrap();
        assert_eq!(roof.end(), Point::new(310.0, 40.0));
        assert!(
            glass.start().distance(roof.end()) < 1e-9,
            "{:?}",
            glass.start()
        );
        // The far end of the neighbour stays.
        assert_eq!(glass.end(), Point::new(400.0, 150.0));
        // Sources are untouched by a target edit.
        assert_eq!(c[0].source.end(), Point::new(300.0, 50.0));
    }

    #[test]
    fn moving_a_whole_curve_drags_its_neighbours_ends_but_not_pinned_ones() {
        let mut c = roof_and_glass();
        c.push(line("pillar", (100.0, 50.0), (80.0, 150.0)));
        c[2].fixed = true;
        move_curve(&mut c, Layer::Target, 0, Point::new(0.0, -15.0));
        assert_eq!(
            c[1].target.as_ref().unwrap().start(),
            Point::new(300.0, 35.0)
        );
        assert!(c[2].target.is_none(), "a pinned curve does not follow");
    }

    #[test]
    fn a_smooth_joint_stays_smooth_when_one_side_is_bent() {
        // Two collinear segments in a row: G1 at (200, 50).
        let mut c = vec![
            line("a", (100.0, 50.0), (200.0, 50.0)),
            line("b", (200.0, 50.0), (300.0, 50.0)),
        ];
        // Bend a's last handle upward.
        move_point(&mut c, Layer::Target, 0, 2, Point::new(170.0, 40.0));
        let chains: Vec<BezierChain> = c.iter().map(|c| c.target_or_source().clone()).collect();
        let joint = &joints::find_joints(&chains, 0.5)[0];
        let (ea, eb) = joint.smooth_pairs(&chains)[0];
        assert!(joints::g1_error_deg(ea, eb, &chains).unwrap() < 0.5);
    }

    #[test]
    fn an_anchor_drags_its_handles_and_splitting_keeps_the_shape() {
        let mut c = vec![line("a", (0.0, 0.0), (300.0, 0.0))];
        split_segment(&mut c, Layer::Target, 0, 0.5);
        let t = c[0].target.clone().unwrap();
        assert_eq!(t.segment_count(), 2);
        for k in 0..=10 {
            let u = k as f64 / 10.0;
            let p = t.eval(u * 2.0);
            assert!(p.y.abs() < 1e-9 && (p.x - 300.0 * u).abs() < 1e-6, "{p:?}");
        }
        move_point(&mut c, Layer::Target, 0, 3, Point::new(150.0, 20.0));
        let t = c[0].target.clone().unwrap();
        assert_eq!(t.points()[2].y, 20.0);
        assert_eq!(t.points()[4].y, 20.0);
        assert!(delete_anchor(&mut c, Layer::Target, 0, 3));
        assert_eq!(c[0].target.as_ref().unwrap().segment_count(), 1);
        assert!(
            !delete_anchor(&mut c, Layer::Target, 0, 3),
            "one segment stays"
        );
    }

    #[test]
    fn picking_prefers_points_then_curves_and_new_ids_are_unique() {
        let mut c = roof_and_glass();
        assert_eq!(
            hit_test(&c, Layer::Target, Point::new(301.0, 51.0), 5.0),
            Some(Hit::Point { curve: 0, point: 3 })
        );
        match hit_test(&c, Layer::Target, Point::new(200.0, 52.0), 5.0) {
            Some(Hit::Curve { curve: 0, u }) => assert!((u - 0.5).abs() < 0.03, "{u}"),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            hit_test(&c, Layer::Target, Point::new(0.0, 300.0), 5.0),
            None
        );
        let a = add_curve(&mut c, "roof", Point::new(0.0, 0.0), Point::new(9.0, 9.0));
        let b = add_curve(&mut c, "roof", Point::new(0.0, 0.0), Point::new(9.0, 9.0));
        assert_ne!(c[a].id, c[b].id);
        toggle_fixed(&mut c, a);
        assert!(c[a].fixed);
    }

    #[test]
    fn editing_sources_leaves_targets_alone() {
        let mut c = roof_and_glass();
        c[0].target = Some(c[0].source.clone());
        move_curve(&mut c, Layer::Source, 0, Point::new(0.0, 5.0));
        assert_eq!(c[0].source.start(), Point::new(100.0, 55.0));
        assert_eq!(c[1].source.start(), Point::new(300.0, 55.0));
        assert_eq!(
            c[0].target.as_ref().unwrap().start(),
            Point::new(100.0, 50.0)
        );
    }
}
