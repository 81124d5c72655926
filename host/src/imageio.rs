//! Reading and writing images (PNG, JPEG, TIFF, WebP) through `image`.
//!
//! 16-bit samples and alpha are kept end to end where the format can hold
//! them; where it cannot (JPEG, WebP), the caller is told what was lost.
//! Decoding is bounded so a decompression bomb or absurd dimensions are
//! refused before memory is spent. The EXIF orientation is applied on
//! read, so the pixels (and any curves drawn on them) are what a viewer
//! shows; a JPEG cut short is an error, not a picture with a grey bottom.

use std::borrow::Cow;
use std::io::{BufReader, Write};
use std::path::Path;

use image::{DynamicImage, ExtendedColorType, ImageFormat, ImageReader, Limits};
use restyle_sdk::{ColorLayout, Image, Pixels};

use crate::density::{self, Density};
use crate::error::{Error, Result};
use crate::files::{Pending, prepare_atomic};

/// Largest width or height accepted.
pub const MAX_DIMENSION: u32 = 65_535;
/// Largest decoded buffer, in bytes (a 24 MP RGBA 16-bit image is 192 MB).
pub const MAX_DECODED_BYTES: u64 = 2 << 30;

/// Extensions `write_image` understands.
pub const WRITABLE: &[&str] = &["png", "jpg", "jpeg", "tif", "tiff", "webp"];

/// Whether a path looks like an image this host reads (by extension).
pub fn is_image_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| WRITABLE.contains(&e.to_ascii_lowercase().as_str()))
}

/// Most bytes a PNG's compressed metadata (ICC profile, compressed text)
/// may inflate to, all chunks together. Real profiles are kilobytes to a
/// few megabytes; a 1 MB file whose ICC chunk inflates to 1 GiB was read
/// with 1 GB of memory before this bound.
pub const MAX_METADATA_BYTES: u64 = 16 << 20;

/// Walk a PNG's chunks and inflate its compressed metadata (`iCCP`, `zTXt`,
/// compressed `iTXt`) up to [`MAX_METADATA_BYTES`] in all, before the
/// decoder does so without a bound. Skipped chunks cost a seek. Returns
/// the density its `pHYs` chunk holds, which `image` does not read.
fn check_png_metadata(path: &Path) -> Result<Option<Density>> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let refuse = |message: String| Error::Decode {
        path: path.to_owned(),
        message,
    };
    let mut sig = [0u8; 8];
    if f.read_exact(&mut sig).is_err() {
        return Ok(None); // the decoder says what is wrong
    }
    let mut left = MAX_METADATA_BYTES;
    let mut found = None;
    loop {
        let mut head = [0u8; 8];
        if f.read_exact(&mut head).is_err() {
            return Ok(found);
        }
        let len = u32::from_be_bytes(head[..4].try_into().expect("4 bytes")) as u64;
        let kind = [head[4], head[5], head[6], head[7]];
        if &kind == b"IEND" {
            return Ok(found);
        }
        if &kind == b"pHYs" && len == 9 {
            let mut data = [0u8; 13];
            if f.read_exact(&mut data).is_err() {
                return Ok(found);
            }
            found = density::from_png_phys(&data[..9]);
            continue;
        }
        if !matches!(&kind, b"iCCP" | b"zTXt" | b"iTXt") {
            if f.seek(SeekFrom::Current(len as i64 + 4)).is_err() {
                return Ok(found);
            }
            continue;
        }
        if len > MAX_METADATA_BYTES {
            return Err(refuse(format!(
                "its {} chunk holds {len} bytes of metadata; at most {} MiB are read",
                String::from_utf8_lossy(&kind),
                MAX_METADATA_BYTES >> 20
            )));
        }
        let mut data = vec![0u8; len as usize];
        if f.read_exact(&mut data).is_err() {
            return Ok(found);
        }
        let _ = f.seek(SeekFrom::Current(4)); // the CRC
        let Some(nul) = data.iter().position(|&b| b == 0) else {
            continue;
        };
        let stream = match &kind {
            // iTXt: keyword NUL, compression flag, method, language NUL,
            // translated keyword NUL, text; only flag 1 is compressed.
            b"iTXt" => {
                let rest = &data[nul + 1..];
                if rest.first() != Some(&1) {
                    continue;
                }
                let mut at = 2;
                for _ in 0..2 {
                    match rest[at.min(rest.len())..].iter().position(|&b| b == 0) {
                        Some(p) => at += p + 1,
                        None => break,
                    }
                }
                &rest[at.min(rest.len())..]
            }
            // iCCP, zTXt: keyword NUL, method byte, the stream.
            _ => &data[(nul + 2).min(data.len())..],
        };
        let mut inflated = flate2::read::ZlibDecoder::new(stream).take(left + 1);
        let n = std::io::copy(&mut inflated, &mut std::io::sink()).unwrap_or(0);
        if n > left {
            return Err(refuse(format!(
                "its {} chunk inflates past the {} MiB allowed for metadata (a decompression bomb?)",
                String::from_utf8_lossy(&kind),
                MAX_METADATA_BYTES >> 20
            )));
        }
        left -= n;
    }
}

