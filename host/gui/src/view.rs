//! Pan and zoom: where the picture sits on screen.

use egui::{Pos2, Rect, Vec2};
use restyle_sdk::geometry::Point;

/// Zoom limits (screen px per image px).
pub const ZOOM_RANGE: [f32; 2] = [0.02, 64.0];

/// Image-to-screen transform: `screen = origin + image × zoom`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Screen position of the image's top-left corner.
    pub origin: Pos2,
    /// Screen pixels per image pixel.
    pub zoom: f32,
}

impl Default for View {
    fn default() -> Self {
        Self {
            origin: Pos2::ZERO,
            zoom: 1.0,
        }
    }
}

impl View {
    /// The whole `size` image centred in `area`, as large as fits.
    pub fn fit(area: Rect, size: Vec2) -> Self {
        let zoom = (area.width() / size.x.max(1.0))
            .min(area.height() / size.y.max(1.0))
            .clamp(ZOOM_RANGE[0], ZOOM_RANGE[1]);
        Self {
            origin: area.center() - size * zoom * 0.5,
            zoom,
        }
    }

    /// 1:1, centred on what was at the centre of `area`.
    pub fn actual_size(self, area: Rect) -> Self {
        self.zoom_around(area.center(), 1.0 / self.zoom)
    }

    /// Scale by `factor` keeping the image point under `at` fixed.
    pub fn zoom_around(self, at: Pos2, factor: f32) -> Self {
        let zoom = (self.zoom * factor).clamp(ZOOM_RANGE[0], ZOOM_RANGE[1]);
        let image = self.to_image(at);
        Self {
            origin: at - Vec2::new(image.x as f32, image.y as f32) * zoom,
            zoom,
        }
    }

    /// Moved by `delta` screen px.
    pub fn pan(self, delta: Vec2) -> Self {
        Self {
            origin: self.origin + delta,
            ..self
        }
    }

    /// Image point → screen.
    pub fn to_screen(&self, p: Point) -> Pos2 {
        self.origin + Vec2::new(p.x as f32, p.y as f32) * self.zoom
    }

    /// Screen → image point.
    pub fn to_image(&self, s: Pos2) -> Point {
        let v = (s - self.origin) / self.zoom;
        Point::new(v.x as f64, v.y as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoom_keeps_the_point_under_the_pointer_and_fit_fits() {
        let area = Rect::from_min_size(Pos2::new(0.0, 0.0), Vec2::new(800.0, 600.0));
        let v = View::fit(area, Vec2::new(1600.0, 600.0));
        assert_eq!(v.zoom, 0.5);
        assert_eq!(v.to_screen(Point::new(0.0, 0.0)).x, 0.0);
        let at = Pos2::new(300.0, 200.0);
        let before = v.to_image(at);
        let z = v.zoom_around(at, 3.0);
        let after = z.to_image(at);
        assert!((before.x - after.x).abs() < 1e-3 && (before.y - after.y).abs() < 1e-3);
        assert!((z.actual_size(area).zoom - 1.0).abs() < 1e-6);
        assert_eq!(v.zoom_around(at, 1e9).zoom, ZOOM_RANGE[1]);
    }
}
