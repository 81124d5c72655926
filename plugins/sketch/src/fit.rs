//! The global fit of the rendering's curves onto the sketch's: a
//! similarity (scale, rotation, shift) or an affine map, least squares over
//! points at equal normalised arc length on each matched pair.

use restyle_sdk::{BezierChain, Point};

use crate::matching::Matched;

/// Which map the global fit may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// Uniform scale, rotation and shift: the rendering keeps its
    /// proportions; the warp does the rest.
    Similarity,
    /// Any linear map and shift: also stretches and shears.
    Affine,
}

/// `p ↦ m·p + t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine {
    /// Row-major 2×2 matrix.
    pub m: [[f64; 2]; 2],
    /// Shift.
    pub t: Point,
}

impl Affine {
    /// The identity.
    pub const IDENTITY: Affine = Affine {
        m: [[1.0, 0.0], [0.0, 1.0]],
        t: Point { x: 0.0, y: 0.0 },
    };

    /// Map a point.
    pub fn apply(&self, p: Point) -> Point {
        Point::new(
            self.m[0][0] * p.x + self.m[0][1] * p.y + self.t.x,
            self.m[1][0] * p.x + self.m[1][1] * p.y + self.t.y,
        )
    }

    /// Map a chain: affine maps take Bézier control points to the control
    /// points of the mapped curve, exactly.
    pub fn apply_chain(&self, c: &BezierChain) -> BezierChain {
        let pts = c.points().iter().map(|p| self.apply(*p)).collect();
        BezierChain::new(pts).expect("an affine image of a valid chain is valid")
    }

    /// The inverse map, if the matrix is invertible.
    pub fn inverse(&self) -> Option<Affine> {
        let [[a, b], [c, d]] = self.m;
        let det = a * d - b * c;
        if !(det.abs() > 1e-12 && det.is_finite()) {
            return None;
        }
        let m = [[d / det, -b / det], [-c / det, a / det]];
        let t = Point::new(
            -(m[0][0] * self.t.x + m[0][1] * self.t.y),
            -(m[1][0] * self.t.x + m[1][1] * self.t.y),
        );
        Some(Affine { m, t })
    }

    /// Mean scale: the square root of the area ratio.
    pub fn scale(&self) -> f64 {
        let [[a, b], [c, d]] = self.m;
        (a * d - b * c).abs().sqrt()
    }

    /// Whether the map mirrors (a negative determinant).
    pub fn mirrored(&self) -> bool {
        let [[a, b], [c, d]] = self.m;
        a * d - b * c < 0.0
    }

    /// Rotation of the x axis, degrees (counter-clockwise on screen is
    /// negative, as y points down).
    pub fn rotation_deg(&self) -> f64 {
        self.m[1][0].atan2(self.m[0][0]).to_degrees()
    }
}

/// Points sampled on each matched pair (rendering, sketch).
pub const SAMPLES_PER_CURVE: usize = 64;

/// Point pairs (rendering, sketch) at equal normalised arc length, the
/// same number on every curve so each matched curve weighs the same
/// whatever its length.
pub fn sample_pairs(matched: &[Matched]) -> Vec<(Point, Point)> {
    let mut out = Vec::new();
    for m in matched {
        let (rs, ss) = (
            m.rendering.sample_by_arc_step(0.5),
            m.sketch.sample_by_arc_step(0.5),
        );
        for k in 0..SAMPLES_PER_CURVE {
            let u = k as f64 / (SAMPLES_PER_CURVE - 1) as f64;
            out.push((
                m.rendering.at_arc_fraction(&rs, u),
                m.sketch.at_arc_fraction(&ss, u),
            ));
        }
    }
    out
}

/// The least-squares map of the first points of `pairs` onto the second.
/// A similarity may be mirrored: a sketch facing the other way from the
/// rendering has its curves in the same semantic direction (a template's
/// roof line runs from front to rear in both), so the mirrored map is the
/// one that fits; the better of the two is taken. (An affine map mirrors
/// by itself.)
pub fn fit(pairs: &[(Point, Point)], model: Model) -> Result<Affine, String> {
    let direct = fit_direct(pairs, model)?;
    if model == Model::Affine {
        return Ok(direct);
    }
    let flip = |p: Point| Point::new(-p.x, p.y);
    let flipped: Vec<(Point, Point)> = pairs.iter().map(|(r, s)| (flip(*r), *s)).collect();
    let mut mirror = fit_direct(&flipped, model)?;
    mirror.m[0][0] = -mirror.m[0][0];
    mirror.m[1][0] = -mirror.m[1][0];
    Ok(if residual(pairs, &mirror) < residual(pairs, &direct) {
        mirror
    } else {
        direct
    })
}