fn limits() -> Limits {
    let mut l = Limits::default();
    l.max_image_width = Some(MAX_DIMENSION);
    l.max_image_height = Some(MAX_DIMENSION);
    l.max_alloc = Some(MAX_DECODED_BYTES);
    l
}

/// What an image file carries besides its pixels, for the outputs made
/// from it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Metadata {
    /// The ICC colour profile, carried to outputs whose format holds one.
    pub icc: Option<Vec<u8>>,
    /// Whether it had EXIF (not carried: its orientation was applied to
    /// the pixels, and the rest would describe them wrongly).
    pub exif: bool,
    /// The pixel density, carried to outputs whose format holds one.
    pub density: Option<Density>,
}

/// Read an image, keeping its bit depth (8 or 16; float becomes 16) and
/// channels.
pub fn read_image(path: &Path) -> Result<Image> {
    read_image_with_metadata(path).map(|(i, _)| i)
}

/// [`read_image`], with the metadata outputs should carry.
pub fn read_image_with_metadata(path: &Path) -> Result<(Image, Metadata)> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let decode_err = |message: String| Error::Decode {
        path: path.to_owned(),
        message,
    };
    let mut reader = ImageReader::new(BufReader::new(file))
        .with_guessed_format()
        .map_err(|e| Error::io(path, e))?;
    if reader.format().is_none() {
        return Err(decode_err(
            "not a recognised image format (expected PNG, JPEG, TIFF or WebP)".into(),
        ));
    }
    reader.limits(limits());
    let format = reader.format();
    let density = match format {
        Some(ImageFormat::Png) => check_png_metadata(path)?,
        Some(ImageFormat::Jpeg) => jpeg_head(path).and_then(|h| density::from_jpeg(&h)),
        Some(ImageFormat::Tiff) => std::fs::File::open(path)
            .ok()
            .and_then(|f| density::from_tiff(&mut BufReader::new(f))),
        _ => None,
    };
    let mut decoder = reader
        .into_decoder()
        .map_err(|e| decode_err(e.to_string()))?;
    use image::ImageDecoder;
    // A damaged EXIF block must not cost the picture: upright is assumed.
    let orientation = decoder
        .orientation()
        .unwrap_or(image::metadata::Orientation::NoTransforms);
    let exif = decoder.exif_metadata().ok().flatten();
    let icc = decoder.icc_profile().ok().flatten();
    let meta = Metadata {
        icc: icc.or_else(|| {
            (format == Some(ImageFormat::Tiff))
                .then(|| tiff_icc(path))
                .flatten()
        }),
        density: density.or_else(|| exif.as_deref().and_then(density::from_exif)),
        exif: exif.is_some(),
    };
    let mut dynamic = DynamicImage::from_decoder(decoder).map_err(|e| decode_err(e.to_string()))?;
    if format == Some(ImageFormat::Jpeg) && !jpeg_has_end(path) {
        return Err(decode_err(
            "truncated JPEG: the file ends before its end-of-image marker (the rest of the \
             picture would be grey)"
                .into(),
        ));
    }
    dynamic.apply_orientation(orientation);
    Ok((from_dynamic(dynamic), meta))
}

/// A TIFF's ICC profile read by the `tiff` crate itself: `image` 0.25.10
/// bounds a tag's value by the picture's own byte size, so a small picture
/// with a large profile loses it.
fn tiff_icc(path: &Path) -> Option<Vec<u8>> {
    let f = std::fs::File::open(path).ok()?;
    let mut limits = tiff::decoder::Limits::default();
    limits.ifd_value_size = MAX_METADATA_BYTES as usize;
    limits.decoding_buffer_size = MAX_METADATA_BYTES as usize;
    let mut d = tiff::decoder::Decoder::new(BufReader::new(f))
        .ok()?
        .with_limits(limits);
    d.get_tag_u8_vec(tiff::tags::Tag::IccProfile).ok()
}

