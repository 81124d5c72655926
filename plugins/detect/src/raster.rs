//! The working raster: the input composited over white, as linear-ish
//! float RGB, scaled to the paper's normalised width (1500 px).

use image::{ImageBuffer, Rgb};
use restyle_sdk::{ColorLayout, Image, Pixels};

/// Float RGB in 0..1, row-major.
pub type Rgbf = ImageBuffer<Rgb<f32>, Vec<f32>>;

/// The paper's working width.
pub const WORK_WIDTH: u32 = 1500;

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
    let scale = img.width() as f64 / WORK_WIDTH as f64;
    let h = ((img.height() as f64 / scale).round() as u32).max(1);
    // Triangle both ways: smooth when upscaling small cut-outs (no
    // ringing halos for the edge detector), area-like when downscaling.
    let rgb = image::imageops::resize(&rgb, WORK_WIDTH, h, image::imageops::FilterType::Triangle);
    Working { rgb, scale }
}
