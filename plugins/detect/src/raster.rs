//! The working raster: the input composited over white, as linear-ish
//! float RGB, scaled to the paper's normalised width (1500 px).

use image::{ImageBuffer, Rgb};
use restyle_sdk::{ColorLayout, Image, Pixels};

/// Float RGB in 0..1, row-major.
pub type Rgbf = ImageBuffer<Rgb<f32>, Vec<f32>>;

/// The paper's working width.
pub const WORK_WIDTH: u32 = 1500;

/// Largest working height: upright products (taller than wide) are
/// normalised by their height instead, so a bottle is not a 1500 × 5000
/// raster.
pub const MAX_HEIGHT: u32 = 1500;

/// The image at working size, and the factor from working to input pixels.
pub struct Working {
    /// Pixels at working size.
    pub rgb: Rgbf,
    /// input = working × scale.
    pub scale: f64,
}

/// Composite over white (cut-outs have transparent backgrounds) and
/// convert to float RGB.
pub fn to_rgbf(img: &Image) -> Rgbf {
    let (w, h) = (img.width(), img.height());
    let max = img.max_value() as f32;
    let ch = img.layout().channels();
    let sample = |i: usize| -> f32 {
        match img.pixels() {
            Pixels::U8(v) => v[i] as f32 / max,
            Pixels::U16(v) => v[i] as f32 / max,
        }
    };
    let mut out = Rgbf::new(w, h);
    for (k, px) in out.pixels_mut().enumerate() {
        let b = k * ch;
        let (rgb, a) = match img.layout() {
            ColorLayout::Gray => ([sample(b); 3], 1.0),
            ColorLayout::GrayAlpha => ([sample(b); 3], sample(b + 1)),
            ColorLayout::Rgb => ([sample(b), sample(b + 1), sample(b + 2)], 1.0),
            ColorLayout::Rgba => ([sample(b), sample(b + 1), sample(b + 2)], sample(b + 3)),
        };
        px.0 = rgb.map(|c| c * a + (1.0 - a));
    }
    out
}

/// Scale to the working width (up or down), keeping the aspect ratio.
pub fn working(img: &Image) -> Working {
    let rgb = to_rgbf(img);
    // Width 1500 as the paper normalises (its cars are wider than tall);
    // a picture taller than wide gets height 1500 instead.
    let scale =
        (img.width() as f64 / WORK_WIDTH as f64).max(img.height() as f64 / MAX_HEIGHT as f64);
    let w = ((img.width() as f64 / scale).round() as u32).clamp(1, WORK_WIDTH);
    let h = ((img.height() as f64 / scale).round() as u32).clamp(1, MAX_HEIGHT);
    // Triangle both ways: smooth when upscaling small cut-outs (no
    // ringing halos for the edge detector), area-like when downscaling.
    let rgb = image::imageops::resize(&rgb, w, h, image::imageops::FilterType::Triangle);
    Working { rgb, scale }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn working_size_is_width_1500_but_never_enormous() {
        let wide = Image::blank(300, 200, ColorLayout::Rgb, 8);
        let w = working(&wide);
        assert_eq!((w.rgb.width(), w.rgb.height()), (1500, 1000));
        assert!((w.scale - 0.2).abs() < 1e-12);
        // A 3 × 2000 sliver would be 1500 × 1 000 000 at full width; an
        // upright product is normalised by its height.
        let tall = Image::blank(3, 2000, ColorLayout::Rgba, 16);
        let t = working(&tall);
        assert!(t.rgb.height() <= MAX_HEIGHT && t.rgb.width() >= 1);
        assert!((t.rgb.height() as f64 * t.scale - 2000.0).abs() < 1.0);
        let upright = working(&Image::blank(197, 592, ColorLayout::Rgba, 8));
        assert_eq!(upright.rgb.height(), 1500);
    }
}
