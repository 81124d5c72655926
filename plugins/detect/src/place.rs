//! Placement: the template put on the picture by its anchor's frame,
//! stretched ([`crate::height`]), registered by CPD and traced curve by
//! curve; and what a placement costs when a product is told from its
//! mirror image.

use restyle_sdk::template::{Anchor, Template};

use crate::anchor::AnchorFound;
use crate::frame::Frame;
use crate::height::stretch;
use crate::register::{self, CpdParams, Deformation};
use crate::select::{self, DistanceMap, EdgePoint, PointIndex};
use crate::tuning::ARCH_TOP;

/// One placement of the template and what it found.
pub(crate) struct Fit {
    pub(crate) frame: Frame,
    pub(crate) deformation: Deformation,
    pub(crate) traced: Vec<(usize, select::Traced)>,
    pub(crate) score: f64,
    pub(crate) front_is: &'static str,
    /// Root-mean-square distance (frame units, capped at 0.05) from the
    /// template's samples to the nearest edge after the height search:
    /// how well the shape fits before the non-rigid step bends it.
    pub(crate) chamfer: f64,
}

impl Fit {
    /// What this placement costs when the two facings are weighed (lower
    /// is better): the chamfer distance, reduced by the share of the
    /// lines found on edges. See [`crate::tuning::FACING_COVERAGE`].
    pub(crate) fn facing_cost(&self) -> f64 {
        self.chamfer * (1.0 - crate::tuning::FACING_COVERAGE * self.score)
    }
}

/// Mean position of the highest edge points above and around the wheels
/// (wheel anchors only).
pub(crate) fn top_edges(index: &PointIndex, anchor: &AnchorFound) -> Option<[f64; 2]> {
    let AnchorFound::Wheels(p) = anchor else {
        return None;
    };
    let wb = p.right.cx - p.left.cx;
    let (x0, x1) = (p.left.cx - 0.5 * wb, p.right.cx + 0.5 * wb);
    let mut ys: Vec<[f64; 2]> = index
        .points
        .iter()
        .map(|e| e.pos)
        .filter(|q| q[0] > x0 && q[0] < x1 && q[1] < p.left.cy.min(p.right.cy))
        .collect();
    if ys.len() < 50 {
        return None;
    }
    ys.sort_by(|a, b| a[1].total_cmp(&b[1]));
    let top = &ys[..(ys.len() / 30).max(10)];
    let n = top.len() as f64;
    Some([
        top.iter().map(|q| q[0]).sum::<f64>() / n,
        top.iter().map(|q| q[1]).sum::<f64>() / n,
    ])
}

/// Place the template by `frame`, register it, and trace every curve.
pub(crate) fn place(
    template: &Template,
    frame: Frame,
    side: &'static str,
    anchor: &AnchorFound,
    index: &PointIndex,
    sparse: &[EdgePoint],
    distances: &DistanceMap,
) -> Fit {
    let mut frame = frame;
    let scale = frame.scale();
    let mut samples: Vec<[f64; 2]> = Vec::new();
    let mut dirs: Vec<[f64; 2]> = Vec::new();
    for c in &template.curves {
        let chain = c.chain();
        for s in chain.sample_by_arc_step(0.03) {
            let d = chain.derivative(s.param);
            samples.push([s.point.x, s.point.y]);
            dirs.push([d.x, d.y]);
        }
    }
    if let (AnchorFound::Wheels(_), Anchor::Wheels { radius, .. }) = (anchor, &template.anchor) {
        // The wheels fix position, size and tilt; products still differ
        // in height and lean above their arches (a sketch's tall cabin, a
        // low sports car). Search those two by chamfer distance before the
        // non-rigid step.
        let pivot = -ARCH_TOP * radius;
        frame = stretch(frame, pivot, &samples, distances);
    }
    let far = (0.05 * scale) as f32;
    let chamfer = (samples
        .iter()
        .map(|&p| f64::from(distances.at(frame.apply(p), far)).powi(2))
        .sum::<f64>()
        / samples.len().max(1) as f64)
        .sqrt()
        / scale;
    let mut y0: Vec<[f64; 2]> = samples.iter().map(|&p| frame.apply(p)).collect();
    let mut anchors = Vec::new();
    if let (AnchorFound::Wheels(_), Anchor::Wheels { front, rear, .. }) = (anchor, &template.anchor)
    {
        for k in [front, rear] {
            let p = template.keypoint(k).expect("checked when read");
            let q = frame.apply([p.x, p.y]);
            anchors.push((y0.len(), q));
            y0.push(q);
        }
    }
    let params = CpdParams {
        // Chosen on the evaluation set (docs/benchmarks.md): after the
        // height/lean search the shape is close, so the motion is kept
        // stiff (λ) and local (σ₀); with the tangent weighting below, a
        // line is not pulled onto a strong edge that crosses it.
        beta: 0.3 * scale,
        lambda: 20.0,
        outliers: 0.6,
        sigma0: 0.03 * scale,
        iterations: 30,
    };
    // Template tangents through the frame's linear part; anchors get none.
    let unit = |a: [f64; 2]| {
        let n = a[0].hypot(a[1]);
        if n > 1e-12 {
            [a[0] / n, a[1] / n]
        } else {
            [0.0, 0.0]
        }
    };
    let mut ty: Vec<[f64; 2]> = samples
        .iter()
        .zip(&dirs)
        .map(|(&p, &d)| unit(frame.direction(p, d)))
        .collect();
    ty.resize(y0.len(), [0.0, 0.0]);
    let xs: Vec<[f64; 2]> = sparse.iter().map(|e| e.pos).collect();
    let tx: Vec<[f64; 2]> = sparse.iter().map(|e| e.tangent).collect();
    let deformation = register::cpd(
        &y0,
        &xs,
        &anchors,
        &params,
        Some(register::Tangents {
            template: &ty,
            image: &tx,
        }),
    );
    let mut traced = Vec::new();
    let (mut total, mut covered) = (0.0, 0.0);
    for (ci, c) in template.curves.iter().enumerate() {
        let chain = c.chain();
        let poly: Vec<[f64; 2]> = chain
            .sample_by_arc_step(0.004)
            .iter()
            .map(|s| deformation.apply(frame.apply([s.point.x, s.point.y])))
            .collect();
        let band = c.constraints.search * scale;
        let t = select::trace(index, &poly, band, frame.axis(c.constraints.orientation));
        total += t.points.len() as f64;
        covered += t.points.len() as f64 * t.coverage;
        traced.push((ci, t));
    }
    Fit {
        frame,
        deformation,
        traced,
        score: if total > 0.0 { covered / total } else { 0.0 },
        front_is: side,
        chamfer,
    }
}
