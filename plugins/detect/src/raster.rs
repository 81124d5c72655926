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

/// Backdrops a cut-out may be composited over, the first preferred.
const BACKDROPS: [[f32; 3]; 4] = [[1.0; 3], [0.0; 3], [1.0, 0.0, 1.0], [0.0, 0.8, 0.0]];

/// What to composite a cut-out over so its outline stays an edge: white,
/// unless a tenth of the pixels along the alpha boundary are within 0.3
/// (summed over RGB) of white — a white car cut out of its photo would
/// lose its silhouette — then whichever of [`BACKDROPS`] lies farthest from
/// them. The alpha channel is the product's outline; this keeps it one.
pub fn backdrop(img: &Image) -> [f32; 3] {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let ch = img.layout().channels();
    let max = img.max_value() as f32;
    let at = |i: usize| -> f32 {
        match img.pixels() {
            Pixels::U8(v) => v[i] as f32 / max,
            Pixels::U16(v) => v[i] as f32 / max,
        }
    };
    let colour = |b: usize| {
        if ch >= 3 {
            [at(b), at(b + 1), at(b + 2)]
        } else {
            [at(b); 3]
        }
    };
    // Opaque pixels next to transparent ones, on a grid of at most ~4 M
    // visited pixels.
    let step = ((w * h) as f64 / 4e6).sqrt().ceil().max(1.0) as usize;
    let mut edge: Vec<[f32; 3]> = Vec::new();
    for y in (0..h.saturating_sub(1)).step_by(step) {
        for x in (0..w.saturating_sub(1)).step_by(step) {
            let b = (y * w + x) * ch;
            let a = at(b + ch - 1);
            let (ar, ad) = (at(b + ch + ch - 1), at(b + w * ch + ch - 1));
            if (a >= 0.5) != (ar >= 0.5) || (a >= 0.5) != (ad >= 0.5) {
                let o = if a >= 0.5 {
                    b
                } else if ar >= 0.5 {
                    b + ch
                } else {
                    b + w * ch
                };
                edge.push(colour(o));
            }
        }
    }
    if edge.is_empty() {
        return BACKDROPS[0];
    }
    let tenth = |bg: [f32; 3]| {
        let mut d: Vec<f32> = edge
            .iter()
            .map(|c| (0..3).map(|k| (c[k] - bg[k]).abs()).sum())
            .collect();
        d.sort_by(f32::total_cmp);
        d[d.len() / 10]
    };
    if tenth(BACKDROPS[0]) >= 0.3 {
        return BACKDROPS[0];
    }
    BACKDROPS
        .into_iter()
        .max_by(|a, b| tenth(*a).total_cmp(&tenth(*b)))
        .unwrap_or(BACKDROPS[0])
}

/// Composite over a backdrop ([`backdrop`]: white unless the cut-out's own
/// outline is white) and convert to float RGB.
pub fn to_rgbf(img: &Image) -> Rgbf {
    to_rgbf_shrunk(img, 1)
}

/// [`to_rgbf`] of the picture shrunk by the whole factor `k`: every
/// output pixel the mean of a `k`×`k` block (clipped at the right and
/// bottom). The float copy is made at the reduced size, so a huge input
/// never exists as floats (a 6000-px photo was copied whole first: 38 %
/// of detection's time and 170 MB; a 26 000² one, 8 GB).
pub fn to_rgbf_shrunk(img: &Image, k: u32) -> Rgbf {
    use rayon::prelude::*;
    let k = k.max(1) as usize;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let (ow, oh) = (w.div_ceil(k).max(1), h.div_ceil(k).max(1));
    let ch = img.layout().channels();
    let alpha = matches!(img.layout(), ColorLayout::GrayAlpha | ColorLayout::Rgba);
    let grey = matches!(img.layout(), ColorLayout::Gray | ColorLayout::GrayAlpha);
    // Samples as floats through a table (8 bit) or a division (16 bit).
    let lut: Vec<f32> = (0..256).map(|v| v as f32 / 255.0).collect();
    let max = img.max_value() as f32;
    let back = if alpha { backdrop(img) } else { [1.0; 3] };
    let mut data = vec![0.0f32; ow * oh * 3];
    data.par_chunks_mut(ow * 3)
        .enumerate()
        .for_each(|(oy, row)| {
            let (y0, y1) = (oy * k, ((oy + 1) * k).min(h));
            let mut acc = vec![[0.0f32; 3]; ow];
            let mut px = vec![0.0f32; w * ch];
            for y in y0..y1 {
                // One input row as floats, then composited into the blocks.
                match img.pixels() {
                    Pixels::U8(v) => {
                        for (o, &s) in px.iter_mut().zip(&v[y * w * ch..(y + 1) * w * ch]) {
                            *o = lut[s as usize];
                        }
                    }
                    Pixels::U16(v) => {
                        for (o, &s) in px.iter_mut().zip(&v[y * w * ch..(y + 1) * w * ch]) {
                            *o = s as f32 / max;
                        }
                    }
                }
                for (x, p) in px.chunks_exact(ch).enumerate() {
                    let a = if alpha { p[ch - 1] } else { 1.0 };
                    let rgb = if grey { [p[0]; 3] } else { [p[0], p[1], p[2]] };
                    let cell = &mut acc[x / k];
                    for c in 0..3 {
                        cell[c] += rgb[c] * a + back[c] * (1.0 - a);
                    }
                }
            }
            for (ox, cell) in acc.iter().enumerate() {
                let n = ((y1 - y0) * (((ox + 1) * k).min(w) - ox * k)).max(1) as f32;
                row[ox * 3..ox * 3 + 3].copy_from_slice(&cell.map(|v| v / n));
            }
        });
    Rgbf::from_raw(ow as u32, oh as u32, data).expect("buffer of its own size")
}

