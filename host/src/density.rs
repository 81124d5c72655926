//! Pixel density (dots per inch): read from the places each format keeps
//! it, written back where the output format holds it.
//!
//! `image` 0.25 neither reads nor writes it, so this module finds it
//! itself: a PNG's `pHYs` chunk, a JPEG's JFIF header, a TIFF's first
//! directory, and the EXIF block of any format as a fallback. Each reader
//! is bounded and gives up quietly on damage: a density is worth keeping,
//! never worth refusing a picture over.

use std::io::{Read, Seek, SeekFrom};

/// Pixels per inch, across and down.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Density {
    /// Across.
    pub x: f64,
    /// Down.
    pub y: f64,
}

const METRES_PER_INCH: f64 = 0.0254;
const CM_PER_INCH: f64 = 2.54;

impl Density {
    /// A density from a count per unit, if it is one (finite, positive).
    fn per_unit(x: f64, y: f64, unit_inches: f64) -> Option<Self> {
        let d = Self {
            x: x * unit_inches,
            y: y * unit_inches,
        };
        (d.x.is_finite() && d.y.is_finite() && d.x > 0.0 && d.y > 0.0).then_some(d)
    }

    /// How a note names it: "300 dpi", or "300×150 dpi".
    pub fn describe(&self) -> String {
        if (self.x - self.y).abs() < 0.5 {
            format!("{:.0} dpi", self.x)
        } else {
            format!("{:.0}×{:.0} dpi", self.x, self.y)
        }
    }
}

/// A PNG `pHYs` chunk's data: pixels per metre across and down, then the
/// unit (1 = metre; 0 = an aspect ratio only, which is not a density).
pub fn from_png_phys(data: &[u8]) -> Option<Density> {
    if data.len() != 9 || data[8] != 1 {
        return None;
    }
    let x = u32::from_be_bytes(data[0..4].try_into().ok()?);
    let y = u32::from_be_bytes(data[4..8].try_into().ok()?);
    // Whole pixels per metre are 0.0254 dpi apart: a value that close to
    // a whole dpi was one (72 dpi is stored as 2835, read as 72.009).
    let snap = |v: f64| {
        let whole = v.round();
        if (v - whole).abs() <= 0.0128 {
            whole
        } else {
            v
        }
    };
    let d = Density::per_unit(x as f64, y as f64, METRES_PER_INCH)?;
    Some(Density {
        x: snap(d.x),
        y: snap(d.y),
    })
}

/// The `pHYs` chunk for a density, ready to put after `IHDR`.
pub fn png_phys_chunk(d: Density) -> Vec<u8> {
    let per_metre = |v: f64| (v / METRES_PER_INCH).round().clamp(1.0, u32::MAX as f64) as u32;
    let mut data = per_metre(d.x).to_be_bytes().to_vec();
    data.extend_from_slice(&per_metre(d.y).to_be_bytes());
    data.push(1);
    let mut crc = flate2::Crc::new();
    crc.update(b"pHYs");
    crc.update(&data);
    let mut chunk = 9u32.to_be_bytes().to_vec();
    chunk.extend_from_slice(b"pHYs");
    chunk.extend_from_slice(&data);
    chunk.extend_from_slice(&crc.sum().to_be_bytes());
    chunk
}

/// An encoded PNG with a `pHYs` chunk put right after its `IHDR` (which
/// the format puts first: 8 bytes of signature, then 25 of chunk).
pub fn png_with_density(png: Vec<u8>, d: Density) -> Vec<u8> {
    const AFTER_IHDR: usize = 8 + 25;
    if png.len() < AFTER_IHDR || &png[12..16] != b"IHDR" {
        return png;
    }
    let mut out = Vec::with_capacity(png.len() + 21);
    out.extend_from_slice(&png[..AFTER_IHDR]);
    out.extend(png_phys_chunk(d));
    out.extend_from_slice(&png[AFTER_IHDR..]);
    out
}

