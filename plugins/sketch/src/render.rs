//! The sketch rendering of one document, stage by stage (paper §4.2):
//! match the curves, fit the global map, warp what is left, cut out the
//! silhouette, compose.

use restyle_sdk::{Curve, Document, Error, Host, Point};
use restyle_warp_solver::correspondence::Pair;
use restyle_warp_solver::resample::count_folds;
use restyle_warp_solver::solve::{NodeMap, Smoothness};
use restyle_warp_solver::warp::{Options as WarpOptions, build_pairs, inverse_map};
use serde_json::json;

use crate::compose::{Layers, Lines, compose};
use crate::fit::{Affine, Model, fit, residual, sample_pairs};
use crate::matching::{Matched, match_curves};
use crate::silhouette::{self, Source};

/// The name of the sketch input in `doc.aux` (and on the command line).
pub const INPUT: &str = "sketch";

/// Fewer matched curves than this cannot pin the rendering to the sketch.
pub const MIN_MATCHED: usize = 3;

/// Resolved parameters.
#[derive(Clone, Debug)]
pub struct Options {
    /// The global map's model.
    pub fit: Model,
    /// How the sketch's lines are kept.
    pub lines: Lines,
    /// The warp's energy.
    pub smoothness: Smoothness,
    /// Width of the silhouette's soft edge, px.
    pub feather: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            fit: Model::Similarity,
            lines: Lines::Multiply,
            smoothness: Smoothness::Harmonic,
            feather: 1.5,
        }
    }
}

