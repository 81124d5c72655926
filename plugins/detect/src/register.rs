//! Registration: the template's points moved onto the image's edge points
//! by non-rigid Coherent Point Drift (Myronenko & Song 2010), started from
//! the anchor's similarity transform and held by anchor points.
//!
//! The issue allows CPD as the first step towards PR-GLS (Ma, Zhao, Yuille
//! 2016); PR-GLS adds local shape descriptors to the same EM loop. The
//! anchors (wheel centres) enter as correspondences of large weight, so
//! the deformation can bend the body but not slide it off its wheels.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor::lu_in_place, factor::lu_in_place_scratch};
use faer::linalg::lu::partial_pivoting::{solve::solve_in_place, solve::solve_in_place_scratch};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// CPD settings, in image (working) pixels.
#[derive(Clone, Debug)]
pub struct CpdParams {
    /// Width of the Gaussian motion kernel.
    pub beta: f64,
    /// Smoothness weight of the motion field.
    pub lambda: f64,
    /// Expected fraction of image points that are clutter.
    pub outliers: f64,
    /// Initial σ (how far template points may be from their edges).
    pub sigma0: f64,
    /// EM iterations.
    pub iterations: usize,
}

/// Unit directions of the template points and of the image points.
#[derive(Clone, Copy, Debug)]
pub struct Tangents<'a> {
    /// One per template point (zero for points without a direction).
    pub template: &'a [[f64; 2]],
    /// One per image point.
    pub image: &'a [[f64; 2]],
}

/// The motion field found: y ↦ y + Σ_j G(y, y0_j) w_j.
#[derive(Clone, Debug)]
pub struct Deformation {
    /// Normalisation: z = (p − centre) / scale.
    centre: [f64; 2],
    scale: f64,
    base: Vec<[f64; 2]>,
    w: Vec<[f64; 2]>,
    beta: f64,
    /// Final σ.
    pub sigma: f64,
}

impl Deformation {
    /// No motion.
    pub fn identity() -> Self {
        Self {
            centre: [0.0; 2],
            scale: 1.0,
            base: Vec::new(),
            w: Vec::new(),
            beta: 1.0,
            sigma: 0.0,
        }
    }

    /// Move a point (in the same coordinates as the template points).
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let z = [
            (p[0] - self.centre[0]) / self.scale,
            (p[1] - self.centre[1]) / self.scale,
        ];
        let mut out = p;
        let k = -0.5 / (self.beta * self.beta);
        for (b, w) in self.base.iter().zip(&self.w) {
            let g = gauss(k * ((z[0] - b[0]).powi(2) + (z[1] - b[1]).powi(2)));
            out[0] += g * w[0] * self.scale;
            out[1] += g * w[1] * self.scale;
        }
        out
    }
}

/// `a x = b` by LU with partial pivoting, on this thread: the detector
/// already registers its two placements on two cores, and faer's own
/// threads inside each would only oversubscribe them.
fn lu_solve(mut a: Mat<f64>, mut b: Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    let (mut perm, mut perm_inv) = (vec![0usize; n], vec![0usize; n]);
    let mut mem = MemBuffer::new(
        lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default())
            .or(solve_in_place_scratch::<usize, f64>(n, b.ncols(), Par::Seq)),
    );
    let (_, p) = lu_in_place(
        a.as_mut(),
        &mut perm,
        &mut perm_inv,
        Par::Seq,
        MemStack::new(&mut mem),
        Default::default(),
    );
    solve_in_place(
        a.as_ref(),
        a.as_ref(),
        p,
        b.as_mut(),
        Par::Seq,
        MemStack::new(&mut mem),
    );
    b
}

/// exp(e) for e ≤ 0, flushed to zero below e⁻¹⁸ (1.5·10⁻⁸): far pairs
/// change nothing, and skipping their exp is most of CPD's time (it also
/// keeps subnormal numbers, ~100× slower to compute with, out).
#[inline]
fn gauss(e: f64) -> f64 {
    if e < -18.0 { 0.0 } else { exp_neg(e) }
}

