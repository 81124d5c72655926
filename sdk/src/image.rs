//! The document's pixels: 8- or 16-bit samples, gray/gray+alpha/RGB/RGBA.
//!
//! Rows are packed (stride = width × channels samples) on this side of the
//! ABI; the FFI form carries an explicit stride so padded buffers can cross
//! later without a break.

/// Channel layout of an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorLayout {
    /// One channel.
    Gray,
    /// Gray plus alpha.
    GrayAlpha,
    /// Red, green, blue.
    Rgb,
    /// Red, green, blue, alpha (straight, not premultiplied).
    Rgba,
}

impl ColorLayout {
    /// Samples per pixel.
    pub const fn channels(self) -> usize {
        match self {
            ColorLayout::Gray => 1,
            ColorLayout::GrayAlpha => 2,
            ColorLayout::Rgb => 3,
            ColorLayout::Rgba => 4,
        }
    }

    /// Has an alpha channel (always the last).
    pub const fn has_alpha(self) -> bool {
        matches!(self, ColorLayout::GrayAlpha | ColorLayout::Rgba)
    }

    /// Has colour channels.
    pub const fn is_color(self) -> bool {
        matches!(self, ColorLayout::Rgb | ColorLayout::Rgba)
    }

    /// A short lowercase name (`rgb`, `gray-alpha`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            ColorLayout::Gray => "gray",
            ColorLayout::GrayAlpha => "gray-alpha",
            ColorLayout::Rgb => "rgb",
            ColorLayout::Rgba => "rgba",
        }
    }
}

/// The sample buffer, one variant per bit depth.
#[derive(Clone, Debug, PartialEq)]
pub enum Pixels {
    /// 8 bits per sample.
    U8(Vec<u8>),
    /// 16 bits per sample.
    U16(Vec<u16>),
}

impl Pixels {
    /// Bits per sample: 8 or 16.
    pub fn bit_depth(&self) -> u8 {
        match self {
            Pixels::U8(_) => 8,
            Pixels::U16(_) => 16,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        match self {
            Pixels::U8(v) => v.len(),
            Pixels::U16(v) => v.len(),
        }
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// An image: size, layout and packed samples, row-major from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: u32,
    height: u32,
    layout: ColorLayout,
    pixels: Pixels,
}

/// Why samples do not make an image.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("image {width}×{height} {layout} needs {expected} samples, buffer has {found}")]
pub struct ImageSizeError {
    /// Width asked for.
    pub width: u32,
    /// Height asked for.
    pub height: u32,
    /// Layout name.
    pub layout: &'static str,
    /// Samples needed.
    pub expected: usize,
    /// Samples given.
    pub found: usize,
}

impl Image {
    /// An image from packed samples; the buffer length must match.
    pub fn new(
        width: u32,
        height: u32,
        layout: ColorLayout,
        pixels: Pixels,
    ) -> Result<Self, ImageSizeError> {
        let expected = width as usize * height as usize * layout.channels();
        if pixels.len() != expected {
            return Err(ImageSizeError {
                width,
                height,
                layout: layout.name(),
                expected,
                found: pixels.len(),
            });
        }
        Ok(Self {
            width,
            height,
            layout,
            pixels,
        })
    }

    /// A black (and, with alpha, transparent) image.
    pub fn blank(width: u32, height: u32, layout: ColorLayout, bit_depth: u8) -> Self {
        let n = width as usize * height as usize * layout.channels();
        let pixels = if bit_depth == 16 {
            Pixels::U16(vec![0; n])
        } else {
            Pixels::U8(vec![0; n])
        };
        Self {
            width,
            height,
            layout,
            pixels,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Channel layout.
    pub fn layout(&self) -> ColorLayout {
        self.layout
    }

    /// Bits per sample.
    pub fn bit_depth(&self) -> u8 {
        self.pixels.bit_depth()
    }

    /// Samples per row.
    pub fn stride(&self) -> usize {
        self.width as usize * self.layout.channels()
    }

    /// The samples.
    pub fn pixels(&self) -> &Pixels {
        &self.pixels
    }

    /// The samples, mutable (length is fixed).
    pub fn pixels_mut(&mut self) -> &mut Pixels {
        &mut self.pixels
    }

    /// Take the image apart.
    pub fn into_parts(self) -> (u32, u32, ColorLayout, Pixels) {
        (self.width, self.height, self.layout, self.pixels)
    }

    /// The largest sample value: 255 or 65535.
    pub fn max_value(&self) -> u32 {
        if self.bit_depth() == 16 { 65535 } else { 255 }
    }

    /// A copy with colour channels: gray becomes RGB (alpha kept).
    pub fn to_color(&self) -> Image {
        if self.layout.is_color() {
            return self.clone();
        }
        let layout = if self.layout.has_alpha() {
            ColorLayout::Rgba
        } else {
            ColorLayout::Rgb
        };
        fn expand<T: Copy>(src: &[T], alpha: bool) -> Vec<T> {
            let step = if alpha { 2 } else { 1 };
            let mut out = Vec::with_capacity(src.len() / step * (step + 2));
            for px in src.chunks_exact(step) {
                out.extend_from_slice(&[px[0], px[0], px[0]]);
                if alpha {
                    out.push(px[1]);
                }
            }
            out
        }
        let alpha = self.layout.has_alpha();
        let pixels = match &self.pixels {
            Pixels::U8(v) => Pixels::U8(expand(v, alpha)),
            Pixels::U16(v) => Pixels::U16(expand(v, alpha)),
        };
        Image {
            width: self.width,
            height: self.height,
            layout,
            pixels,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_mismatch_is_refused() {
        let e = Image::new(2, 2, ColorLayout::Rgb, Pixels::U8(vec![0; 11])).unwrap_err();
        assert_eq!(e.expected, 12);
        assert_eq!(e.found, 11);
    }

    #[test]
    fn gray_alpha_to_color_keeps_alpha_and_depth() {
        let img = Image::new(
            1,
            2,
            ColorLayout::GrayAlpha,
            Pixels::U16(vec![7, 9, 1000, 2]),
        )
        .unwrap();
        let c = img.to_color();
        assert_eq!(c.layout(), ColorLayout::Rgba);
        assert_eq!(
            c.pixels(),
            &Pixels::U16(vec![7, 7, 7, 9, 1000, 1000, 1000, 2])
        );
    }
}
