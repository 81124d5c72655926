//! Where a template was anchored on a picture: its wheel pair or the
//! object's silhouette box.

use crate::hough;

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
}