/// Scale to the working width (up or down), keeping the aspect ratio.
/// Downscaling by more than 2 first averages whole blocks while
/// converting ([`to_rgbf_shrunk`]), so memory and time follow the working
/// size, not the input's.
pub fn working(img: &Image) -> Working {
    // Width 1500 as the paper normalises (its cars are wider than tall);
    // a picture taller than wide gets height 1500 instead.
    let scale =
        (img.width() as f64 / WORK_WIDTH as f64).max(img.height() as f64 / MAX_HEIGHT as f64);
    let w = ((img.width() as f64 / scale).round() as u32).clamp(1, WORK_WIDTH);
    let h = ((img.height() as f64 / scale).round() as u32).clamp(1, MAX_HEIGHT);
    // Block-average by the whole part of the factor (at least the
    // working size remains), the rest by the triangle filter.
    let k = if scale >= 2.0 {
        scale.floor() as u32
    } else {
        1
    };
    let rgb = to_rgbf_shrunk(img, k);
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

    #[test]
    fn a_white_cut_out_keeps_its_outline() {
        // A white disc on transparent: over white it would vanish.
        let (w, h) = (200u32, 100u32);
        let mut px = vec![0u8; (w * h * 4) as usize];
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 4) as usize;
                let inside = (x as f64 - 100.0).hypot(y as f64 - 50.0) < 40.0;
                px[i..i + 4].copy_from_slice(&[250, 250, 250, if inside { 255 } else { 0 }]);
            }
        }
        let white = Image::new(w, h, ColorLayout::Rgba, Pixels::U8(px.clone())).unwrap();
        let back = backdrop(&white);
        assert!(back.iter().sum::<f32>() < 2.0, "not white: {back:?}");
        let rgb = to_rgbf(&white);
        let (inside, outside) = (rgb.get_pixel(100, 50).0, rgb.get_pixel(5, 5).0);
        let d: f32 = (0..3).map(|c| (inside[c] - outside[c]).abs()).sum();
        assert!(d > 1.0, "{inside:?} vs {outside:?}");
        // A dark cut-out keeps the white backdrop it always had.
        for p in px.chunks_exact_mut(4) {
            p[..3].copy_from_slice(&[30, 30, 120]);
        }
        let dark = Image::new(w, h, ColorLayout::Rgba, Pixels::U8(px)).unwrap();
        assert_eq!(backdrop(&dark), [1.0; 3]);
    }

    #[test]
    fn a_huge_picture_is_shrunk_while_converting_and_keeps_its_content() {
        // 6000 × 3000, left half black, right half white, a transparent
        // band on top (over white): block means, then the triangle rest.
        let (w, h) = (6000u32, 3000u32);
        let mut px = vec![0u8; (w * h * 4) as usize];
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 4) as usize;
                let v = if x < w / 2 { 0 } else { 255 };
                px[i..i + 3].copy_from_slice(&[v, v, v]);
                px[i + 3] = if y < 300 { 0 } else { 255 };
            }
        }
        let img = Image::new(w, h, ColorLayout::Rgba, Pixels::U8(px)).unwrap();
        let shrunk = to_rgbf_shrunk(&img, 4);
        assert_eq!((shrunk.width(), shrunk.height()), (1500, 750));
        let wk = working(&img);
        assert_eq!((wk.rgb.width(), wk.rgb.height()), (1500, 750));
        assert!((wk.scale - 4.0).abs() < 1e-12);
        let at = |x: u32, y: u32| wk.rgb.get_pixel(x, y).0[0];
        assert!(at(100, 400) < 0.01, "black stays black");
        assert!(at(1400, 400) > 0.99, "white stays white");
        assert!(at(100, 20) > 0.99, "transparent is white");
        // The edge stays where it was, within a working pixel.
        let edge = (0..1500).find(|&x| at(x, 400) > 0.5).unwrap();
        assert!((edge as i64 - 750).abs() <= 1, "{edge}");
        // Odd sizes: the last block is clipped, not dropped.
        let odd = Image::blank(10, 7, ColorLayout::Gray, 8);
        let o = to_rgbf_shrunk(&odd, 4);
        assert_eq!((o.width(), o.height()), (3, 2));
    }
}