/// exp(x) for x in [−18, 0], to about one unit in the last place, inline:
/// CPD's E-step is millions of these per image, and the call into libm's
/// exp cost several times the arithmetic here (measured with a temporary
/// timer: CPD 250–310 → 70–80 ms per placement on the hatchback photo).
#[inline]
fn exp_neg(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // k = round(x / ln 2); the bias makes truncation a floor (x ≥ −18).
    let k = (x * std::f64::consts::LOG2_E + 64.5) as i64 - 64;
    let r = x - k as f64 * LN2_HI - k as f64 * LN2_LO;
    // |r| ≤ ln 2 / 2: Taylor to r¹³ leaves under 1e-16 relative error.
    let mut p = 1.0 / 6_227_020_800.0; // 1/13!
    for d in [
        479_001_600.0,
        39_916_800.0,
        3_628_800.0,
        362_880.0,
        40_320.0,
        5_040.0,
        720.0,
        120.0,
        24.0,
        6.0,
        2.0,
        1.0,
        1.0,
    ] {
        p = p * r + 1.0 / d;
    }
    p * f64::from_bits(((k + 1023) as u64) << 52)
}

/// Register template points `y0` (already placed by the anchor) to image
/// points `x`. `anchors` pins some template points to image positions.
///
/// With `tangents` (unit, per template point and per image point) a pair's
/// weight is also scaled by cos⁴ of the angle between their directions:
/// a roof line is not drawn onto a door pillar it crosses. This is the
/// part of PR-GLS's local shape descriptors that matters for curves;
/// template points with a zero tangent (the anchors) match no image point.
pub fn cpd(
    y0: &[[f64; 2]],
    x: &[[f64; 2]],
    anchors: &[(usize, [f64; 2])],
    p: &CpdParams,
    tangents: Option<Tangents<'_>>,
) -> Deformation {
    let (m, n) = (y0.len(), x.len());
    if m == 0 || n == 0 {
        return Deformation::identity();
    }
    // CPD works in normalised coordinates (centred, unit RMS radius), so
    // λσ² balances the data term whatever the image size.
    let centre = [
        y0.iter().map(|p| p[0]).sum::<f64>() / m as f64,
        y0.iter().map(|p| p[1]).sum::<f64>() / m as f64,
    ];
    let scale = (y0
        .iter()
        .map(|p| (p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2))
        .sum::<f64>()
        / m as f64)
        .sqrt()
        .max(1e-9);
    let norm = |q: &[f64; 2]| [(q[0] - centre[0]) / scale, (q[1] - centre[1]) / scale];
    let y0: Vec<[f64; 2]> = y0.iter().map(norm).collect();
    let x: Vec<[f64; 2]> = x.iter().map(norm).collect();
    let anchors: Vec<(usize, [f64; 2])> = anchors.iter().map(|(j, t)| (*j, norm(t))).collect();
    let (beta, sigma0) = (p.beta / scale, p.sigma0 / scale);
    let kb = -0.5 / (beta * beta);
    let g = Mat::<f64>::from_fn(m, m, |i, j| {
        gauss(kb * ((y0[i][0] - y0[j][0]).powi(2) + (y0[i][1] - y0[j][1]).powi(2)))
    });
    let mut w = Mat::<f64>::zeros(m, 2);
    let mut y = y0.to_vec();
    let mut sigma2 = sigma0 * sigma0;
    // Anchors weigh as much as all image points together.
    let anchor_w = n as f64 / anchors.len().max(1) as f64;
    for _ in 0..p.iterations {
        // E-step: soft correspondences with a uniform outlier term.
        let c = (2.0 * std::f64::consts::PI * sigma2) * p.outliers / (1.0 - p.outliers) * m as f64
            / n as f64;
        let ks = -0.5 / sigma2;
        let mut p1 = vec![0.0; m];
        let mut px = vec![[0.0; 2]; m];
        let mut pt1 = vec![0.0; n];
        // Only the pairs whose Gaussian is not flushed to zero are kept:
        // once σ has shrunk, a handful per image point. Skipping the zero
        // terms leaves every sum exactly as it was.
        let mut hits: Vec<(usize, f64)> = Vec::with_capacity(m);
        for (k, xn) in x.iter().enumerate() {
            let mut den = c;
            hits.clear();
            for (j, yj) in y.iter().enumerate() {
                let mut g = gauss(ks * ((xn[0] - yj[0]).powi(2) + (xn[1] - yj[1]).powi(2)));
                if g == 0.0 {
                    continue;
                }
                if let Some(t) = &tangents {
                    let (a, b) = (t.template[j], t.image[k]);
                    let c = (a[0] * b[0] + a[1] * b[1]).abs();
                    g *= (c * c) * (c * c);
                }
                den += g;
                hits.push((j, g));
            }
            for &(j, g) in &hits {
                let q = g / den;
                p1[j] += q;
                px[j][0] += q * xn[0];
                px[j][1] += q * xn[1];
                pt1[k] += q;
            }
        }
        let np: f64 = p1.iter().sum();
        for &(j, t) in &anchors {
            p1[j] += anchor_w;
            px[j][0] += anchor_w * t[0];
            px[j][1] += anchor_w * t[1];
        }
        // M-step: (d(P1) G + λσ² I) W = PX − d(P1) Y0.
        let a = Mat::<f64>::from_fn(m, m, |i, j| {
            p1[i] * g[(i, j)] + if i == j { p.lambda * sigma2 } else { 0.0 }
        });
        let rhs = Mat::<f64>::from_fn(m, 2, |i, d| px[i][d] - p1[i] * y0[i][d]);
        w = lu_solve(a, rhs);
        let mut gw = Mat::<f64>::zeros(m, 2);
        matmul(
            gw.as_mut(),
            Accum::Replace,
            g.as_ref(),
            w.as_ref(),
            1.0,
            Par::Seq,
        );
        for (j, yj) in y.iter_mut().enumerate() {
            *yj = [y0[j][0] + gw[(j, 0)], y0[j][1] + gw[(j, 1)]];
        }
        // σ² from the updated positions (image points only, no anchors).
        let mut s = 0.0;
        for (k, xn) in x.iter().enumerate() {
            s += pt1[k] * (xn[0] * xn[0] + xn[1] * xn[1]);
        }
        for j in 0..m {
            let (pj, pxj) = if let Some(&(_, t)) = anchors.iter().find(|(a, _)| *a == j) {
                (
                    p1[j] - anchor_w,
                    [px[j][0] - anchor_w * t[0], px[j][1] - anchor_w * t[1]],
                )
            } else {
                (p1[j], px[j])
            };
            s += -2.0 * (pxj[0] * y[j][0] + pxj[1] * y[j][1])
                + pj * (y[j][0] * y[j][0] + y[j][1] * y[j][1]);
        }
        // Floor: a pixel, below which edge positions carry no information.
        sigma2 = (s / (2.0 * np.max(1e-9))).max((1.0 / scale).powi(2));
    }
    Deformation {
        centre,
        scale,
        base: y0,
        w: (0..m).map(|j| [w[(j, 0)], w[(j, 1)]]).collect(),
        beta,
        sigma: sigma2.sqrt() * scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::dist;

    #[test]
    fn inline_exp_matches_libm() {
        let worst = (0..=180_000)
            .map(|i| -(i as f64) * 1e-4)
            .map(|x| ((exp_neg(x) - x.exp()) / x.exp()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-15, "relative error {worst}");
    }

    #[test]
    fn an_affine_deformed_shape_registers_back() {
        // A wavy open curve, the "template".
        let y0: Vec<[f64; 2]> = (0..60)
            .map(|i| {
                let t = i as f64 / 59.0;
                [t * 400.0, 60.0 * (t * 6.0).sin() + 30.0 * t * t]
            })
            .collect();
        // The image: the same curve, sheared, stretched and shifted, densely.
        let f = |p: [f64; 2]| {
            [
                1.08 * p[0] + 0.1 * p[1] + 12.0,
                0.05 * p[0] + 0.93 * p[1] + 9.0,
            ]
        };
        let x: Vec<[f64; 2]> = (0..600)
            .map(|i| {
                let t = i as f64 / 599.0;
                f([t * 400.0, 60.0 * (t * 6.0).sin() + 30.0 * t * t])
            })
            .collect();
        // Distance to the nearest image point: the curves must land on the
        // edges (sliding along them is what the anchors are for).
        let near = |q: [f64; 2]| x.iter().map(|&p| dist(p, q)).fold(f64::INFINITY, f64::min);
        let before: f64 = y0.iter().map(|&p| near(p)).sum::<f64>() / 60.0;
        let params = CpdParams {
            beta: 80.0,
            lambda: 2.0,
            outliers: 0.1,
            sigma0: 30.0,
            iterations: 60,
        };
        let d = cpd(&y0, &x, &[(0, f(y0[0]))], &params, None);
        let after: f64 = y0.iter().map(|&p| near(d.apply(p))).sum::<f64>() / 60.0;
        let slide: f64 = y0.iter().map(|&p| dist(d.apply(p), f(p))).sum::<f64>() / 60.0;
        assert!(before > 10.0, "{before}");
        assert!(
            after < 1.5,
            "mean distance {after} (was {before}), slide {slide}"
        );
        assert!(dist(d.apply(y0[0]), f(y0[0])) < 1.0, "the anchor holds");
    }
}