/// A JPEG's JFIF density, from the segments before its first scan.
/// Units 1 (per inch) and 2 (per cm) are densities; 0 is an aspect ratio.
pub fn from_jpeg(head: &[u8]) -> Option<Density> {
    if !head.starts_with(&[0xFF, 0xD8]) {
        return None;
    }
    let mut at = 2;
    while at + 4 <= head.len() && head[at] == 0xFF {
        let marker = head[at + 1];
        if marker == 0xDA {
            return None; // the scan: no JFIF header before it
        }
        let len = u16::from_be_bytes([head[at + 2], head[at + 3]]) as usize;
        let data = head.get(at + 4..at + 2 + len)?;
        if marker == 0xE0 && data.len() >= 12 && data.starts_with(b"JFIF\0") {
            let x = u16::from_be_bytes([data[8], data[9]]) as f64;
            let y = u16::from_be_bytes([data[10], data[11]]) as f64;
            return match data[7] {
                1 => Density::per_unit(x, y, 1.0),
                2 => Density::per_unit(x, y, CM_PER_INCH),
                _ => None,
            };
        }
        at += 2 + len;
    }
    None
}

/// The density in a TIFF structure's first directory (a TIFF file, or an
/// EXIF block, which is one): tags XResolution (282), YResolution (283)
/// and ResolutionUnit (296: 2 inch, the default; 3 cm; 1 none).
pub fn from_tiff<R: Read + Seek>(r: &mut R) -> Option<Density> {
    let mut head = [0u8; 8];
    r.read_exact(&mut head).ok()?;
    let big = match &head[..4] {
        b"II*\0" => false,
        b"MM\0*" => true,
        _ => return None,
    };
    let u16_at = |b: &[u8]| {
        let b = [b[0], b[1]];
        if big {
            u16::from_be_bytes(b)
        } else {
            u16::from_le_bytes(b)
        }
    };
    let u32_at = |b: &[u8]| {
        let b = [b[0], b[1], b[2], b[3]];
        if big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        }
    };
    r.seek(SeekFrom::Start(u32_at(&head[4..]) as u64)).ok()?;
    let mut count = [0u8; 2];
    r.read_exact(&mut count).ok()?;
    // A real first directory has tens of entries; more is damage.
    let count = u16_at(&count).min(1024) as usize;
    let mut entries = vec![0u8; count * 12];
    r.read_exact(&mut entries).ok()?;
    let (mut x_at, mut y_at, mut unit) = (None, None, 2);
    for e in entries.chunks_exact(12) {
        let (tag, kind) = (u16_at(&e[0..]), u16_at(&e[2..]));
        match (tag, kind) {
            (282, 5) => x_at = Some(u32_at(&e[8..])),
            (283, 5) => y_at = Some(u32_at(&e[8..])),
            (296, 3) => unit = u16_at(&e[8..]),
            _ => {}
        }
    }
    let mut rational = |at: u32| -> Option<f64> {
        let mut b = [0u8; 8];
        r.seek(SeekFrom::Start(at as u64)).ok()?;
        r.read_exact(&mut b).ok()?;
        let (n, d) = (u32_at(&b[..4]), u32_at(&b[4..]));
        (d != 0).then(|| n as f64 / d as f64)
    };
    let (x, y) = (rational(x_at?)?, rational(y_at?)?);
    match unit {
        2 => Density::per_unit(x, y, 1.0),
        3 => Density::per_unit(x, y, CM_PER_INCH),
        _ => None,
    }
}

/// The same, for an EXIF block held in memory.
pub fn from_exif(exif: &[u8]) -> Option<Density> {
    from_tiff(&mut std::io::Cursor::new(exif))
}

