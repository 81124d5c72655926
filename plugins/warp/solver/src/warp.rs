//! The whole warp of a document: curves → pairs → inverse map → pixels.

use std::time::Instant;

use restyle_sdk::geometry::{BezierChain, Point};
use restyle_sdk::{Curve, Document, Error, Host, Params};
use serde_json::json;

use crate::correspondence::{Pair, arc_pairs, paper_pairs};
use crate::mesh::Grid;
use crate::resample::{Interpolation, count_folds, warp_image};
use crate::solve::{NodeMap, Smoothness, System};

/// Which scheme solves the map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solver {
    /// Sub-pixel constraints, sparse Cholesky.
    Restyle,
    /// The paper as written: node-snapped constraints, banded LU.
    Paper,
}

/// Resolved parameters of the warp.
#[derive(Clone, Debug)]
pub struct Options {
    /// Scheme.
    pub solver: Solver,
    /// Energy of the free nodes (Restyle solver).
    pub smoothness: Smoothness,
    /// Grid step r, px; 0 picks it from the image size
    /// ([`Options::step_for`]).
    pub mesh_step: f64,
    /// Resampling filter.
    pub interpolation: Interpolation,
    /// Constraint spacing along target curves, px.
    pub arc_step: f64,
    /// What curves that meet a moved curve do.
    pub joints: Joints,
}

/// What happens at a joint (curve ends that meet in the sources) when one
/// curve there moves and another does not.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Joints {
    /// The other curves' ends follow, with their handles, so lines that met
    /// still meet and smooth joints stay smooth (`restyle_sdk::joints`).
    Follow,
    /// Every curve keeps the target it was given.
    Pin,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            solver: Solver::Restyle,
            smoothness: Smoothness::Harmonic,
            mesh_step: 0.0,
            interpolation: Interpolation::Bilinear,
            arc_step: 0.5,
            joints: Joints::Follow,
        }
    }
}

/// The paper's mesh step, px, at its working width.
pub const PAPER_STEP: f64 = 4.0;
/// The width the paper works at (§2: "images are normalized to ... 1500").
const PAPER_WIDTH: f64 = 1500.0;

impl Options {
    /// The mesh step for a `width × height` image: the one set, or when 0
    /// the paper's r = 4 scaled to the image as the paper's 1500-px working
    /// size would (4 px up to a 1500-px longer side, 16 px at 6000).
    /// Curve fidelity does not depend on it — extra mesh lines follow the
    /// curves whatever the step — so a large photo keeps the map of its
    /// 1500-px version at a fraction of the cost. `solver=paper` keeps 4.
    pub fn step_for(&self, width: f64, height: f64) -> Result<f64, String> {
        let r = self.mesh_step;
        if r == 0.0 {
            return Ok(match self.solver {
                Solver::Paper => PAPER_STEP,
                Solver::Restyle => PAPER_STEP * (width.max(height) / PAPER_WIDTH).max(1.0),
            });
        }
        if !(r.is_finite() && r > 0.0) {
            return Err(format!(
                "mesh_step must be 0 (automatic) or positive, got {r}"
            ));
        }
        // Finer than a pixel buys nothing (the map is bilinear per pixel)
        // and costs a mesh of 4× the pixels: below 1 means 1.
        Ok(r.max(1.0))
    }

    /// From the filter's checked parameters.
    pub fn from_params(p: &Params) -> Self {
        let d = Self::default();
        Self {
            solver: match p.str("solver") {
                Some("paper") => Solver::Paper,
                _ => Solver::Restyle,
            },
            smoothness: match p.str("smoothness") {
                Some("biharmonic") => Smoothness::Biharmonic,
                _ => Smoothness::Harmonic,
            },
            mesh_step: p.f64("mesh_step").unwrap_or(d.mesh_step),
            interpolation: match p.str("interpolation") {
                Some("bicubic") => Interpolation::Bicubic,
                _ => Interpolation::Bilinear,
            },
            arc_step: p.f64("arc_step").unwrap_or(d.arc_step),
            joints: match p.str("joints") {
                Some("pin") => Joints::Pin,
                _ => Joints::Follow,
            },
        }
    }
}

/// What a warp did, also written to `meta`.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Mesh cells whose map folds over.
    pub fold_cells: usize,
    /// Pixel area of those cells.
    pub fold_pixels: f64,
    /// Constraint pairs used.
    pub pairs: usize,
    /// Grid size (columns, rows).
    pub grid: (usize, usize),
    /// Milliseconds spent solving the map.
    pub solve_ms: f64,
    /// Milliseconds spent resampling.
    pub resample_ms: f64,
    /// Things the user should know (ignored curves, crossings).
    pub warnings: Vec<String>,
}

