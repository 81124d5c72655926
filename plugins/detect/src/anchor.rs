//! Where a template was anchored on a picture: its wheel pair or the
//! object's silhouette box.

use crate::hough;
use crate::tuning::BELOW_GROUND;

pub(crate) enum AnchorFound {
    Wheels(hough::WheelPair),
    /// x0, y0, x1, y1.
    Box([f64; 4]),
}

impl AnchorFound {
    /// The product's yardstick: the wheelbase, or the box's width.
    pub(crate) fn length(&self) -> f64 {
        match self {
            Self::Wheels(p) => (p.right.cx - p.left.cx).hypot(p.right.cy - p.left.cy),
            Self::Box(b) => b[2] - b[0],
        }
    }

    /// Whether an edge point can belong to the product: on wheels, nothing
    /// of it lies below the line through the tyres' lowest points (a
    /// ground shadow's far edge there drew the rocker line down onto it).
    /// [`BELOW_GROUND`] of slack keeps the tyres' own bottoms.
    pub(crate) fn above_ground(&self, q: [f64; 2]) -> bool {
        match self {
            Self::Wheels(p) => {
                let (a, b) = (p.left, p.right);
                let (ya, yb) = (a.cy + a.r, b.cy + b.r);
                let dx = b.cx - a.cx;
                let t = if dx.abs() > 1e-9 {
                    (q[0] - a.cx) / dx
                } else {
                    0.0
                };
                q[1] <= ya + t * (yb - ya) + BELOW_GROUND * 0.5 * (a.r + b.r)
            }
            Self::Box(_) => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hough::{Circle, WheelPair};

    #[test]
    fn nothing_below_the_tyres_ground_line_is_the_products() {
        let wheel = |cx: f64, cy: f64| Circle {
            cx,
            cy,
            r: 40.0,
            score: 1.0,
        };
        // Tilted: the right wheel stands 20 px lower.
        let a = AnchorFound::Wheels(WheelPair {
            left: wheel(100.0, 300.0),
            right: wheel(500.0, 320.0),
            score: 1.0,
            middle: [None, None],
        });
        // Ground 340 at x 100, 350 at x 300, 360 at x 500, 370 at x 700.
        assert!(a.above_ground([300.0, 200.0]), "the body");
        assert!(a.above_ground([300.0, 355.0]), "a tyre's blurred bottom");
        assert!(!a.above_ground([300.0, 375.0]), "a shadow's far edge");
        assert!(
            a.above_ground([700.0, 375.0]),
            "the ground line rises with the tilt"
        );
        assert!(!a.above_ground([700.0, 385.0]));
        assert!(AnchorFound::Box([0.0, 0.0, 10.0, 10.0]).above_ground([5.0, 1e6]));
    }
}
