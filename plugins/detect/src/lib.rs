//! # restyle-detect
//!
//! The `detect` filter (paper §2): finds a product's character lines in a
//! photo or drawing and fills the document with labelled cubic Bézier
//! curves, key points, wheel circles and confidences, all in the input
//! image's pixels. What to look for comes from a product template (data:
//! `templates/*.json`, `docs/template-guide.md`).
//!
//! ## How the parts fit
//! Work happens at the paper's normalised width of 1500 px ([`raster`]).
//! 1. [`edges`]: colour-gradient two-scale Canny (our stand-in for SFE).
//! 2. [`chains`]: edge pixels linked into ordered 8-connected chains.
//! 3. [`quadric`]: chains split into parabola pieces within 3 px; later
//!    merged within 5 px.
//! 4. [`hough`]: wheels by a gradient-directed circle Hough transform and
//!    the car's priors (wheel-anchored templates); box-anchored templates
//!    use the object's silhouette box instead ([`detect`]).
//! 5. [`register`]: the template placed by its anchor, then moved onto the
//!    edge points by non-rigid CPD held at the anchor points.
//! 6. [`select`]: per template curve, the edge run inside its search band
//!    with the largest coverage (a dynamic programme over stations).
//! 7. [`fit`]: least-squares cubic Bézier chains.
//!
//! [`detect`] strings the stages together and [`debug`] draws one image
//! per stage; [`DetectPlugin`] is the exported plugin.

pub mod chains;
pub mod debug;
pub mod detect;
pub mod edges;
pub mod fit;
pub mod hough;
pub mod quadric;
pub mod raster;
pub mod register;
pub mod select;

use restyle_sdk::template::Template;
use restyle_sdk::{Document, Error, FilterDescriptor, Host, ParamSpec, Params, Plugin};
use serde_json::json;

pub use detect::{Detection, Options, detect};

/// The template used when none is named.
pub const DEFAULT_TEMPLATE: &str = "org.restyle.car-side";

/// The car template, compiled in so `detect` works even where no template
/// folder is installed (a file of the same id on the path wins).
pub const BUILTIN_CAR: &str = include_str!("../../../templates/car-side.json");

/// Find a template by id or path; the built-in car template is the last
/// resort for its own id.
pub fn load_template(id_or_path: &str) -> Result<Template, String> {
    match restyle_sdk::paths::find_template(id_or_path) {
        Ok((t, _)) => Ok(t),
        Err(e) if id_or_path == DEFAULT_TEMPLATE => {
            Template::from_json(BUILTIN_CAR, "built-in car-side template")
                .map_err(|b| format!("{e}; {b}"))
        }
        Err(e) => Err(e),
    }
}

/// The `detect` descriptor.
pub fn descriptor() -> FilterDescriptor {
    FilterDescriptor::new(
        "detect",
        "Detect character lines",
        "Finds the product's character lines (roof line, belt line, wheel arches, ...) as labelled \
         cubic Bézier curves, following a product template (paper §2). Writes meta.keypoints, \
         meta.wheels (front first), meta.confidence and a confidence per curve. Below \
         min_confidence no curves are returned. Curves already in the document with the same ids \
         are replaced; others are kept.",
    )
    .param(
        ParamSpec::text("template", "Template", DEFAULT_TEMPLATE)
            .doc("template id on the template path (`restyle templates`), or a path to a .json file"),
    )
    .param(
        ParamSpec::float("min_confidence", "Minimum confidence", 0.35, 0.0, 1.0)
            .doc("below this overall confidence the product counts as not found"),
    )
    .param(
        ParamSpec::text("debug", "Debug folder", "")
            .doc("write one image per stage (edges, chains, wheels, quadrics, registration, curves) into this folder"),
    )
}

/// The plugin.
#[derive(Default)]
pub struct DetectPlugin;

/// Run `detect` on a document with resolved parameters.
pub fn detect_document(
    mut doc: Document,
    params: &Params,
    host: &Host<'_>,
) -> Result<Document, Error> {
    let id = params.str("template").unwrap_or(DEFAULT_TEMPLATE);
    let template = load_template(id)?;
    let mut opts = Options::default();
    if let Some(c) = params.f64("min_confidence") {
        opts.min_confidence = c;
    }
    if let Some(d) = params.str("debug").filter(|d| !d.is_empty()) {
        opts.debug = Some(d.into());
    }
    let found = detect(&doc.image, &template, &opts, host);
    for w in &found.warnings {
        host.warn(w);
    }
    let ids: Vec<&str> = found.curves.iter().map(|c| c.id.as_str()).collect();
    doc.curves.retain(|c| !ids.contains(&c.id.as_str()));
    doc.curves.extend(found.curves.iter().cloned());
    let r = |v: f64| (v * 100.0).round() / 100.0;
    doc.meta.insert("template".into(), json!(template.id));
    doc.meta.insert(
        "confidence".into(),
        json!((found.confidence * 1000.0).round() / 1000.0),
    );
    doc.meta.insert(
        "keypoints".into(),
        json!(
            found
                .keypoints
                .iter()
                .map(|(k, p)| (k.clone(), json!([r(p[0]), r(p[1])])))
                .collect::<serde_json::Map<_, _>>()
        ),
    );
    if !found.wheels.is_empty() {
        doc.meta.insert(
            "wheels".into(),
            json!(
                found
                    .wheels
                    .iter()
                    .map(|w| json!({"cx": r(w.cx), "cy": r(w.cy), "r": r(w.r)}))
                    .collect::<Vec<_>>()
            ),
        );
    }
    if let Some(side) = found.front_is {
        doc.meta.insert("front_is".into(), json!(side));
    }
    host.progress(1.0, "done");
    Ok(doc)
}

impl Plugin for DetectPlugin {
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
        match filter {
            "detect" => detect_document(doc, params, host),
            other => Err(format!("restyle-detect has no filter `{other}`").into()),
        }
    }
}

restyle_sdk::export_plugin!(DetectPlugin);