/// Dress the sketch of `doc.aux["sketch"]` in the rendering `doc`.
pub fn render(doc: Document, opts: &Options, host: &Host<'_>) -> Result<Document, Error> {
    let Some(sketch) = doc.aux(INPUT) else {
        return Err(format!(
            "no \"{INPUT}\" input: give {INPUT}=SKETCH.png {INPUT}_curves=SKETCH.curves.json"
        )
        .into());
    };
    let Some(sketch_image) = &sketch.image else {
        return Err(format!("the \"{INPUT}\" input has no image").into());
    };
    if sketch.curves.is_empty() {
        return Err(format!(
            "the sketch has no curves: give {INPUT}_curves=FILE (detect run on the sketch, \
             adjusted by hand)"
        )
        .into());
    }
    if doc.curves.is_empty() {
        return Err(
            "the rendering has no curves: give --curves FILE, or run detect on it first".into(),
        );
    }
    for c in doc.curves.iter().chain(&sketch.curves) {
        c.validate().map_err(|e| e.to_string())?;
    }
    let (ws, hs) = (sketch_image.width() as f64, sketch_image.height() as f64);
    host.progress(0.0, "matching curves");
    let matching = match_curves(&doc.curves, &sketch.curves);
    if matching.matched.len() < MIN_MATCHED {
        let have: Vec<&str> = matching.matched.iter().map(|m| m.label.as_str()).collect();
        return Err(format!(
            "only {} curve label(s) are in both the rendering and the sketch ({}); at least \
             {MIN_MATCHED} are needed. Missing in the sketch: {}; missing in the rendering: {}",
            have.len(),
            list(&have),
            list(&matching.only_rendering),
            list(&matching.only_sketch),
        )
        .into());
    }
    for m in &matching.matched {
        if !m.sketch.bounding_box().meets_image(ws, hs) {
            return Err(format!(
                "the sketch's curve \"{}\" lies wholly outside the {ws}×{hs} sketch: these \
                 curves do not belong to it",
                m.label
            )
            .into());
        }
    }
    for label in &matching.only_rendering {
        host.info(&format!(
            "the rendering's curve \"{label}\" has no curve of that label in the sketch: ignored"
        ));
    }
    for label in &matching.only_sketch {
        host.info(&format!(
            "the sketch's curve \"{label}\" has no curve of that label in the rendering: ignored"
        ));
    }

    // 1. The global map, rendering → sketch.
    let samples = sample_pairs(&matching.matched);
    let global = fit(&samples, opts.fit).map_err(|e| format!("global fit: {e}"))?;
    let fit_residual = residual(&samples, &global);
    let back = global.inverse().expect("fit refuses singular maps");
    host.check_cancelled()?;

    // 2. The warp of what is left, in sketch space: the rendering's curves,
    //    mapped globally, are sources; the sketch's curves their targets.
    host.progress(0.1, "solving the map");
    let curves: Vec<Curve> = matching
        .matched
        .iter()
        .map(|m| {
            let mut c = Curve::new(m.label.clone(), global.apply_chain(&m.rendering));
            c.target = Some(m.sketch.clone());
            c
        })
        .collect();
    let wopts = WarpOptions {
        smoothness: opts.smoothness,
        ..WarpOptions::default()
    };
    let (mut pairs, warnings) = build_pairs(&curves, ws, hs, &wopts)?;
    for w in &warnings {
        host.warn(w);
    }
    // Wheels both curves files know (`detect`'s meta.wheels, by axle): each
    // rendering tyre's outline lands on the sketch's, so the rendering's
    // wheels fill the sketch's wheels.
    let wheel_pairs = wheel_pairs(&doc.meta, &sketch.meta, &global);
    for (_, ps) in &wheel_pairs {
        pairs.extend(
            ps.iter()
                .filter(|p| (0.0..=ws).contains(&p.target.x) && (0.0..=hs).contains(&p.target.y)),
        );
    }
    let mut map = inverse_map(&pairs, ws, hs, &wopts)?;
    let (fold_cells, _) = count_folds(&map);
    if fold_cells > 0 {
        host.warn(&format!(
            "the map folds over in {fold_cells} mesh cells: the sketch's curves cross or \
             turn where the rendering's do not; try smoothness=biharmonic or fit=affine"
        ));
    }
    // Sketch → globally mapped rendering, then back into the rendering:
    // the inverse global map is affine, so applying it at the nodes is
    // exact for the bilinear map between them.
    for v in &mut map.values {
        *v = back.apply(*v);
    }
    host.check_cancelled()?;

    // 3. The silhouette.
    host.progress(0.5, "cutting out the silhouette");
    let (w, h) = (
        sketch_image.width() as usize,
        sketch_image.height() as usize,
    );
    let (mask, source) = if doc.image.layout().has_alpha() {
        (None, Source::Alpha)
    } else {
        // Every sketch curve bounds the product, matched or not.
        let wheels = wheels(&sketch.meta);
        let chains: Vec<_> = sketch
            .curves
            .iter()
            .map(|c| c.target_or_source().clone())
            .collect();
        let (mask, source) = silhouette::from_curves(&chains, &wheels, w, h, opts.feather);
        (Some(mask), source)
    };
    host.check_cancelled()?;

    // 4. The pixels.
    host.progress(0.6, "composing");
    let image = compose(&Layers {
        rendering: &doc.image,
        sketch: sketch_image,
        map: &map,
        silhouette: mask.as_ref(),
        lines: opts.lines,
    });
    let mut per_curve: Vec<(String, f64)> = matching
        .matched
        .iter()
        .map(|m| m.label.clone())
        .zip(largest_distance(&matching.matched, &map, &global))
        .collect();
    for (axle, ps) in &wheel_pairs {
        let worst = ps
            .iter()
            .step_by(4)
            .map(|p| global.apply(map.eval(p.target)).distance(p.source))
            .fold(0.0, f64::max);
        per_curve.push((format!("wheel_{axle}"), worst));
    }
    let worst = per_curve.iter().map(|(_, d)| *d).fold(0.0, f64::max);

    let mut meta = sketch.meta.clone();
    meta.insert(
        "sketch".into(),
        json!({
            "fit": {
                "model": match opts.fit { Model::Similarity => "similarity", Model::Affine => "affine" },
                "scale": round(global.scale(), 1e4),
                "mirrored": global.mirrored(),
                "rotation_deg": round(global.rotation_deg(), 1e3),
                "shift": [round(global.t.x, 1e2), round(global.t.y, 1e2)],
                "matrix": [[round(global.m[0][0], 1e5), round(global.m[0][1], 1e5)],
                           [round(global.m[1][0], 1e5), round(global.m[1][1], 1e5)]],
                "residual_px": round(fit_residual, 1e2),
            },
            "max_curve_distance_px": round(worst, 1e3),
            "curve_distance_px": per_curve.iter()
                .map(|(l, d)| (l.clone(), json!(round(*d, 1e3))))
                .collect::<serde_json::Map<_, _>>(),
            "wheels": wheel_pairs.iter().map(|(a, _)| a.clone()).collect::<Vec<_>>(),
            "matched": matching.matched.iter().map(|m| m.label.clone()).collect::<Vec<_>>(),
            "unmatched_rendering": matching.only_rendering,
            "unmatched_sketch": matching.only_sketch,
            "silhouette": source.name(),
            "silhouette_fill": mask.as_ref().map(|m| round(m.fill, 1e3)),
            "folds": fold_cells,
            "warnings": warnings,
        }),
    );
    // The result is in the sketch's frame: its curves are the sketch's.
    let curves = sketch
        .curves
        .iter()
        .map(|c| {
            let mut c = c.clone();
            c.source = c.target.take().unwrap_or(c.source);
            c
        })
        .collect();
    host.progress(1.0, "done");
    Ok(Document {
        image,
        curves,
        meta,
        aux: Vec::new(),
        extra: doc.extra,
    })
}

