//! # restyle-overlay
//!
//! The `overlay` filter: draws the document's curves on the image, like the
//! paper's figures — source curves in blue, target curves in green, fixed
//! curves in orange, each with its control polygon — anti-aliased. It is the
//! debugging view every later filter is checked with.
//!
//! ## How the parts fit
//! - [`Style`] holds the resolved parameters;
//! - [`draw`] rasterises the curves with tiny-skia into a transparent RGBA8
//!   layer (tiny-skia does the anti-aliased stroking of the Béziers), then
//!   composites that layer "over" the image in the image's own bit depth,
//!   so 16-bit stays 16-bit and pixels away from every curve are untouched;
//! - [`Overlay`] is the [`Plugin`] the library exports.

use restyle_sdk::{
    BezierChain, Document, Error, FilterDescriptor, Host, Image, ParamSpec, Params, Pixels, Plugin,
};
use tiny_skia::{FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

/// Which curves to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Show {
    /// Source and target shapes.
    Both,
    /// Only where curves are now.
    Source,
    /// Only where they should go.
    Target,
}

/// Resolved drawing options.
#[derive(Clone, Debug)]
pub struct Style {
    /// Curve stroke width in pixels; 0 picks one from the image size.
    pub line_width: f64,
    /// Which shapes to draw.
    pub show: Show,
    /// Draw control polygons and control points.
    pub control_polygon: bool,
    /// Opacity of the whole overlay.
    pub opacity: f64,
}

impl Default for Style {
    fn default() -> Self {
        Self {
            line_width: 0.0,
            show: Show::Both,
            control_polygon: true,
            opacity: 1.0,
        }
    }
}

impl Style {
    fn from_params(p: &Params) -> Self {
        let d = Style::default();
        Style {
            line_width: p.f64("line_width").unwrap_or(d.line_width),
            show: match p.str("show") {
                Some("source") => Show::Source,
                Some("target") => Show::Target,
                _ => Show::Both,
            },
            control_polygon: p.bool("control_polygon").unwrap_or(d.control_polygon),
            opacity: p.f64("opacity").unwrap_or(d.opacity),
        }
    }

    fn width_for(&self, img: &Image) -> f32 {
        if self.line_width > 0.0 {
            self.line_width as f32
        } else {
            // Visible at a glance on a 1500 px photo without hiding detail.
            (img.width().max(img.height()) as f32 / 600.0).clamp(1.5, 12.0)
        }
    }
}

const SOURCE: [u8; 3] = [30, 90, 255];
const TARGET: [u8; 3] = [0, 190, 60];
const FIXED: [u8; 3] = [255, 140, 0];

fn chain_path(c: &BezierChain) -> Option<tiny_skia::Path> {
    let pts = c.points();
    let mut pb = PathBuilder::new();
    pb.move_to(pts[0].x as f32, pts[0].y as f32);
    for s in pts[1..].chunks_exact(3) {
        pb.cubic_to(
            s[0].x as f32,
            s[0].y as f32,
            s[1].x as f32,
            s[1].y as f32,
            s[2].x as f32,
            s[2].y as f32,
        );
    }
    if c.is_closed() {
        pb.close();
    }
    pb.finish()
}

fn polygon_path(c: &BezierChain) -> Option<tiny_skia::Path> {
    let pts = c.points();
    let mut pb = PathBuilder::new();
    pb.move_to(pts[0].x as f32, pts[0].y as f32);
    for p in &pts[1..] {
        pb.line_to(p.x as f32, p.y as f32);
    }
    pb.finish()
}

fn paint(rgb: [u8; 3], alpha: u8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(rgb[0], rgb[1], rgb[2], alpha);
    p.anti_alias = true;
    p
}

fn stroke(width: f32) -> Stroke {
    Stroke {
        width,
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Default::default()
    }
}

