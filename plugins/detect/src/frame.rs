//! The template frame: how template units (wheelbase 1, front wheel at
//! the origin, y down) map to working pixels, with the cabin's height
//! stretch and lean.

use restyle_sdk::template::Orientation;

/// Maps the template frame into working pixels: an affine map, after the
/// part of the template above `pivot` (frame y grows downwards, so above
/// is `y < pivot`) has been stretched in height by `height` and leaned by
/// `lean` ([`crate::height::stretch`]); the part above `waist` (the
/// glasshouse; at or above `pivot`) is stretched by `upper` instead, so
/// that a van's tall windows sit on a body of a car's height.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub(crate) origin: [f64; 2],
    pub(crate) u: [f64; 2],
    pub(crate) v: [f64; 2],
    pub(crate) pivot: f64,
    pub(crate) height: f64,
    pub(crate) lean: f64,
    pub(crate) waist: f64,
    pub(crate) upper: f64,
}

impl Frame {
    /// The affine frame with origin and axes, nothing stretched.
    pub(crate) fn affine(origin: [f64; 2], u: [f64; 2], v: [f64; 2]) -> Self {
        Self {
            origin,
            u,
            v,
            pivot: 0.0,
            height: 1.0,
            lean: 0.0,
            waist: f64::NEG_INFINITY,
            upper: 1.0,
        }
    }

    /// Frame point after the stretch, still in frame units.
    pub(crate) fn lifted(&self, p: [f64; 2]) -> [f64; 2] {
        let up = p[1] - self.pivot;
        if up >= 0.0 {
            p
        } else if p[1] >= self.waist {
            [p[0] + self.lean * up, self.pivot + self.height * up]
        } else {
            let waist = self.pivot + self.height * (self.waist - self.pivot);
            [
                p[0] + self.lean * up,
                waist + self.upper * (p[1] - self.waist),
            ]
        }
    }

    /// Frame point → working pixels.
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let [x, y] = self.lifted(p);
        [
            self.origin[0] + x * self.u[0] + y * self.v[0],
            self.origin[1] + x * self.u[1] + y * self.v[1],
        ]
    }

    /// A direction `d` at frame point `p` → working pixels (not unit).
    pub(crate) fn direction(&self, p: [f64; 2], d: [f64; 2]) -> [f64; 2] {
        let [dx, dy] = if p[1] >= self.pivot {
            d
        } else if p[1] >= self.waist {
            [d[0] + self.lean * d[1], self.height * d[1]]
        } else {
            [d[0] + self.lean * d[1], self.upper * d[1]]
        };
        [
            dx * self.u[0] + dy * self.v[0],
            dx * self.u[1] + dy * self.v[1],
        ]
    }

    pub(crate) fn scale(&self) -> f64 {
        (self.u[0].hypot(self.u[1]) * self.v[0].hypot(self.v[1])).sqrt()
    }

    pub(crate) fn axis(&self, o: Orientation) -> Option<[f64; 2]> {
        let unit = |a: [f64; 2]| {
            let n = a[0].hypot(a[1]).max(1e-12);
            [a[0] / n, a[1] / n]
        };
        match o {
            Orientation::Any => None,
            Orientation::Horizontal => Some(unit(self.u)),
            Orientation::Vertical => Some(unit(self.v)),
        }
    }
}
