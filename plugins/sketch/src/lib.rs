//! # restyle-sketch
//!
//! The `sketch` filter (paper §4.2, Fig. 16): dresses a designer's sketch in
//! a rendering's or photo's paint, glass and wheels, so the sketch can be
//! judged as if it were a product shot. The document is the rendering with
//! its curves; the sketch and its curves come as the declared input
//! `sketch` (the host reads them; this plugin opens no files). The result
//! has the sketch's size and the sketch's curves.
//!
//! ## How the parts fit
//! 1. [`matching`] pairs the rendering's curves with the sketch's by label.
//! 2. [`fit`] finds the global similarity (or affine) map of the rendering's
//!    curves onto the sketch's, least squares over arc-length samples.
//! 3. [`render`] then warps what is left with the warp solver
//!    (`restyle-warp-solver`, linked as a library): the globally mapped
//!    rendering curves are the sources, the sketch's curves the targets, so
//!    every matched curve lands on its sketch curve.
//! 4. [`silhouette`] says where the product is in the sketch: the
//!    rendering's alpha, or the closed outline the sketch's curves bound
//!    (with `detect`'s wheels).
//! 5. [`compose`] reads the rendering through the map inside the
//!    silhouette, keeps the sketch outside it, and puts the sketch's lines
//!    back on top (`lines=multiply|over|none`).

pub mod compose;
pub mod fit;
pub mod matching;
pub mod render;
pub mod silhouette;

#[cfg(test)]
mod tests;

use restyle_sdk::descriptor::Requirement;
use restyle_sdk::{Document, Error, FilterDescriptor, Host, InputSpec, ParamSpec, Params, Plugin};
use restyle_warp_solver::solve::Smoothness;

pub use render::{Options, render};

/// The `sketch` descriptor.
pub fn descriptor() -> FilterDescriptor {
    FilterDescriptor::new(
        "sketch",
        "Sketch rendering",
        "Dresses a designer's sketch in this rendering's paint, glass and wheels (paper §4.2). \
         The image is the rendering, with its curves (--curves, or detect first); the sketch and \
         its curves come as the input sketch=. Curves correspond by label (at least 3 in both). \
         The rendering is fitted onto the sketch by a global similarity or affine map, then \
         warped so each matched curve lands on its sketch curve; inside the product's \
         silhouette the result is the warped rendering, outside it the sketch itself, with the \
         sketch's lines on top. The result has the sketch's size and curves; meta.sketch \
         reports the fit and the largest remaining curve distance.",
    )
    .input(
        InputSpec::new(render::INPUT, "Sketch")
            .doc(
                "The designer's sketch (the output's size and background) with its curves: \
                 detect run on it, then checked by hand. A curve's target, if it has one, \
                 is where it is taken to be.",
            )
            .curves(Requirement::Required),
    )
    .param(
        ParamSpec::choice(
            "fit",
            "Global fit",
            "similarity",
            &[
                ("similarity", "Scale, rotation and shift: proportions kept"),
                ("affine", "Any linear map: also stretches and shears"),
            ],
        )
        .doc("The map fitted before the warp; the warp does the rest."),
    )
    .param(
        ParamSpec::choice(
            "lines",
            "Sketch lines",
            "multiply",
            &[
                (
                    "multiply",
                    "Multiply by the sketch's value: strokes stay dark",
                ),
                ("over", "Strokes painted over in their own colour"),
                ("none", "Not kept"),
            ],
        )
        .doc(
            "How the sketch's strokes stay on top of the rendering. A pixel's darkness is \
             1 − its brightest channel, so coloured fills are not taken for lines.",
        ),
    )
    .param(
        ParamSpec::choice(
            "smoothness",
            "Smoothness",
            "harmonic",
            &[
                ("harmonic", "Harmonic (local)"),
                ("biharmonic", "Bi-Laplacian (smoother, reaches further)"),
            ],
        )
        .doc("Energy of the warp after the global fit (as warp's)."),
    )
    .param(
        ParamSpec::float("feather", "Silhouette edge", 1.5, 0.0, 50.0)
            .unit("px")
            .ui_range(0.0, 8.0)
            .doc("Width of the soft edge of the silhouette made from the curves (0: hard)."),
    )
}

impl Options {
    /// From the filter's checked parameters.
    pub fn from_params(p: &Params) -> Self {
        let d = Self::default();
        Self {
            fit: match p.str("fit") {
                Some("affine") => fit::Model::Affine,
                _ => fit::Model::Similarity,
            },
            lines: match p.str("lines") {
                Some("over") => compose::Lines::Over,
                Some("none") => compose::Lines::None,
                _ => compose::Lines::Multiply,
            },
            smoothness: match p.str("smoothness") {
                Some("biharmonic") => Smoothness::Biharmonic,
                _ => Smoothness::Harmonic,
            },
            feather: p.f64("feather").unwrap_or(d.feather),
        }
    }
}

/// The exported plugin.
#[derive(Default)]
pub struct SketchPlugin;

impl Plugin for SketchPlugin {
    fn filters(&self) -> Vec<FilterDescriptor> {
        vec![descriptor()]
    }

    fn apply(
        &self,
        filter: &str,
        doc: Document,
        params: &Params,
        host: &Host<'_>,
    ) -> Result<Document, Error> {
        if filter != "sketch" {
            return Err(format!("restyle-sketch has no filter \"{filter}\"").into());
        }
        render(doc, &Options::from_params(params), host)
    }
}

restyle_sdk::export_plugin!(SketchPlugin);