fn draw_chain(pm: &mut Pixmap, c: &BezierChain, rgb: [u8; 3], width: f32, polygon: bool) {
    let id = Transform::identity();
    if polygon {
        if let Some(poly) = polygon_path(c) {
            pm.stroke_path(&poly, &paint(rgb, 150), &stroke(width * 0.4), id, None);
        }
        let r = width * 1.2;
        for (i, p) in c.points().iter().enumerate() {
            let (x, y) = (p.x as f32, p.y as f32);
            // On-curve points as discs, handles as hollow squares.
            if i % 3 == 0 {
                if let Some(disc) = PathBuilder::from_circle(x, y, r) {
                    pm.fill_path(&disc, &paint(rgb, 255), FillRule::Winding, id, None);
                }
            } else if let Some(rect) = Rect::from_xywh(x - r, y - r, 2.0 * r, 2.0 * r) {
                let sq = PathBuilder::from_rect(rect);
                pm.stroke_path(&sq, &paint(rgb, 255), &stroke(width * 0.4), id, None);
            }
        }
    }
    if let Some(path) = chain_path(c) {
        pm.stroke_path(&path, &paint(rgb, 255), &stroke(width), id, None);
    }
}

/// Draw the document's curves onto its image, in place.
///
/// Gray images become RGB (or RGBA) so the colours show; size, bit depth
/// and alpha are kept, and a pixel no stroke touches keeps its exact value.
pub fn draw(doc: &mut Document, style: &Style) -> Result<(), Error> {
    if doc.curves.is_empty() {
        return Ok(());
    }
    let (w, h) = (doc.image.width(), doc.image.height());
    let mut layer = Pixmap::new(w, h).ok_or("image too large or empty for the overlay layer")?;
    let width = style.width_for(&doc.image);
    for c in &doc.curves {
        let moved = c.target.as_ref().filter(|t| **t != c.source);
        let src_color = if c.fixed { FIXED } else { SOURCE };
        if style.show != Show::Target || moved.is_none() {
            draw_chain(
                &mut layer,
                &c.source,
                src_color,
                width,
                style.control_polygon,
            );
        }
        if style.show != Show::Source
            && let Some(t) = moved
        {
            draw_chain(&mut layer, t, TARGET, width, style.control_polygon);
        }
    }
    if !doc.image.layout().is_color() {
        doc.image = doc.image.to_color();
    }
    composite(&mut doc.image, &layer, style.opacity as f32);
    Ok(())
}

/// Source-over of a premultiplied RGBA8 layer onto a colour image.
fn composite(img: &mut Image, layer: &Pixmap, opacity: f32) {
    let layout = img.layout();
    let ch = layout.channels();
    let has_alpha = layout.has_alpha();
    let max = img.max_value() as f32;
    let src = layer.data();
    macro_rules! blend {
        ($buf:expr, $t:ty) => {
            for (px, l) in $buf.chunks_exact_mut(ch).zip(src.chunks_exact(4)) {
                if l[3] == 0 {
                    continue;
                }
                let a = l[3] as f32 / 255.0 * opacity;
                // Layer colour, un-premultiplied, in 0..1.
                let col = [
                    l[0] as f32 / l[3] as f32,
                    l[1] as f32 / l[3] as f32,
                    l[2] as f32 / l[3] as f32,
                ];
                let dst_a = if has_alpha { px[3] as f32 / max } else { 1.0 };
                let out_a = a + dst_a * (1.0 - a);
                for k in 0..3 {
                    let d = px[k] as f32 / max;
                    let v = if out_a > 0.0 {
                        (col[k] * a + d * dst_a * (1.0 - a)) / out_a
                    } else {
                        0.0
                    };
                    px[k] = (v * max).round().clamp(0.0, max) as $t;
                }
                if has_alpha {
                    px[3] = (out_a * max).round().clamp(0.0, max) as $t;
                }
            }
        };
    }
    match img.pixels_mut() {
        Pixels::U8(v) => blend!(v, u8),
        Pixels::U16(v) => blend!(v, u16),
    }
}

/// The exported plugin.
#[derive(Default)]
pub struct Overlay;