/// The first 64 KiB of a file: where a JPEG keeps its JFIF header.
fn jpeg_head(path: &Path) -> Option<Vec<u8>> {
    use std::io::Read;
    let mut head = Vec::new();
    std::fs::File::open(path)
        .ok()?
        .take(64 << 10)
        .read_to_end(&mut head)
        .ok()?;
    Some(head)
}

/// Whether a JPEG file holds its end-of-image marker (FF D9) near its end.
/// Entropy-coded data never holds FF D9 (an FF there is followed by 00 or
/// a restart marker), so a file cut in its scan data has none in its tail.
fn jpeg_has_end(path: &Path) -> bool {
    use std::io::{Read, Seek, SeekFrom};
    // Cameras and editors may append data after the image: look back far.
    const TAIL: u64 = 1 << 20;
    let Ok(mut f) = std::fs::File::open(path) else {
        return true;
    };
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    let start = len.saturating_sub(TAIL);
    let mut tail = Vec::new();
    if f.seek(SeekFrom::Start(start)).is_err() || f.read_to_end(&mut tail).is_err() {
        return true;
    }
    tail.windows(2).any(|w| w == [0xFF, 0xD9])
}

fn from_dynamic(d: DynamicImage) -> Image {
    let (w, h) = (d.width(), d.height());
    let (layout, pixels) = match d {
        DynamicImage::ImageLuma8(b) => (ColorLayout::Gray, Pixels::U8(b.into_raw())),
        DynamicImage::ImageLumaA8(b) => (ColorLayout::GrayAlpha, Pixels::U8(b.into_raw())),
        DynamicImage::ImageRgb8(b) => (ColorLayout::Rgb, Pixels::U8(b.into_raw())),
        DynamicImage::ImageRgba8(b) => (ColorLayout::Rgba, Pixels::U8(b.into_raw())),
        DynamicImage::ImageLuma16(b) => (ColorLayout::Gray, Pixels::U16(b.into_raw())),
        DynamicImage::ImageLumaA16(b) => (ColorLayout::GrayAlpha, Pixels::U16(b.into_raw())),
        DynamicImage::ImageRgb16(b) => (ColorLayout::Rgb, Pixels::U16(b.into_raw())),
        DynamicImage::ImageRgba16(b) => (ColorLayout::Rgba, Pixels::U16(b.into_raw())),
        other if other.color().has_alpha() => {
            (ColorLayout::Rgba, Pixels::U16(other.to_rgba16().into_raw()))
        }
        other => (ColorLayout::Rgb, Pixels::U16(other.to_rgb16().into_raw())),
    };
    Image::new(w, h, layout, pixels).expect("decoder buffers match their size")
}

fn to_dynamic(img: &Image) -> DynamicImage {
    use image::{ImageBuffer, Luma, LumaA, Rgb, Rgba};
    let (w, h) = (img.width(), img.height());
    macro_rules! buf {
        ($px:ident, $v:expr, $variant:ident) => {
            DynamicImage::$variant(
                ImageBuffer::<$px<_>, _>::from_raw(w, h, $v.clone()).expect("sizes checked"),
            )
        };
    }
    match (img.layout(), img.pixels()) {
        (ColorLayout::Gray, Pixels::U8(v)) => buf!(Luma, v, ImageLuma8),
        (ColorLayout::GrayAlpha, Pixels::U8(v)) => buf!(LumaA, v, ImageLumaA8),
        (ColorLayout::Rgb, Pixels::U8(v)) => buf!(Rgb, v, ImageRgb8),
        (ColorLayout::Rgba, Pixels::U8(v)) => buf!(Rgba, v, ImageRgba8),
        (ColorLayout::Gray, Pixels::U16(v)) => buf!(Luma, v, ImageLuma16),
        (ColorLayout::GrayAlpha, Pixels::U16(v)) => buf!(LumaA, v, ImageLumaA16),
        (ColorLayout::Rgb, Pixels::U16(v)) => buf!(Rgb, v, ImageRgb16),
        (ColorLayout::Rgba, Pixels::U16(v)) => buf!(Rgba, v, ImageRgba16),
    }
}