/// A density as a TIFF rational: whole pixels per inch when it is whole,
/// else hundredths.
pub fn tiff_rational(v: f64) -> (u32, u32) {
    // Hundredths would overflow past 42.9 M dpi (a damaged pHYs reads as
    // 109 M): whole units keep the value instead of clamping it.
    if (v - v.round()).abs() < 1e-6 || v * 100.0 > u32::MAX as f64 {
        (v.round().clamp(1.0, u32::MAX as f64) as u32, 1)
    } else {
        ((v * 100.0).round().clamp(1.0, u32::MAX as f64) as u32, 100)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_png_density_goes_through_its_chunk_and_back() {
        let d = Density { x: 300.0, y: 150.0 };
        let chunk = png_phys_chunk(d);
        assert_eq!(&chunk[4..8], b"pHYs");
        let back = from_png_phys(&chunk[8..17]).unwrap();
        // pHYs counts whole pixels per metre; whole dpi come back whole.
        assert_eq!(back, d);
        let odd = Density { x: 96.5, y: 96.5 };
        let back = from_png_phys(&png_phys_chunk(odd)[8..17]).unwrap();
        assert!((back.x - 96.5).abs() < 0.013, "{back:?}");
        assert_eq!(d.describe(), "300×150 dpi");
        // Unit 0 is an aspect ratio, not a density.
        let mut aspect = chunk[8..17].to_vec();
        aspect[8] = 0;
        assert_eq!(from_png_phys(&aspect), None);
    }

    #[test]
    fn a_tiff_rational_keeps_the_value() {
        assert_eq!(tiff_rational(300.0), (300, 1));
        assert_eq!(tiff_rational(96.5), (9650, 100));
        // The largest a pHYs can say (u32::MAX px/m) fits as whole dpi.
        let huge = u32::MAX as f64 * 0.0254;
        let (n, d) = tiff_rational(huge);
        assert!(((n as f64 / d as f64) - huge).abs() < 1.0, "{n}/{d}");
    }

    #[test]
    fn a_jfif_density_is_read_per_inch_and_per_cm() {
        let jfif = |unit: u8, x: u16, y: u16| {
            let mut j = vec![0xFF, 0xD8, 0xFF, 0xE0, 0, 16];
            j.extend_from_slice(b"JFIF\0\x01\x02");
            j.push(unit);
            j.extend_from_slice(&x.to_be_bytes());
            j.extend_from_slice(&y.to_be_bytes());
            j.extend_from_slice(&[0, 0, 0xFF, 0xDA]);
            j
        };
        assert_eq!(
            from_jpeg(&jfif(1, 72, 72)),
            Some(Density { x: 72.0, y: 72.0 })
        );
        let cm = from_jpeg(&jfif(2, 100, 100)).unwrap();
        assert!((cm.x - 254.0).abs() < 1e-9);
        assert_eq!(from_jpeg(&jfif(0, 1, 1)), None, "an aspect ratio");
        // Cut short or not a JPEG: nothing, and no panic.
        for n in 0..jfif(1, 72, 72).len() {
            let _ = from_jpeg(&jfif(1, 72, 72)[..n]);
        }
        assert_eq!(from_jpeg(b"GIF89a"), None);
    }

    #[test]
    fn an_exif_block_gives_its_resolution_in_either_byte_order() {
        for big in [false, true] {
            let w16 = |v: u16| {
                if big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                }
            };
            let w32 = |v: u32| {
                if big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                }
            };
            let mut t = if big {
                b"MM\0*".to_vec()
            } else {
                b"II*\0".to_vec()
            };
            t.extend(w32(8));
            t.extend(w16(3));
            let entry = |tag: u16, kind: u16, value: [u8; 4]| {
                let mut e = w16(tag).to_vec();
                e.extend(w16(kind));
                e.extend(w32(1));
                e.extend(value);
                e
            };
            // Directory at 8: 2 + 3 × 12 + 4 bytes; rationals after it.
            let at = 8 + 2 + 36 + 4;
            t.extend(entry(282, 5, w32(at)));
            t.extend(entry(283, 5, w32(at + 8)));
            let mut unit = w16(3).to_vec();
            unit.extend([0, 0]);
            t.extend(entry(296, 3, unit.try_into().unwrap()));
            t.extend(w32(0));
            for (n, d) in [(1181, 10), (1181, 10)] {
                t.extend(w32(n));
                t.extend(w32(d));
            }
            let d = from_exif(&t).unwrap();
            assert!((d.x - 118.1 * 2.54).abs() < 1e-6, "{d:?}");
            for n in 0..t.len() {
                let _ = from_exif(&t[..n]);
            }
        }
    }
}
