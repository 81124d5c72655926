//! # restyle-detect
//!
//! The `detect` filter (paper §2): finds a product's character lines in a
//! photo or drawing and fills the document with labelled cubic Bézier
//! curves, key points, wheel circles and confidences, all in the input
//! image's pixels. What to look for comes from product templates (data:
//! `templates/*.json`, `docs/template-guide.md`); by default every template
//! of kind `car` or `motorcycle` is tried and the most confident result
//! kept ([`load_templates`], [`detect_any`]); the motorcycle is a
//! two-wheeler written as data the same way.
//!
//! ## How the parts fit
//! Work happens at the paper's normalised width of 1500 px ([`raster`]).
//! 1. [`edges`]: colour-gradient two-scale Canny (our stand-in for SFE).
//! 2. [`chains`]: edge pixels linked into ordered 8-connected chains.
//! 3. [`quadric`]: chains split into parabola pieces within 3 px; later
//!    merged within 5 px, along a chain and across the gaps between
//!    chains.
//! 4. [`hough`]: wheels by a gradient-directed circle Hough transform and
//!    the car's priors (wheel-anchored templates); box-anchored templates
//!    use the object's silhouette box instead ([`detect()`]).
//! 5. [`register`]: the template placed by its anchor (for wheels, both
//!    ways round, its part above the arches stretched to the image's
//!    height first, [`place`]; the facing is voted on by every template of
//!    the kind, [`facing`]), then
//!    moved onto the edge points by non-rigid CPD held at the anchor
//!    points.
//! 6. [`select`]: per template curve, the edge run inside its search band
//!    with the largest coverage (a dynamic programme over stations and
//!    offsets); on the chosen placement, lines end at their corners and the
//!    belt lies on the windows' lower edge ([`place`]) and runs to the
//!    glass's ends, no farther ([`glass`]); the roof is the outline's top
//!    ([`place`]).
//! 7. [`fit`]: least-squares cubic Bézier chains.
//!
//! [`mod@detect`] strings the stages together — stages 1–4 once, 5–7 per
//! template, in parallel — and [`debug`] draws one image per stage;
//! [`DetectPlugin`] is the exported plugin.

// The stages' docs link to each other's crate-private helpers; they are
// read with `cargo doc --document-private-items`.
#![allow(rustdoc::private_intra_doc_links)]
pub mod anchor;
pub mod assemble;
pub mod chains;
pub mod debug;
pub mod detect;
pub mod edges;
pub mod facing;
pub mod fit;
pub mod frame;
pub mod glass;
pub mod height;
pub mod hough;
pub mod place;
pub mod quadric;
pub mod raster;
pub mod register;
pub mod select;
pub mod silhouette;
pub mod tuning;
pub mod tyres;

use restyle_sdk::template::Template;
use restyle_sdk::{Document, Error, FilterDescriptor, Host, ParamSpec, Params, Plugin};
use serde_json::json;

pub use detect::{Detection, Options, detect, detect_any};

/// The templates used when none is named: every car and every motorcycle
/// template (by kind). A motorcycle's wheels are its ends, so its template
/// refuses a car's wheel pair, and each kind votes on its own facing
/// (docs/benchmarks.md, "Motorcycles tried by default").
pub const DEFAULT_TEMPLATE: &str = "car,motorcycle";

/// The id tried first among several, and the one of [`BUILTIN_CAR`].
pub const CAR_SIDE: &str = "org.restyle.car-side";

/// The car side-view template, compiled in so `detect` works even where no
/// template folder is installed (a file of the same id on the path wins).
pub const BUILTIN_CAR: &str = include_str!("../../../templates/car-side.json");
/// The pickup template, compiled in like [`BUILTIN_CAR`].
pub const BUILTIN_PICKUP: &str = include_str!("../../../templates/car-pickup.json");
/// The motorcycle template (kind `motorcycle`), compiled in like
/// [`BUILTIN_CAR`].
pub const BUILTIN_MOTORCYCLE: &str = include_str!("../../../templates/motorcycle-side.json");

fn builtins() -> Vec<Template> {
    [
        (BUILTIN_CAR, "built-in car-side template"),
        (BUILTIN_PICKUP, "built-in car-pickup template"),
        (BUILTIN_MOTORCYCLE, "built-in motorcycle-side template"),
    ]
    .iter()
    .map(|(json, name)| {
        Template::from_json(json, name).expect("bundled templates are checked by tests")
    })
    .collect()
}

/// Find a template by id or path; the built-in templates are the last
/// resort for their own ids.
pub fn load_template(id_or_path: &str) -> Result<Template, String> {
    match restyle_sdk::paths::find_template(id_or_path) {
        Ok((t, _)) => Ok(t),
        Err(e) => builtins().into_iter().find(|t| t.id == id_or_path).ok_or(e),
    }
}