fn fit_direct(pairs: &[(Point, Point)], model: Model) -> Result<Affine, String> {
    let n = pairs.len() as f64;
    if pairs.is_empty() {
        return Err("no points to fit".into());
    }
    let mean = |f: fn(&(Point, Point)) -> Point| {
        pairs.iter().map(f).fold(Point::default(), |a, p| a + p) * (1.0 / n)
    };
    let (mr, ms) = (mean(|p| p.0), mean(|p| p.1));
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    let (mut ux, mut uy, mut vx, mut vy) = (0.0, 0.0, 0.0, 0.0);
    for (r, s) in pairs {
        let (r, s) = (*r - mr, *s - ms);
        sxx += r.x * r.x;
        sxy += r.x * r.y;
        syy += r.y * r.y;
        ux += s.x * r.x;
        uy += s.x * r.y;
        vx += s.y * r.x;
        vy += s.y * r.y;
    }
    let m = match model {
        Model::Similarity => {
            let norm = sxx + syy;
            if norm.is_nan() || norm <= 1e-9 {
                return Err("the rendering's matched curves are all at one point".into());
            }
            let a = (ux + vy) / norm;
            let b = (vx - uy) / norm;
            [[a, -b], [b, a]]
        }
        Model::Affine => {
            let det = sxx * syy - sxy * sxy;
            if det.is_nan() || det <= 1e-9 * (sxx + syy).powi(2).max(1e-300) {
                return Err(
                    "the rendering's matched curves lie on one line, so an affine fit is not \
                     determined: use fit=similarity"
                        .into(),
                );
            }
            // m = [u; v] · C⁻¹ with C the rendering points' scatter.
            let inv = [[syy / det, -sxy / det], [-sxy / det, sxx / det]];
            [
                [
                    ux * inv[0][0] + uy * inv[1][0],
                    ux * inv[0][1] + uy * inv[1][1],
                ],
                [
                    vx * inv[0][0] + vy * inv[1][0],
                    vx * inv[0][1] + vy * inv[1][1],
                ],
            ]
        }
    };
    let t = Point::new(
        ms.x - (m[0][0] * mr.x + m[0][1] * mr.y),
        ms.y - (m[1][0] * mr.x + m[1][1] * mr.y),
    );
    let a = Affine { m, t };
    if a.inverse().is_none() {
        return Err("the fitted map collapses the rendering (zero scale)".into());
    }
    Ok(a)
}

/// Root-mean-square distance, in sketch pixels, between the mapped
/// rendering points and the sketch points.
pub fn residual(pairs: &[(Point, Point)], map: &Affine) -> f64 {
    if pairs.is_empty() {
        return 0.0;
    }
    let ss: f64 = pairs
        .iter()
        .map(|(r, s)| {
            let d = map.apply(*r) - *s;
            d.x * d.x + d.y * d.y
        })
        .sum();
    (ss / pairs.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud() -> Vec<Point> {
        (0..40)
            .map(|i| {
                let t = i as f64;
                Point::new(10.0 + 7.0 * t, 30.0 + 3.0 * (t * 0.7).sin() * t)
            })
            .collect()
    }

    #[test]
    fn similarity_and_affine_are_recovered_exactly() {
        let (s, th) = (1.7_f64, 0.3_f64);
        let sim = Affine {
            m: [[s * th.cos(), -s * th.sin()], [s * th.sin(), s * th.cos()]],
            t: Point::new(-12.0, 40.0),
        };
        let aff = Affine {
            m: [[1.2, 0.3], [-0.1, 0.8]],
            t: Point::new(5.0, -3.0),
        };
        for (truth, model) in [(sim, Model::Similarity), (aff, Model::Affine)] {
            let pairs: Vec<_> = cloud().into_iter().map(|p| (p, truth.apply(p))).collect();
            let got = fit(&pairs, model).unwrap();
            assert!(residual(&pairs, &got) < 1e-9, "{model:?}");
            let back = got
                .inverse()
                .unwrap()
                .apply(got.apply(Point::new(3.0, 4.0)));
            assert!(back.distance(Point::new(3.0, 4.0)) < 1e-9);
        }
        assert!(
            (fit(
                &[(Point::new(1.0, 1.0), Point::new(0.0, 0.0))],
                Model::Similarity
            ))
            .is_err()
        );
        let line: Vec<_> = (0..5)
            .map(|i| (Point::new(i as f64, 0.0), Point::new(i as f64, 1.0)))
            .collect();
        assert!(
            fit(&line, Model::Affine)
                .unwrap_err()
                .contains("similarity")
        );
    }
}
