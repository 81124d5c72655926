//! Perturbed copies of an image for `--perturb`: how far the scores move
//! when the same picture is scaled, framed, lit or compressed a little
//! differently. A score that holds only on the exact pixels of the
//! evaluation set says little about the next photo.

use image::codecs::jpeg::{JpegDecoder, JpegEncoder};
use image::imageops::FilterType;
use image::{DynamicImage, GenericImageView, ImageDecoder, RgbaImage};
use restyle_sdk::{ColorLayout, Image, Pixels};

/// A variant: its pixels, and how to take its coordinates back to the
/// original's (`original = (p - pad) / scale`, per axis).
pub struct Variant {
    pub pixels: Image,
    pub scale: [f64; 2],
    pub pad: [f64; 2],
}

impl Variant {
    /// A point of the variant in the original's pixels.
    pub fn back(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (p[0] - self.pad[0]) / self.scale[0],
            (p[1] - self.pad[1]) / self.scale[1],
        ]
    }

    /// A length of the variant (a radius) in the original's pixels.
    pub fn back_length(&self, r: f64) -> f64 {
        r * 2.0 / (self.scale[0] + self.scale[1])
    }
}

/// The variants, by name, in the order they are reported.
pub const NAMES: [&str; 11] = [
    "scaled 0.9",
    "scaled 1.1",
    "padded 4 %",
    "brighter 10 %",
    "darker 10 %",
    "noise σ 3",
    "jpeg q85",
    // The re-toning of issue 14: the same picture through other tone
    // curves.
    "gamma 0.6",
    "gamma 1.6",
    "tone-mapped",
    "−1 EV",
];

/// A channel value (0..255) through a curve on 0..1.
fn through(v: u8, f: impl Fn(f64) -> f64) -> u8 {
    (f(v as f64 / 255.0).clamp(0.0, 1.0) * 255.0).round() as u8
}

/// −1 EV on linear light: the sRGB value to linear, halved, and back.
fn one_stop_down(v: f64) -> f64 {
    let lin = if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    };
    let l = 0.5 * lin;
    if l <= 0.0031308 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

fn to_sdk(img: &DynamicImage) -> Image {
    let (w, h) = img.dimensions();
    if img.color().has_alpha() {
        Image::new(
            w,
            h,
            ColorLayout::Rgba,
            Pixels::U8(img.to_rgba8().into_raw()),
        )
    } else {
        Image::new(w, h, ColorLayout::Rgb, Pixels::U8(img.to_rgb8().into_raw()))
    }
    .expect("buffers of their own size")
}

/// Every colour channel through `f` (alpha kept).
fn map_colour(img: &DynamicImage, f: impl Fn(u8, usize) -> u8) -> DynamicImage {
    let mut rgba = img.to_rgba8();
    for (k, px) in rgba.pixels_mut().enumerate() {
        for c in 0..3 {
            px.0[c] = f(px.0[c], k * 3 + c);
        }
    }
    keep_kind(img, rgba)
}

/// Back to an opaque image where the original was.
fn keep_kind(orig: &DynamicImage, rgba: RgbaImage) -> DynamicImage {
    let out = DynamicImage::ImageRgba8(rgba);
    if orig.color().has_alpha() {
        out
    } else {
        DynamicImage::ImageRgb8(out.to_rgb8())
    }
}