/// The templates a `template` parameter names, and notes about template
/// files skipped on the way. The value is a comma-separated list of
/// template ids, `.json` paths, or product kinds; a kind stands for every
/// template of that kind on the template path and built in (`car`: the
/// car side view and the pickup). Several templates are all tried and the
/// most confident result kept.
pub fn load_templates(spec: &str) -> Result<(Vec<Template>, Vec<String>), String> {
    let mut out: Vec<Template> = Vec::new();
    let mut notes = Vec::new();
    for item in spec.split(',').map(str::trim).filter(|i| !i.is_empty()) {
        let found = match load_template(item) {
            Ok(t) => vec![t],
            // Ids are reverse-DNS and paths end in `.json`: not kinds.
            Err(e) if item.contains('.') => return Err(e),
            Err(e) => {
                let (on_path, skipped) = restyle_sdk::paths::templates_of_kind(item);
                notes.extend(skipped);
                let mut of_kind: Vec<Template> = on_path.into_iter().map(|(t, _)| t).collect();
                for b in builtins() {
                    if b.kind == item && !of_kind.iter().any(|t| t.id == b.id) {
                        of_kind.push(b);
                    }
                }
                if of_kind.is_empty() {
                    return Err(format!(
                        "`{item}` is neither a template id nor a product kind: {e}"
                    ));
                }
                // The paper's car template first, then by id: stable order,
                // so ties go the same way every run.
                of_kind.sort_by(|a, b| (a.id != CAR_SIDE, &a.id).cmp(&(b.id != CAR_SIDE, &b.id)));
                of_kind
            }
        };
        for t in found {
            if !out.iter().any(|o| o.id == t.id) {
                out.push(t);
            }
        }
    }
    if out.is_empty() {
        return Err("no template named: give an id, a .json path or a product kind".into());
    }
    Ok((out, notes))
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
        ParamSpec::text("template", "Template", DEFAULT_TEMPLATE).doc(
            "template ids on the template path (`restyle templates`), .json paths, or a product \
             kind (every template of that kind), comma-separated; several are all tried and the \
             most confident kept (default `car,motorcycle`: the car side view, the pickup and the \
             motorcycle)",
        ),
    )
    .param(
        ParamSpec::float("min_confidence", "Minimum confidence", 0.25, 0.0, 1.0)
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
    let spec = params.str("template").unwrap_or(DEFAULT_TEMPLATE);
    let (templates, notes) = load_templates(spec)?;
    for n in &notes {
        host.warn(n);
    }
    let mut opts = Options::default();
    if let Some(c) = params.f64("min_confidence") {
        opts.min_confidence = c;
    }
    if let Some(d) = params.str("debug").filter(|d| !d.is_empty()) {
        opts.debug = Some(d.into());
    }
    let mut found = detect_any(&doc.image, &templates, &opts, host);
    for (path, img) in std::mem::take(&mut found.debug_images) {
        doc.add_output_image(&path, img);
    }
    if found.cancelled {
        return Err(restyle_sdk::plugin::Cancelled.into());
    }
    for w in &found.warnings {
        host.warn(w);
    }
    if found.curves.is_empty() {
        // The document says why, so a batch can count it and a script see it.
        let why = if found.warnings.is_empty() {
            "no curves found".to_owned()
        } else {
            found.warnings.join("; ")
        };
        doc.meta.insert("found_nothing".into(), json!(why));
    } else {
        doc.meta.remove("found_nothing");
    }
    let ids: Vec<&str> = found.curves.iter().map(|c| c.id.as_str()).collect();
    doc.curves.retain(|c| !ids.contains(&c.id.as_str()));
    doc.curves.extend(found.curves.iter().cloned());
    let r = |v: f64| (v * 100.0).round() / 100.0;
    doc.meta.insert("template".into(), json!(found.template));
    if let Some(m) = found.margin {
        // How sure the template choice is: a lead under the threshold is
        // said, not hidden (the choice may flip on a slightly different
        // picture).
        doc.meta.insert(
            "template_margin".into(),
            json!((m * 1000.0).round() / 1000.0),
        );
        if m < tuning::TEMPLATE_MARGIN && !found.curves.is_empty() {
            let runner = found.ranking.get(1).map_or("", |r| r.0.as_str());
            let note = format!(
                "template choice is close: {} leads {runner} by {m:.3} (under {}); check the result or name the template",
                found.template,
                tuning::TEMPLATE_MARGIN
            );
            host.warn(&note);
            doc.meta.insert("template_uncertain".into(), json!(note));
        } else {
            doc.meta.remove("template_uncertain");
        }
    }
    if found.ranking.len() > 1 {
        doc.meta.insert(
            "template_ranking".into(),
            json!(
                found
                    .ranking
                    .iter()
                    .map(|(id, c)| json!({"id": id, "fit": (c * 1000.0).round() / 1000.0}))
                    .collect::<Vec<_>>()
            ),
        );
    }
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
        // Front, rear, then any middle axles (front to rear).
        let axles = ["front", "rear"]
            .into_iter()
            .chain(std::iter::repeat("middle"));
        doc.meta.insert(
            "wheels".into(),
            json!(
                found
                    .wheels
                    .iter()
                    .chain(&found.middle_wheels)
                    .zip(axles)
                    .map(
                        |(w, axle)| json!({"cx": r(w.cx), "cy": r(w.cy), "r": r(w.r), "axle": axle})
                    )
                    .collect::<Vec<_>>()
            ),
        );
    }
    if let Some(side) = found.front_is {
        doc.meta.insert("front_is".into(), json!(side));
    }
    if let Some((_, m)) = found.evidence.iter().find(|e| e.0 == "facing_margin") {
        // How much worse the mirror image fitted (relative): near 0, front
        // and rear may be swapped.
        doc.meta
            .insert("facing_margin".into(), json!((m * 1000.0).round() / 1000.0));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_kind_names_every_template_of_it_the_paper_car_first() {
        let (ts, _) = load_templates("car").unwrap();
        let ids: Vec<&str> = ts.iter().map(|t| t.id.as_str()).collect();
        assert_eq!(ids[0], CAR_SIDE, "{ids:?}");
        assert!(ids.contains(&"org.restyle.car-pickup"), "{ids:?}");
        assert!(ts.iter().all(|t| t.kind == "car"));
        // Ids and lists; a template named twice is tried once.
        let (one, _) = load_templates("org.restyle.car-pickup").unwrap();
        assert_eq!(one.len(), 1);
        let (two, _) = load_templates("org.restyle.car-pickup, car").unwrap();
        assert_eq!(two[0].id, "org.restyle.car-pickup");
        assert_eq!(two.len(), ids.len());
    }

    /// A host whose user has pressed Stop.
    struct Stopped;
    impl restyle_sdk::ffi::HostApi for Stopped {
        fn progress(&self, _: f32, _: abi_stable::std_types::RStr<'_>) {}
        fn cancelled(&self) -> bool {
            true
        }
        fn log(&self, _: u8, _: abi_stable::std_types::RStr<'_>) {}
    }

    #[test]
    fn a_cancelled_detection_stops_with_an_error() {
        let img = restyle_sdk::Image::blank(300, 200, restyle_sdk::ColorLayout::Rgb, 8);
        let stopped = Stopped;
        let host = Host::from_ffi(restyle_sdk::ffi::host_ref(&stopped));
        let params = descriptor().resolve([]).unwrap();
        let e = detect_document(Document::new(img), &params, &host).unwrap_err();
        assert!(e.to_string().contains("cancel"), "{e}");
    }

    #[test]
    fn an_unknown_template_or_kind_is_an_error_naming_it() {
        for spec in ["kettle", "org.example.kettle", "missing.json", " , "] {
            let e = load_templates(spec).unwrap_err();
            let name = spec.trim().trim_matches(',').trim();
            assert!(name.is_empty() || e.contains(name), "{spec}: {e}");
        }
    }

    #[test]
    fn the_template_margin_is_reported_and_a_close_one_said() {
        let car = load_template(CAR_SIDE).unwrap();
        let img = crate::detect::tests::drawing_of(&car);
        let params = descriptor().resolve([]).unwrap();
        let doc = detect_document(Document::new(img), &params, &Host::detached()).unwrap();
        let ranking = doc.meta["template_ranking"].as_array().unwrap();
        let c = |k: usize| ranking[k]["fit"].as_f64().unwrap();
        let margin = doc.meta["template_margin"].as_f64().unwrap();
        assert!(
            (margin - (c(0) - c(1))).abs() < 0.002,
            "{margin} vs {ranking:?}"
        );
        assert_eq!(
            doc.meta.contains_key("template_uncertain"),
            margin < tuning::TEMPLATE_MARGIN,
            "{:?}",
            doc.meta
        );
        // One template named: no choice, no margin.
        let one = descriptor()
            .resolve([(
                "template",
                restyle_sdk::descriptor::GivenValue::Text(CAR_SIDE),
            )])
            .unwrap();
        let img = crate::detect::tests::drawing_of(&car);
        let doc = detect_document(Document::new(img), &one, &Host::detached()).unwrap();
        assert!(!doc.meta.contains_key("template_margin"));
    }
}