fn zero_length(c: &BezierChain) -> bool {
    c.arc_length() < 1e-6
}

/// The (target → source) pairs of every curve, with warnings for curves
/// left out. Errors name the curve.
pub fn build_pairs(
    curves: &[Curve],
    width: f64,
    height: f64,
    opts: &Options,
) -> Result<(Vec<Pair>, Vec<String>), String> {
    let mut pairs = Vec::new();
    let mut warnings = Vec::new();
    for c in curves {
        c.validate().map_err(|e| e.to_string())?;
        // A fixed curve is pinned whatever its target says.
        let target = if c.fixed {
            &c.source
        } else {
            c.target_or_source()
        };
        if c.fixed && c.target.as_ref().is_some_and(|t| t != &c.source) {
            warnings.push(format!(
                "curve \"{}\" is fixed: its target is ignored",
                c.id
            ));
        }
        if !c.source.bounding_box().meets_image(width, height)
            && !target.bounding_box().meets_image(width, height)
        {
            warnings.push(format!(
                "curve \"{}\" lies wholly outside the {width}×{height} image: ignored",
                c.id
            ));
            continue;
        }
        match (zero_length(&c.source), zero_length(target)) {
            // A zero-length curve is a point handle: one pair.
            (true, true) => pairs.push(Pair {
                target: target.start(),
                source: c.source.start(),
            }),
            (true, false) => {
                return Err(format!(
                    "curve \"{}\": source has zero length but target does not; a point cannot be stretched into a curve",
                    c.id
                ));
            }
            (false, true) => {
                return Err(format!(
                    "curve \"{}\": target has zero length; a curve cannot be collapsed to a point",
                    c.id
                ));
            }
            (false, false) => {
                let p = match opts.solver {
                    Solver::Restyle => arc_pairs(&c.source, target, opts.arc_step),
                    Solver::Paper => paper_pairs(&c.source, target, opts.arc_step.max(1.0)),
                };
                pairs.extend(p);
            }
        }
    }
    let before = pairs.len();
    pairs.retain(|p| {
        p.target.x >= 0.0 && p.target.y >= 0.0 && p.target.x <= width && p.target.y <= height
    });
    if pairs.len() < before {
        warnings.push(format!(
            "{} curve points outside the image were left out",
            before - pairs.len()
        ));
    }
    if let Some(w) = crossing_warning(curves) {
        warnings.push(w);
    }
    Ok((pairs, warnings))
}

/// A warning if two moved target curves cross away from shared endpoints:
/// the map is then a compromise there and usually folds.
fn crossing_warning(curves: &[Curve]) -> Option<String> {
    let moving: Vec<(&str, Vec<Point>)> = curves
        .iter()
        .filter(|c| !c.fixed && c.target.is_some())
        .map(|c| {
            let t = c.target_or_source();
            (
                c.id.as_str(),
                t.sample_by_arc_step(2.0).iter().map(|s| s.point).collect(),
            )
        })
        .collect();
    let seg_cross = |a: Point, b: Point, c: Point, d: Point| -> bool {
        let cr =
            |o: Point, p: Point, q: Point| (p.x - o.x) * (q.y - o.y) - (p.y - o.y) * (q.x - o.x);
        let (d1, d2) = (cr(c, d, a), cr(c, d, b));
        let (d3, d4) = (cr(a, b, c), cr(a, b, d));
        d1 * d2 < 0.0 && d3 * d4 < 0.0
    };
    for (k, (ida, pa)) in moving.iter().enumerate() {
        for (idb, pb) in &moving[k + 1..] {
            let ends = [pb[0], pb[pb.len() - 1]];
            for sa in pa.windows(2) {
                for sb in pb.windows(2) {
                    let near_end = ends.iter().any(|e| e.distance(sa[0]) < 3.0);
                    if !near_end && seg_cross(sa[0], sa[1], sb[0], sb[1]) {
                        return Some(format!(
                            "targets of curves \"{ida}\" and \"{idb}\" cross near ({:.0}, {:.0}): the map is a compromise there and may fold",
                            sa[0].x, sa[0].y
                        ));
                    }
                }
            }
        }
    }
    None
}

/// Most mesh nodes a map is solved on. The bi-Laplacian factor of a
/// 2-million-node mesh takes about 5 GB (15 GB was measured for 6 million:
/// `mesh_step=2` on a 24-megapixel picture); the default step keeps a
/// 6000-px picture near 100 000 nodes.
pub const MAX_MESH_NODES: usize = 2_000_000;

