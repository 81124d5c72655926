//! Picture conditions applied after drawing: blur, exposure (low light),
//! tone curves (gamma, tone mapping), sensor noise. JPEG is applied when
//! the file is written (`super::write`).

use image::RgbaImage;

use super::rng::Rng;

/// One condition with its setting.
#[derive(Clone, Copy, Debug)]
pub enum Condition {
    Blur(f64),
    /// Exposure change in EV (negative: darker), then sensor noise σ.
    LowLight(f64, f64),
    Gamma(f64),
    /// Reinhard-like tone curve of strength k.
    ToneMap(f64),
    /// Gaussian noise, σ in 0..255 steps.
    Noise(f64),
    /// Written as JPEG of this quality.
    Jpeg(u8),
}

impl Condition {
    /// The group the report puts it in.
    pub fn group(&self) -> &'static str {
        match self {
            Self::Blur(_) => "blur",
            Self::LowLight(..) => "low-light",
            Self::Gamma(_) => "gamma",
            Self::ToneMap(_) => "tone-map",
            Self::Noise(_) => "noise",
            Self::Jpeg(_) => "jpeg",
        }
    }

    /// Its name with the setting.
    pub fn describe(&self) -> String {
        match self {
            Self::Blur(s) => format!("blur σ {s:.1}"),
            Self::LowLight(ev, n) => format!("low-light {ev:.1} EV noise σ {n:.0}"),
            Self::Gamma(g) => format!("gamma {g:.2}"),
            Self::ToneMap(k) => format!("tone-map k {k:.1}"),
            Self::Noise(s) => format!("noise σ {s:.0}"),
            Self::Jpeg(q) => format!("jpeg q{q}"),
        }
    }
}

/// Gaussian blur of every channel, separable, clamped at the border.
fn blur(img: &mut RgbaImage, sigma: f64) {
    let r = (3.0 * sigma).ceil() as i64;
    let k: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f64 = k.iter().sum();
    let (w, h) = (img.width() as i64, img.height() as i64);
    let src: Vec<[f64; 4]> = img.pixels().map(|p| p.0.map(f64::from)).collect();
    let pass = |src: &[[f64; 4]], horizontal: bool| -> Vec<[f64; 4]> {
        let mut out = vec![[0.0; 4]; src.len()];
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0.0; 4];
                for (j, kw) in k.iter().enumerate() {
                    let d = j as i64 - r;
                    let (sx, sy) = if horizontal {
                        ((x + d).clamp(0, w - 1), y)
                    } else {
                        (x, (y + d).clamp(0, h - 1))
                    };
                    let s = src[(sy * w + sx) as usize];
                    for c in 0..4 {
                        acc[c] += kw * s[c];
                    }
                }
                out[(y * w + x) as usize] = acc.map(|v| v / sum);
            }
        }
        out
    };
    let out = pass(&pass(&src, true), false);
    for (p, q) in img.pixels_mut().zip(out) {
        p.0 = q.map(|v| v.round().clamp(0.0, 255.0) as u8);
    }
}

fn colour(img: &mut RgbaImage, f: impl Fn(f64) -> f64) {
    let lut: Vec<u8> = (0..256)
        .map(|v| (f(v as f64 / 255.0) * 255.0).round().clamp(0.0, 255.0) as u8)
        .collect();
    for p in img.pixels_mut() {
        for c in 0..3 {
            p.0[c] = lut[p.0[c] as usize];
        }
    }
}

fn noise(img: &mut RgbaImage, sigma: f64, rng: &mut Rng) {
    for p in img.pixels_mut() {
        for c in 0..3 {
            p.0[c] = (p.0[c] as f64 + sigma * rng.normal())
                .round()
                .clamp(0.0, 255.0) as u8;
        }
    }
}

/// Apply the conditions (JPEG excepted) in the order a camera would:
/// optics, exposure and sensor, then the tone curve.
pub fn apply(img: &mut RgbaImage, conditions: &[Condition], rng: &mut Rng) {
    for c in conditions {
        if let Condition::Blur(s) = c {
            blur(img, *s);
        }
    }
    for c in conditions {
        if let Condition::LowLight(ev, n) = c {
            let f = 2f64.powf(*ev);
            colour(img, |v| v * f);
            noise(img, *n, rng);
        }
    }
    for c in conditions {
        match c {
            Condition::Gamma(g) => colour(img, |v| v.powf(*g)),
            Condition::ToneMap(k) => colour(img, |v| v * (1.0 + k) / (1.0 + v * k)),
            Condition::Noise(s) => noise(img, *s, rng),
            _ => {}
        }
    }
}