fn list<S: AsRef<str>>(v: &[S]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.iter().map(|s| s.as_ref()).collect::<Vec<_>>().join(", ")
    }
}

fn round(v: f64, k: f64) -> f64 {
    (v * k).round() / k
}

type Meta = serde_json::Map<String, serde_json::Value>;

/// Wheels `detect` wrote: `meta.wheels = [{cx, cy, r, axle}, ...]`, with
/// their axle (`front`, `rear`, `middle`; empty when not said).
fn axles(meta: &Meta) -> Vec<(String, Point, f64)> {
    let Some(list) = meta.get("wheels").and_then(|w| w.as_array()) else {
        return Vec::new();
    };
    list.iter()
        .filter_map(|w| {
            let f = |k: &str| w.get(k).and_then(|v| v.as_f64()).filter(|v| v.is_finite());
            let (r, cx, cy) = (f("r")?, f("cx")?, f("cy")?);
            let axle = w.get("axle").and_then(|a| a.as_str()).unwrap_or("");
            (r > 0.0).then(|| (axle.to_owned(), Point::new(cx, cy), r))
        })
        .collect()
}

/// The sketch's wheel discs, for the silhouette.
fn wheels(meta: &Meta) -> Vec<(Point, f64)> {
    axles(meta).into_iter().map(|(_, c, r)| (c, r)).collect()
}

/// Points on each tyre outline both pictures report for the same axle
/// (front and rear; middle axles are not told apart): the source is the
/// rendering's tyre point, mapped globally; the target the sketch's tyre
/// point in the same direction from its centre. Spaced about every half
/// sketch pixel, as curve points are.
fn wheel_pairs(rendering: &Meta, sketch: &Meta, global: &Affine) -> Vec<(String, Vec<Pair>)> {
    let theirs = axles(sketch);
    let mut out = Vec::new();
    for (axle, c, r) in axles(rendering) {
        if axle != "front" && axle != "rear" {
            continue;
        }
        let Some((_, cs, rs)) = theirs.iter().find(|(a, _, _)| *a == axle) else {
            continue;
        };
        let centre = global.apply(c);
        let n = ((std::f64::consts::TAU * rs / 0.5).ceil() as usize).clamp(16, 20_000);
        let pairs = (0..n)
            .filter_map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                let source = global.apply(c + Point::new(a.cos(), a.sin()) * r);
                let d = source - centre;
                let len = d.norm();
                (len > 1e-9).then(|| Pair {
                    target: *cs + d * (rs / len),
                    source,
                })
            })
            .collect();
        out.push((axle, pairs));
    }
    out
}

/// Per matched curve, the largest distance in sketch pixels between where
/// the rendering's point lands and where it should: the final map sends a
/// sketch curve's point to a rendering point; mapped globally, that must be
/// the globally mapped rendering curve's point of the same normalised arc
/// length (the pairing the warp solved for). Measured in the sketch's
/// frame, so an affine fit's stretch does not bias it.
fn largest_distance(matched: &[Matched], map: &NodeMap, global: &Affine) -> Vec<f64> {
    let mut out = Vec::new();
    for m in matched {
        let mut worst = 0.0f64;
        let mapped = global.apply_chain(&m.rendering);
        let ss = m.sketch.sample_by_arc_step(0.5);
        let rs = mapped.sample_by_arc_step(0.5);
        let total = ss.last().map_or(0.0, |s| s.arc);
        for s in ss.iter().step_by(4) {
            let u = if total > 0.0 { s.arc / total } else { 0.0 };
            let want = mapped.at_arc_fraction(&rs, u);
            let got = global.apply(map.eval(s.point));
            worst = worst.max(got.distance(want));
        }
        out.push(worst);
    }
    out
}