pub(crate) fn check_mesh(nodes: usize, width: f64, height: f64, step: f64) -> Result<(), String> {
    if nodes > MAX_MESH_NODES {
        return Err(format!(
            "the mesh would have {nodes} nodes ({width}×{height} px at mesh_step {step}); at \
             most {MAX_MESH_NODES} are solved: use a larger mesh_step (0 picks one for the size)"
        ));
    }
    Ok(())
}

/// The inverse map (output → source) for these pairs.
pub fn inverse_map(
    pairs: &[Pair],
    width: f64,
    height: f64,
    opts: &Options,
) -> Result<NodeMap, String> {
    let step = opts.step_for(width, height)?;
    match opts.solver {
        Solver::Paper => {
            let nodes =
                ((width / step).ceil() as usize + 1) * ((height / step).ceil() as usize + 1);
            check_mesh(nodes, width, height, step)?;
            crate::paper::paper_map(width, height, step, pairs)
        }
        Solver::Restyle => {
            let positions: Vec<Point> = pairs.iter().map(|p| p.target).collect();
            let grid = Grid::around(width, height, step, &positions);
            check_mesh(grid.len(), width, height, step)?;
            let values: Vec<Point> = pairs.iter().map(|p| p.source).collect();
            Ok(System::factor(grid, &positions, opts.smoothness)?.solve(&values))
        }
    }
}

/// Warp a document; returns it with `source := target` and meta filled.
pub fn warp_document(
    mut doc: Document,
    opts: &Options,
    host: &Host<'_>,
) -> Result<(Document, Report), Error> {
    let (w, h) = (doc.image.width() as f64, doc.image.height() as f64);
    host.progress(0.0, "pairing curves");
    if opts.joints == Joints::Follow {
        let n = restyle_sdk::joints::follow_targets(&mut doc.curves);
        if n > 0 {
            host.info(&format!(
                "{n} curve(s) meeting a moved curve follow it (joints=follow)"
            ));
        }
    }
    // Said before the solve: a torn joint is the user's to fix, and the
    // solve may take a while.
    let mut torn = Vec::new();
    for (a, b, d) in restyle_sdk::joints::disagreements(&doc.curves) {
        let w = format!(
            "curves \"{a}\" and \"{b}\" meet in their sources but their targets are {d:.1} px \
             apart there: the picture tears or folds at that joint{}",
            match opts.joints {
                Joints::Pin => " (joints=follow moves the other curve's end along)",
                Joints::Follow => " (a fixed curve, or both curves moved that end differently)",
            }
        );
        host.warn(&w);
        torn.push(w);
    }
    let (pairs, warnings) = build_pairs(&doc.curves, w, h, opts)?;
    host.check_cancelled()?;
    let t0 = Instant::now();
    host.progress(0.1, "solving the map");
    let map = inverse_map(&pairs, w, h, opts)?;
    let solve_ms = t0.elapsed().as_secs_f64() * 1e3;
    host.check_cancelled()?;
    let (fold_cells, fold_pixels) = count_folds(&map);
    host.progress(0.6, "resampling");
    let t1 = Instant::now();
    doc.image = warp_image(&doc.image, &map, opts.interpolation);
    let resample_ms = t1.elapsed().as_secs_f64() * 1e3;
    for c in &mut doc.curves {
        if let Some(t) = c.target.take()
            && !c.fixed
        {
            c.source = t;
        }
    }
    let report = Report {
        fold_cells,
        fold_pixels,
        pairs: pairs.len(),
        grid: (map.grid.nx(), map.grid.ny()),
        solve_ms,
        resample_ms,
        warnings,
    };
    let all_warnings: Vec<&String> = torn.iter().chain(&report.warnings).collect();
    doc.meta.insert(
        "folds".into(),
        json!({"cells": report.fold_cells, "pixels": report.fold_pixels.round()}),
    );
    doc.meta.insert(
        "warp".into(),
        json!({
            "solver": match opts.solver { Solver::Restyle => "restyle", Solver::Paper => "paper" },
            "grid": [report.grid.0, report.grid.1],
            "constraints": report.pairs,
            "solve_ms": (report.solve_ms * 10.0).round() / 10.0,
            "resample_ms": (report.resample_ms * 10.0).round() / 10.0,
            "warnings": all_warnings,
        }),
    );
    host.progress(1.0, "warped");
    Ok((doc, report))
}