/// The `overlay` descriptor.
pub fn descriptor() -> FilterDescriptor {
    FilterDescriptor::new(
        "overlay",
        "Curve overlay",
        "Draws the document's curves on the image: source curves blue, target curves green, \
         fixed curves orange, with control polygons (discs on the curve, squares for handles). \
         Gray images become RGB so the colours show; size, bit depth and alpha are kept.",
    )
    .param(
        ParamSpec::float("line_width", "Line width", 0.0, 0.0, 100.0)
            .unit("px")
            .ui_range(0.0, 12.0)
            .doc("Stroke width of the curves; 0 picks one from the image size."),
    )
    .param(
        ParamSpec::choice(
            "show",
            "Show",
            "both",
            &[
                ("both", "Source and target"),
                ("source", "Source only"),
                ("target", "Target only"),
            ],
        )
        .doc("Which shapes of each curve to draw."),
    )
    .param(
        ParamSpec::bool("control_polygon", "Control polygons", true)
            .doc("Draw each curve's control polygon and control points."),
    )
    .param(
        ParamSpec::float("opacity", "Opacity", 1.0, 0.0, 1.0)
            .doc("Opacity of the drawing over the image."),
    )
}

impl Plugin for Overlay {
    fn filters(&self) -> Vec<FilterDescriptor> {
        vec![descriptor()]
    }

    fn apply(
        &self,
        filter: &str,
        mut doc: Document,
        params: &Params,
        host: &Host<'_>,
    ) -> Result<Document, Error> {
        if filter != "overlay" {
            return Err(format!("restyle-overlay has no filter \"{filter}\"").into());
        }
        if doc.curves.is_empty() {
            host.warn("the document has no curves: the image is unchanged (pass --curves FILE)");
        }
        draw(&mut doc, &Style::from_params(params))?;
        host.progress(1.0, "overlay drawn");
        Ok(doc)
    }
}

restyle_sdk::export_plugin!(Overlay);

#[cfg(test)]
mod tests {
    use super::*;
    use restyle_sdk::{ColorLayout, Curve, Point};

    fn doc(layout: ColorLayout, depth: u8) -> Document {
        let mut d = Document::new(Image::blank(200, 100, layout, depth));
        let line = BezierChain::new(vec![
            Point::new(20.0, 50.5),
            Point::new(60.0, 50.5),
            Point::new(100.0, 50.5),
            Point::new(140.0, 50.5),
        ])
        .unwrap();
        let mut c = Curve::new("c", line.clone());
        let mut t = line;
        for p in t.points_mut() {
            p.y -= 20.0;
        }
        c.target = Some(t);
        d.curves.push(c);
        d
    }

    fn px(img: &Image, x: usize, y: usize) -> Vec<u32> {
        let ch = img.layout().channels();
        let i = (y * img.width() as usize + x) * ch;
        match img.pixels() {
            Pixels::U8(v) => v[i..i + ch].iter().map(|&s| s as u32).collect(),
            Pixels::U16(v) => v[i..i + ch].iter().map(|&s| s as u32).collect(),
        }
    }

    #[test]
    fn draws_blue_source_green_target_and_leaves_far_pixels() {
        for depth in [8, 16] {
            let mut d = doc(ColorLayout::Rgb, depth);
            let style = Style {
                control_polygon: false,
                ..Style::default()
            };
            draw(&mut d, &style).unwrap();
            let max = d.image.max_value();
            let src = px(&d.image, 80, 50);
            assert!(src[2] > max / 2 && src[1] < max / 2, "source pixel {src:?}");
            let tgt = px(&d.image, 80, 30);
            assert!(tgt[1] > max / 2 && tgt[2] < max / 2, "target pixel {tgt:?}");
            assert_eq!(px(&d.image, 180, 90), vec![0, 0, 0]);
            assert_eq!(d.image.bit_depth(), depth);
        }
    }

    #[test]
    fn gray_becomes_color_and_alpha_is_kept() {
        let mut d = doc(ColorLayout::GrayAlpha, 16);
        draw(&mut d, &Style::default()).unwrap();
        assert_eq!(d.image.layout(), ColorLayout::Rgba);
        // Transparent far away, opaque on the stroke.
        assert_eq!(px(&d.image, 190, 95), vec![0, 0, 0, 0]);
        assert_eq!(px(&d.image, 80, 50)[3], 65535);
    }

    #[test]
    fn through_the_plugin_trait() {
        let d = doc(ColorLayout::Rgba, 8);
        let params = descriptor().resolve([]).unwrap();
        let out = Overlay
            .apply("overlay", d.clone(), &params, &Host::detached())
            .unwrap();
        assert_ne!(out.image, d.image);
        assert!(
            Overlay
                .apply("nope", d, &params, &Host::detached())
                .is_err()
        );
    }
}