/// The samples an encoder takes for `format`, and their type: borrowed
/// when the picture already is what the format holds, so a large picture
/// is not copied to be written; converted (with a note saying what was
/// lost) when it is not.
fn encoder_samples<'a>(
    img: &'a Image,
    format: ImageFormat,
    notes: &mut Vec<String>,
) -> (Cow<'a, [u8]>, ExtendedColorType) {
    use ExtendedColorType as C;
    let layout = img.layout();
    let eight = matches!(img.pixels(), Pixels::U8(_));
    let native = || {
        let color = match (layout, eight) {
            (ColorLayout::Gray, true) => C::L8,
            (ColorLayout::GrayAlpha, true) => C::La8,
            (ColorLayout::Rgb, true) => C::Rgb8,
            (ColorLayout::Rgba, true) => C::Rgba8,
            (ColorLayout::Gray, false) => C::L16,
            (ColorLayout::GrayAlpha, false) => C::La16,
            (ColorLayout::Rgb, false) => C::Rgb16,
            (ColorLayout::Rgba, false) => C::Rgba16,
        };
        let bytes: &[u8] = match img.pixels() {
            Pixels::U8(v) => v,
            // Native-endian 16-bit samples, as `image`'s encoders take them.
            Pixels::U16(v) => bytemuck::cast_slice(v),
        };
        (Cow::Borrowed(bytes), color)
    };
    if !eight && matches!(format, ImageFormat::Jpeg | ImageFormat::WebP) {
        notes.push(format!(
            "{} holds 8 bits per sample: reduced from 16",
            if format == ImageFormat::Jpeg {
                "JPEG"
            } else {
                "WebP"
            }
        ));
    }
    match format {
        ImageFormat::Jpeg => {
            if layout.has_alpha() {
                notes.push("JPEG has no alpha channel: alpha dropped".to_owned());
            }
            if eight && !layout.has_alpha() {
                native()
            } else if layout.is_color() {
                (Cow::Owned(to_dynamic(img).to_rgb8().into_raw()), C::Rgb8)
            } else {
                (Cow::Owned(to_dynamic(img).to_luma8().into_raw()), C::L8)
            }
        }
        ImageFormat::WebP => {
            if eight && layout.is_color() {
                native()
            } else if layout.has_alpha() {
                (Cow::Owned(to_dynamic(img).to_rgba8().into_raw()), C::Rgba8)
            } else {
                (Cow::Owned(to_dynamic(img).to_rgb8().into_raw()), C::Rgb8)
            }
        }
        _ => native(),
    }
}

/// The format an output path's extension names, or an error listing the
/// supported ones.
pub fn output_format(path: &Path) -> Result<ImageFormat> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    Ok(match ext.as_str() {
        "png" => ImageFormat::Png,
        "jpg" | "jpeg" => ImageFormat::Jpeg,
        "tif" | "tiff" => ImageFormat::Tiff,
        "webp" => ImageFormat::WebP,
        _ => {
            return Err(Error::Encode {
                path: path.to_owned(),
                message: format!(
                    "unknown output extension \"{ext}\": expected one of {}",
                    WRITABLE.join(", ")
                ),
            });
        }
    })
}

/// Write an image atomically, in the format its extension names. Returns
/// notes on what the format could not hold (alpha, 16 bits), for the user.
pub fn write_image(path: &Path, img: &Image) -> Result<Vec<String>> {
    let (pending, notes) = prepare_image(path, img)?;
    pending.commit()?;
    Ok(notes)
}

/// [`write_image`] up to its temp file: commit it (with the job's other
/// outputs) to put it in place.
pub fn prepare_image(path: &Path, img: &Image) -> Result<(Pending, Vec<String>)> {
    prepare_image_with(path, img, &Metadata::default())
}

