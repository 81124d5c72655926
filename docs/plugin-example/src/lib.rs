//! The plugin guide's example: `acme.invert`, a filter that inverts the
//! image's colours (alpha kept), with an `amount` to blend with the original.
//!
//! It is complete: `cargo build --release` in this folder gives a library
//! that `restyle` loads from its plugin path.

use restyle_sdk::{Document, Error, FilterDescriptor, Host, ParamSpec, Params, Pixels, Plugin};

/// The plugin: no state, so `Default` builds it.
#[derive(Default)]
pub struct Invert;

impl Plugin for Invert {
    fn filters(&self) -> Vec<FilterDescriptor> {
        vec![
            FilterDescriptor::new(
                "acme.invert",
                "Invert",
                "Inverts the colours; alpha is kept.",
            )
            .param(
                ParamSpec::float("amount", "Amount", 1.0, 0.0, 1.0)
                    .doc("0 leaves the image as it is, 1 inverts fully."),
            ),
        ]
    }

    fn apply(
        &self,
        _filter: &str,
        mut doc: Document,
        params: &Params,
        host: &Host<'_>,
    ) -> Result<Document, Error> {
        // The host has checked the range and filled in the default.
        let amount = params.f64("amount").unwrap_or(1.0);
        let layout = doc.image.layout();
        let ch = layout.channels();
        let colour = if layout.has_alpha() { ch - 1 } else { ch };
        let max = doc.image.max_value() as f64;
        let mix = |v: f64| v + (max - 2.0 * v) * amount;
        match doc.image.pixels_mut() {
            Pixels::U8(v) => v.chunks_exact_mut(ch).for_each(|px| {
                px[..colour]
                    .iter_mut()
                    .for_each(|s| *s = mix(*s as f64).round() as u8)
            }),
            Pixels::U16(v) => v.chunks_exact_mut(ch).for_each(|px| {
                px[..colour]
                    .iter_mut()
                    .for_each(|s| *s = mix(*s as f64).round() as u16)
            }),
        }
        host.progress(1.0, "inverted");
        Ok(doc)
    }
}

restyle_sdk::export_plugin!(Invert);

#[cfg(test)]
mod tests {
    use super::*;
    use restyle_sdk::{ColorLayout, Image};

    #[test]
    fn inverts_colour_and_keeps_alpha() {
        let img = Image::new(1, 1, ColorLayout::Rgba, Pixels::U8(vec![0, 100, 255, 7])).unwrap();
        let params = Invert.filters()[0].resolve([]).unwrap();
        let out = Invert
            .apply(
                "acme.invert",
                Document::new(img),
                &params,
                &Host::detached(),
            )
            .unwrap();
        assert_eq!(out.image.pixels(), &Pixels::U8(vec![255, 155, 0, 7]));
    }
}