/// A repeatable standard normal sample for index `k` (hash, Box–Muller).
fn normal(k: usize) -> f64 {
    let hash = crate::synth::rng::splitmix;
    let u1 = ((hash(2 * k as u64) >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u2 = ((hash(2 * k as u64 + 1) >> 11) as f64) / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The variant called `name` (one of [`NAMES`]), or why there is none.
pub fn make(img: &DynamicImage, name: &str) -> Result<Variant, String> {
    let (w, h) = img.dimensions();
    let plain = |pixels: DynamicImage| Variant {
        pixels: to_sdk(&pixels),
        scale: [1.0, 1.0],
        pad: [0.0, 0.0],
    };
    match name {
        "scaled 0.9" | "scaled 1.1" => {
            let f = if name.ends_with("0.9") { 0.9 } else { 1.1 };
            let (nw, nh) = ((w as f64 * f).round() as u32, (h as f64 * f).round() as u32);
            let out = img.resize_exact(nw, nh, FilterType::Triangle);
            Ok(Variant {
                pixels: to_sdk(&out),
                scale: [nw as f64 / w as f64, nh as f64 / h as f64],
                pad: [0.0, 0.0],
            })
        }
        "padded 4 %" => {
            // A wider frame on the left and top, its pixels the edge's.
            let (px, py) = (
                (w as f64 * 0.04).round() as u32,
                (h as f64 * 0.04).round() as u32,
            );
            let src = img.to_rgba8();
            let out = RgbaImage::from_fn(w + px, h + py, |x, y| {
                *src.get_pixel(x.saturating_sub(px), y.saturating_sub(py))
            });
            Ok(Variant {
                pixels: to_sdk(&keep_kind(img, out)),
                scale: [1.0, 1.0],
                pad: [px as f64, py as f64],
            })
        }
        "brighter 10 %" => Ok(plain(map_colour(img, |v, _| {
            (v as f64 * 1.1).round().min(255.0) as u8
        }))),
        "darker 10 %" => Ok(plain(map_colour(img, |v, _| {
            (v as f64 * 0.9).round() as u8
        }))),
        "noise σ 3" => Ok(plain(map_colour(img, |v, k| {
            (v as f64 + 3.0 * normal(k)).round().clamp(0.0, 255.0) as u8
        }))),
        "jpeg q85" => {
            if img.color().has_alpha() {
                return Err("has alpha (JPEG has none)".into());
            }
            let rgb = img.to_rgb8();
            let mut bytes = Vec::new();
            JpegEncoder::new_with_quality(&mut bytes, 85)
                .encode_image(&rgb)
                .map_err(|e| e.to_string())?;
            let dec = JpegDecoder::new(std::io::Cursor::new(&bytes)).map_err(|e| e.to_string())?;
            let mut buf = vec![0u8; dec.total_bytes() as usize];
            dec.read_image(&mut buf).map_err(|e| e.to_string())?;
            Ok(plain(DynamicImage::ImageRgb8(
                image::RgbImage::from_raw(w, h, buf).ok_or("JPEG round trip changed the size")?,
            )))
        }
        "gamma 0.6" | "gamma 1.6" => {
            let g = if name.ends_with("0.6") { 0.6 } else { 1.6 };
            Ok(plain(map_colour(img, |v, _| through(v, |x| x.powf(g)))))
        }
        // Reinhard's curve, scaled so white stays white: shadows lifted,
        // highlights compressed.
        "tone-mapped" => Ok(plain(map_colour(img, |v, _| {
            through(v, |x| 2.0 * x / (1.0 + x))
        }))),
        "−1 EV" => Ok(plain(map_colour(img, |v, _| through(v, one_stop_down)))),
        other => Err(format!("no variant called {other:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn coordinates_come_back_to_the_original() {
        let img = DynamicImage::ImageRgba8(RgbaImage::from_pixel(200, 100, Rgba([9, 9, 9, 255])));
        let v = make(&img, "scaled 1.1").unwrap();
        assert_eq!((v.pixels.width(), v.pixels.height()), (220, 110));
        let b = v.back([110.0, 55.0]);
        assert!((b[0] - 100.0).abs() < 1e-9 && (b[1] - 50.0).abs() < 1e-9);
        let v = make(&img, "padded 4 %").unwrap();
        assert_eq!((v.pixels.width(), v.pixels.height()), (208, 104));
        assert_eq!(v.back([8.0, 4.0]), [0.0, 0.0]);
        assert!(make(&img, "jpeg q85").is_err(), "alpha");
    }

    #[test]
    fn retoned_variants_move_the_mid_tones_their_way() {
        let grey =
            |v: u8| DynamicImage::ImageRgb8(image::RgbImage::from_pixel(4, 4, image::Rgb([v; 3])));
        let at = |name: &str, v: u8| {
            let out = make(&grey(v), name).unwrap();
            let Pixels::U8(px) = out.pixels.pixels() else {
                unreachable!()
            };
            px[0]
        };
        for name in ["gamma 0.6", "gamma 1.6", "tone-mapped"] {
            assert_eq!((at(name, 0), at(name, 255)), (0, 255), "{name}");
        }
        assert!(at("gamma 0.6", 128) > 150 && at("gamma 1.6", 128) < 100);
        assert!(at("tone-mapped", 128) > 160);
        // One stop down: white to 50 % linear light, sRGB 188.
        assert_eq!(at("−1 EV", 255), 188);
        assert!(at("−1 EV", 128) < 100);
    }

    #[test]
    fn noise_is_repeatable_and_about_unit() {
        let v: Vec<f64> = (0..20000).map(normal).collect();
        assert_eq!(normal(7), normal(7));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / v.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }
}