/// [`prepare_image`] carrying the input's ICC profile where the format
/// holds one; the notes say what was dropped.
pub fn prepare_image_with(
    path: &Path,
    img: &Image,
    meta: &Metadata,
) -> Result<(Pending, Vec<String>)> {
    let format = output_format(path)?;
    let mut notes = Vec::new();
    let (samples, color) = encoder_samples(img, format, &mut notes);
    if meta.exif {
        notes.push(
            "EXIF not carried: its orientation was applied to the pixels (camera and date \
             fields are dropped)"
                .to_owned(),
        );
    }
    let encode_err = |e: image::ImageError| Error::Encode {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let no_icc = |notes: &mut Vec<String>| {
        notes.push(format!(
            "ICC profile dropped: {format:?} output cannot hold it"
        ))
    };
    let mut cursor = std::io::Cursor::new(Vec::new());
    // The encoders and settings `write_to` picks, with the profile and the
    // density set where the format holds them.
    use image::ImageEncoder;
    macro_rules! with_icc {
        ($enc:expr) => {{
            let mut enc = $enc;
            if let Some(icc) = &meta.icc
                && enc.set_icc_profile(icc.clone()).is_err()
            {
                no_icc(&mut notes);
            }
            enc
        }};
    }
    match format {
        ImageFormat::Png => {
            let enc = with_icc!(image::codecs::png::PngEncoder::new(&mut cursor));
            enc.write_image(&samples, img.width(), img.height(), color)
                .map_err(encode_err)?
        }
        ImageFormat::Jpeg => {
            let mut enc = with_icc!(image::codecs::jpeg::JpegEncoder::new(&mut cursor));
            if let Some(dn) = meta.density {
                let dpi =
                    |v: f64| (v.round() >= 1.0 && v.round() <= 65535.0).then(|| v.round() as u16);
                match (dpi(dn.x), dpi(dn.y)) {
                    (Some(x), Some(y)) => {
                        enc.set_pixel_density(image::codecs::jpeg::PixelDensity {
                            density: (x, y),
                            unit: image::codecs::jpeg::PixelDensityUnit::Inches,
                        })
                    }
                    _ => notes.push(format!(
                        "resolution ({}) dropped: JPEG holds 1 to 65535 dpi",
                        dn.describe()
                    )),
                }
            }
            enc.write_image(&samples, img.width(), img.height(), color)
                .map_err(encode_err)?
        }
        ImageFormat::WebP => {
            let enc = with_icc!(image::codecs::webp::WebPEncoder::new_lossless(&mut cursor));
            if let Some(dn) = meta.density {
                notes.push(format!(
                    "resolution ({}) dropped: WebP has no field for it",
                    dn.describe()
                ));
            }
            enc.write_image(&samples, img.width(), img.height(), color)
                .map_err(encode_err)?
        }
        _ => {
            if img.layout() == ColorLayout::GrayAlpha {
                notes.push(
                    "TIFF: gray with alpha written as RGBA (gray-alpha TIFFs are not read back)"
                        .to_owned(),
                );
            }
            write_tiff(&mut cursor, img, meta).map_err(|e| Error::Encode {
                path: path.to_owned(),
                message: e.to_string(),
            })?
        }
    }
    let mut bytes = cursor.into_inner();
    if let (ImageFormat::Png, Some(dn)) = (format, meta.density) {
        bytes = density::png_with_density(bytes, dn);
    }
    let pending = prepare_atomic(path, |w: &mut dyn Write| {
        w.write_all(&bytes).map_err(|e| Error::io(path, e))
    })?;
    Ok((pending, notes))
}

/// A TIFF through the `tiff` crate itself, which (unlike `image`'s
/// encoder) takes gray with alpha, the resolution and a profile that reads
/// back. Alpha is an extra sample marked unassociated, as TIFF 6 says.
fn write_tiff(
    w: &mut std::io::Cursor<Vec<u8>>,
    img: &Image,
    meta: &Metadata,
) -> std::result::Result<(), tiff::TiffError> {
    use tiff::encoder::{Rational, TiffEncoder, colortype as ct};
    use tiff::tags::{ExtraSamples, ResolutionUnit, Tag};
    let mut enc = TiffEncoder::new(w)?;
    let (width, height) = (img.width(), img.height());
    macro_rules! write {
        ($ct:ty, $data:expr, $alpha:expr) => {{
            let mut im = enc.new_image::<$ct>(width, height)?;
            if $alpha {
                im.extra_samples(&[ExtraSamples::UnassociatedAlpha])?;
            }
            if let Some(icc) = &meta.icc {
                im.encoder().write_tag(Tag::IccProfile, icc.as_slice())?;
            }
            if let Some(d) = meta.density {
                let r = |v: f64| {
                    let (n, d) = density::tiff_rational(v);
                    Rational { n, d }
                };
                im.resolution_unit(ResolutionUnit::Inch);
                im.x_resolution(r(d.x));
                im.y_resolution(r(d.y));
            }
            im.write_data($data)
        }};
    }
    match (img.layout(), img.pixels()) {
        (ColorLayout::Gray, Pixels::U8(v)) => write!(ct::Gray8, v, false),
        // Gray with alpha is a valid TIFF, but `image`'s reader refuses it
        // (tiff 0.11 calls it "multiband"): written as RGBA, said in a note.
        (ColorLayout::GrayAlpha, Pixels::U8(v)) => write!(ct::RGB8, &gray_alpha_as_rgba(v), true),
        (ColorLayout::Rgb, Pixels::U8(v)) => write!(ct::RGB8, v, false),
        (ColorLayout::Rgba, Pixels::U8(v)) => write!(ct::RGB8, v, true),
        (ColorLayout::Gray, Pixels::U16(v)) => write!(ct::Gray16, v, false),
        (ColorLayout::GrayAlpha, Pixels::U16(v)) => {
            write!(ct::RGB16, &gray_alpha_as_rgba(v), true)
        }
        (ColorLayout::Rgb, Pixels::U16(v)) => write!(ct::RGB16, v, false),
        (ColorLayout::Rgba, Pixels::U16(v)) => write!(ct::RGB16, v, true),
    }
}

/// Gray-and-alpha samples as RGBA: the gray repeated in each colour.
fn gray_alpha_as_rgba<T: Copy>(v: &[T]) -> Vec<T> {
    v.chunks_exact(2)
        .flat_map(|p| [p[0], p[0], p[0], p[1]])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 16×16 gray PNG with an iCCP chunk whose profile is `icc` zero
    /// bytes, compressed.
    fn png_with_icc(icc: usize) -> Vec<u8> {
        use flate2::write::ZlibEncoder;
        let chunk = |kind: &[u8], data: &[u8]| {
            let mut crc = flate2::Crc::new();
            crc.update(kind);
            crc.update(data);
            let mut c = (data.len() as u32).to_be_bytes().to_vec();
            c.extend_from_slice(kind);
            c.extend_from_slice(data);
            c.extend_from_slice(&crc.sum().to_be_bytes());
            c
        };
        let zlib = |data: &[u8]| {
            let mut e = ZlibEncoder::new(Vec::new(), flate2::Compression::best());
            e.write_all(data).unwrap();
            e.finish().unwrap()
        };
        let mut ihdr = Vec::new();
        ihdr.extend_from_slice(&16u32.to_be_bytes());
        ihdr.extend_from_slice(&16u32.to_be_bytes());
        ihdr.extend_from_slice(&[8, 0, 0, 0, 0]);
        let mut iccp = b"bomb\0\0".to_vec();
        iccp.extend(zlib(&vec![0u8; icc]));
        let rows: Vec<u8> = (0..16)
            .flat_map(|_| std::iter::once(0).chain([128u8; 16]))
            .collect();
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        png.extend(chunk(b"IHDR", &ihdr));
        png.extend(chunk(b"iCCP", &iccp));
        png.extend(chunk(b"IDAT", &zlib(&rows)));
        png.extend(chunk(b"IEND", &[]));
        png
    }

    #[test]
    fn the_icc_profile_and_the_density_are_carried_to_every_output_format() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.png");
        std::fs::write(&input, png_with_icc(3000)).unwrap();
        let (img, mut meta) = read_image_with_metadata(&input).unwrap();
        assert_eq!(meta.icc.as_deref().map(<[u8]>::len), Some(3000));
        assert_eq!(meta.density, None, "the test PNG has no pHYs");
        meta.density = Some(Density { x: 300.0, y: 300.0 });
        for name in ["out.png", "out.jpg", "out.tif", "out.webp"] {
            let out = dir.path().join(name);
            let (pending, notes) = prepare_image_with(&out, &img, &meta).unwrap();
            pending.commit().unwrap();
            let (_, back) = read_image_with_metadata(&out).unwrap();
            assert!(
                back.icc == meta.icc,
                "{name}: profile not carried ({notes:?})"
            );
            if name.ends_with("webp") {
                assert!(
                    notes
                        .iter()
                        .any(|n| n.contains("300 dpi") && n.contains("dropped"))
                );
            } else {
                let d = back.density.unwrap_or_else(|| panic!("{name}: no density"));
                assert!(
                    (d.x - 300.0).abs() < 0.05 && (d.y - 300.0).abs() < 0.05,
                    "{name}: {d:?}"
                );
                assert!(notes.is_empty(), "{name}: {notes:?}");
            }
        }
    }

    #[test]
    fn tiff_holds_every_layout_and_depth() {
        let dir = tempfile::tempdir().unwrap();
        for layout in [
            ColorLayout::Gray,
            ColorLayout::GrayAlpha,
            ColorLayout::Rgb,
            ColorLayout::Rgba,
        ] {
            let n = 5 * 3 * layout.channels();
            for pixels in [
                Pixels::U8((0..n).map(|i| (i * 7) as u8).collect()),
                Pixels::U16((0..n).map(|i| (i * 4099) as u16).collect()),
            ] {
                let img = Image::new(5, 3, layout, pixels).unwrap();
                let out = dir.path().join("o.tif");
                write_image(&out, &img).unwrap();
                let back = read_image(&out).unwrap();
                let expected = if layout == ColorLayout::GrayAlpha {
                    // Written as RGBA, with a note: the same values.
                    let spread = |v: &[u16]| -> Vec<u16> {
                        v.chunks_exact(2)
                            .flat_map(|p| [p[0], p[0], p[0], p[1]])
                            .collect()
                    };
                    let px = match img.pixels() {
                        Pixels::U8(v) => Pixels::U8(
                            spread(&v.iter().map(|&x| x as u16).collect::<Vec<_>>())
                                .into_iter()
                                .map(|x| x as u8)
                                .collect(),
                        ),
                        Pixels::U16(v) => Pixels::U16(spread(v)),
                    };
                    Image::new(5, 3, ColorLayout::Rgba, px).unwrap()
                } else {
                    img.clone()
                };
                assert!(
                    back == expected,
                    "{layout:?} {}-bit changed",
                    img.bit_depth()
                );
            }
        }
    }

    #[test]
    fn metadata_that_inflates_past_its_bound_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (small, bomb) = (dir.path().join("small.png"), dir.path().join("bomb.png"));
        std::fs::write(&small, png_with_icc(3000)).unwrap();
        // 64 MiB of profile in about 64 KB of file.
        std::fs::write(&bomb, png_with_icc(64 << 20)).unwrap();
        assert_eq!(read_image(&small).unwrap().width(), 16);
        let e = read_image(&bomb).unwrap_err().to_string();
        assert!(
            e.contains("bomb.png") && e.contains("iCCP") && e.contains("16 MiB"),
            "{e}"
        );
    }

    fn jpeg_bytes(w: u32, h: u32) -> Vec<u8> {
        let img = image::RgbImage::from_fn(w, h, |x, y| {
            image::Rgb([(x * 40) as u8, (y * 60) as u8, 90])
        });
        let mut out = std::io::Cursor::new(Vec::new());
        DynamicImage::ImageRgb8(img)
            .write_to(&mut out, ImageFormat::Jpeg)
            .unwrap();
        out.into_inner()
    }

    #[test]
    fn broken_images_never_panic() {
        let png = {
            let img = image::RgbaImage::from_fn(32, 24, |x, y| {
                image::Rgba([x as u8 * 8, y as u8 * 9, 7, 200])
            });
            let mut out = std::io::Cursor::new(Vec::new());
            DynamicImage::ImageRgba8(img)
                .write_to(&mut out, ImageFormat::Png)
                .unwrap();
            out.into_inner()
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("case");
        // A TIFF with a profile and a resolution, for the readers of both.
        let tiff = {
            let img = Image::new(8, 6, ColorLayout::Rgb, Pixels::U8(vec![77; 144])).unwrap();
            let meta = Metadata {
                icc: Some(vec![3; 200]),
                density: Some(Density { x: 96.0, y: 96.0 }),
                exif: false,
            };
            let mut c = std::io::Cursor::new(Vec::new());
            write_tiff(&mut c, &img, &meta).unwrap();
            c.into_inner()
        };
        let seeds = [png, jpeg_bytes(32, 24), tiff];
        restyle_sdk::mutate::fuzz_bytes("images", &seeds, |b| {
            std::fs::write(&path, b).unwrap();
            let _ = read_image(&path);
        });
    }

    #[test]
    fn a_truncated_jpeg_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let whole = jpeg_bytes(64, 48);
        let p = dir.path().join("ok.jpg");
        std::fs::write(&p, &whole).unwrap();
        assert!(read_image(&p).is_ok());
        let cut = dir.path().join("cut.jpg");
        std::fs::write(&cut, &whole[..whole.len() * 2 / 3]).unwrap();
        let e = read_image(&cut).unwrap_err().to_string();
        assert!(e.contains("cut.jpg") && e.contains("truncated"), "{e}");
    }

    #[test]
    fn exif_orientation_is_applied_on_read() {
        // A 4×2 JPEG whose EXIF says "rotate 90° clockwise" (orientation 6).
        let plain = jpeg_bytes(4, 2);
        let mut app1 = vec![0xFF, 0xE1, 0x00, 0x22];
        app1.extend_from_slice(b"Exif\0\0");
        app1.extend_from_slice(&[0x49, 0x49, 0x2A, 0x00, 0x08, 0x00, 0x00, 0x00]);
        app1.extend_from_slice(&[0x01, 0x00]);
        app1.extend_from_slice(&[
            0x12, 0x01, 0x03, 0x00, 0x01, 0x00, 0x00, 0x00, 0x06, 0x00, 0x00, 0x00,
        ]);
        app1.extend_from_slice(&[0x00, 0x00, 0x00, 0x00]);
        let mut rotated = plain[..2].to_vec();
        rotated.extend_from_slice(&app1);
        rotated.extend_from_slice(&plain[2..]);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("portrait.jpg");
        std::fs::write(&p, &rotated).unwrap();
        let img = read_image(&p).unwrap();
        assert_eq!((img.width(), img.height()), (2, 4), "read upright");
    }

    fn ramp16(layout: ColorLayout) -> Image {
        let n = 5 * 3 * layout.channels();
        let v: Vec<u16> = (0..n).map(|i| (i as u16).wrapping_mul(2999)).collect();
        Image::new(5, 3, layout, Pixels::U16(v)).unwrap()
    }

    #[test]
    fn png_and_tiff_keep_16_bit_and_alpha() {
        let dir = tempfile::tempdir().unwrap();
        for ext in ["png", "tiff"] {
            for layout in [ColorLayout::Rgba, ColorLayout::Rgb, ColorLayout::Gray] {
                let img = ramp16(layout);
                let p = dir.path().join(format!("a.{ext}"));
                assert!(write_image(&p, &img).unwrap().is_empty());
                assert_eq!(read_image(&p).unwrap(), img, "{ext} {layout:?}");
            }
        }
    }

    #[test]
    fn jpeg_reports_what_it_drops() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.jpg");
        let notes = write_image(&p, &ramp16(ColorLayout::Rgba)).unwrap();
        assert_eq!(notes.len(), 2);
        let back = read_image(&p).unwrap();
        assert_eq!((back.layout(), back.bit_depth()), (ColorLayout::Rgb, 8));
    }

    #[test]
    fn garbage_is_a_decode_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.png");
        std::fs::write(&p, b"\x89PNG\r\n\x1a\nthis is not a png").unwrap();
        let e = read_image(&p).unwrap_err().to_string();
        assert!(
            e.contains("bad.png") && e.contains("cannot read image"),
            "{e}"
        );
    }

    #[test]
    fn absurd_dimensions_are_refused() {
        // A valid PNG header claiming 100000 × 100000 pixels.
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bomb.png");
        let mut png = Vec::new();
        png.extend_from_slice(b"\x89PNG\r\n\x1a\n");
        let mut ihdr = Vec::new();
        ihdr.extend_from_slice(b"IHDR");
        ihdr.extend_from_slice(&100_000u32.to_be_bytes());
        ihdr.extend_from_slice(&100_000u32.to_be_bytes());
        ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
        png.extend_from_slice(&13u32.to_be_bytes());
        png.extend_from_slice(&ihdr);
        png.extend_from_slice(&crc32(&ihdr).to_be_bytes());
        std::fs::write(&p, &png).unwrap();
        let e = read_image(&p).unwrap_err().to_string();
        assert!(
            e.contains("bomb.png") && e.to_lowercase().contains("limit"),
            "{e}"
        );
    }

    fn crc32(data: &[u8]) -> u32 {
        let mut c = 0xFFFF_FFFFu32;
        for &b in data {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }

    #[test]
    fn unknown_extension_lists_supported() {
        let dir = tempfile::tempdir().unwrap();
        let e = write_image(&dir.path().join("x.bmp"), &ramp16(ColorLayout::Rgb))
            .unwrap_err()
            .to_string();
        assert!(e.contains("png, jpg"), "{e}");
    }
}
