//! Assembly of the result: key points from the found curves, the wheels
//! and the registered template, and curve ends joined at shared key
//! points.

use std::collections::BTreeMap;

use restyle_sdk::template::Template;

use crate::detect::Detection;
use crate::fit::dist;
use crate::tuning::JOINT_SNAP;

/// Curves of the template that meet at a key point are fitted one by one,
/// so their ends land a few pixels apart. Where two or more found curves
/// end at a key point, each end within [`JOINT_SNAP`] × its curve's chord
/// of that key point (the mean of those ends) moves onto it, its handle
/// along, so the tangent is kept and the lines meet: editors keep lines
/// that meet, met (`restyle_sdk::joints`).
pub(crate) fn snap_joints(
    out: &mut Detection,
    template: &Template,
    ends: &BTreeMap<&str, Vec<[f64; 2]>>,
) {
    for curve in &mut out.curves {
        let Some(tc) = template.curves.iter().find(|t| t.label == curve.label) else {
            continue;
        };
        let chord = curve.source.start().distance(curve.source.end());
        let n = curve.source.points().len();
        for (name, pi, hi) in [(&tc.from, 0, 1), (&tc.to, n - 1, n - 2)] {
            if ends.get(name.as_str()).is_none_or(|v| v.len() < 2) {
                continue;
            }
            let Some(kp) = out.keypoints.get(name) else {
                continue;
            };
            let kp = restyle_sdk::Point::new(kp[0], kp[1]);
            let pts = curve.source.points_mut();
            let d = kp - pts[pi];
            if d.norm() <= JOINT_SNAP * chord {
                pts[pi] = kp;
                pts[hi] = pts[hi] + d;
            }
        }
    }
}

/// The frame direction (±u along the length, or −v up) in which key
/// point `p` is the extreme of template curve `c`, at a bulge rather than
/// an end: a bumper tip is the frontmost point of the front profile, a
/// roof top or an arch top the highest of its curve. Snapping to the
/// nearest found point corrects a registered key point across its curve
/// but not along it; at such a point the error is along. (Upward extremes
/// on the traced stations measured worse than snapping on the real set,
/// wiggly traced arches moving their top; on the fitted Béziers they
/// measure better on every set: docs/benchmarks.md, "Tops on the fitted
/// curves".) `pts` is the curve's [`outline`].
pub(crate) fn extreme_direction(pts: &[[f64; 2]], p: [f64; 2]) -> Option<[f64; 2]> {
    let (first, last) = (*pts.first()?, *pts.last()?);
    if pts
        .iter()
        .map(|&q| dist(q, p))
        .fold(f64::INFINITY, f64::min)
        > 0.01
    {
        return None;
    }
    [[1.0, 0.0], [-1.0, 0.0], [0.0, -1.0]]
        .into_iter()
        .find(|d: &[f64; 2]| {
            let along = |q: [f64; 2]| q[0] * d[0] + q[1] * d[1];
            let top = pts
                .iter()
                .map(|&q| along(q))
                .fold(f64::NEG_INFINITY, f64::max);
            // At the extreme, and the extreme a bulge, not an end.
            along(p) >= top - 0.005 && along(first) < top - 0.01 && along(last) < top - 0.01
        })
}

/// A template curve as points 0.002 (of the wheelbase) apart, template
/// frame.
pub(crate) fn outline(c: &restyle_sdk::template::TemplateCurve) -> Vec<[f64; 2]> {
    c.chain()
        .sample_by_arc_step(0.002)
        .iter()
        .map(|s| [s.point.x, s.point.y])
        .collect()
}

pub(crate) fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}
