//! # restyle-warp
//!
//! The `warp` filter (paper §3): moves the document's pixels so every source
//! curve lands on its target curve, while unchanged and fixed curves and the
//! image border stay where they are. Afterwards each curve's `source`
//! becomes its `target`, so a chain can warp again.
//!
//! The engine is the [`restyle_warp_solver`] library (pairs, mesh, solve,
//! resample, preview maps), re-exported here under the same module names;
//! this crate adds the filter's descriptor, the [`WarpPlugin`] that is
//! exported, and the preview map service handed to the host. The solver is
//! a crate of its own so other plugins (`sketch`) can link it: a library
//! that exports a plugin cannot be linked into another plugin.

pub use restyle_warp_solver::{
    backsolve, correspondence, mesh, paper, preview, resample, scene, solve, warp,
};

#[cfg(test)]
mod tests;

use restyle_sdk::plugin::{MapService, NodeValues};
use restyle_sdk::{Curve, Document, Error, FilterDescriptor, Host, ParamSpec, Params, Plugin};

pub use warp::{Options, Report, Solver, warp_document};

/// The `warp` descriptor.
pub fn descriptor() -> FilterDescriptor {
    FilterDescriptor::new(
        "warp",
        "Curve-driven warp",
        "Moves the pixels so each source curve lands on its target curve (paper §3). Unchanged \
         and fixed curves and the image border stay put; fixed curves around a region keep the \
         deformation inside it. Afterwards each curve's source becomes its target. Fold-overs \
         are counted in meta.folds. Use smoothness=biharmonic when a curve is dragged far and \
         the harmonic map kinks or folds.",
    )
    .param(
        ParamSpec::choice(
            "solver",
            "Solver",
            "restyle",
            &[
                ("restyle", "Sub-pixel constraints, sparse Cholesky"),
                (
                    "paper",
                    "The paper's scheme: node-snapped constraints, banded LU",
                ),
            ],
        )
        .doc("restyle is faster and more faithful; paper is the reference for comparisons."),
    )
    .param(
        ParamSpec::choice(
            "smoothness",
            "Smoothness",
            "harmonic",
            &[
                (
                    "harmonic",
                    "Harmonic (local; may kink across a moved curve)",
                ),
                (
                    "biharmonic",
                    "Bi-Laplacian (smooth across curves; reaches further)",
                ),
            ],
        )
        .doc("Energy the free mesh nodes minimise (solver=restyle only)."),
    )
    .param(
        ParamSpec::float("mesh_step", "Mesh step", 0.0, 0.0, 64.0)
            .unit("px")
            .ui_range(0.0, 16.0)
            .doc(
                "Spacing r of the regular grid lines. 0 (default): the paper's r = 4 at its \
                 1500-px working size, scaled to the image (4 px up to a 1500-px longer side, \
                 16 px at 6000); a value below 1 is taken as 1.",
            ),
    )
    .param(
        ParamSpec::choice(
            "interpolation",
            "Interpolation",
            "bilinear",
            &[
                ("bilinear", "Bilinear"),
                ("bicubic", "Bicubic (Catmull-Rom)"),
            ],
        )
        .doc("How source pixels are read between samples."),
    )
    .param(
        ParamSpec::float("arc_step", "Curve sampling step", 0.5, 0.05, 2.0)
            .unit("px")
            .doc("Arc length between constraint points along each target curve."),
    )
    .param(
        ParamSpec::choice(
            "joints",
            "Joints",
            "follow",
            &[
                ("follow", "Curves meeting a moved curve follow it"),
                ("pin", "Every curve keeps its own target"),
            ],
        )
        .doc(
            "Curves whose ends meet (within 0.5 px) in the sources: with follow, when one moves \
             its end the others' ends move along with their handles, so lines that met still \
             meet and smooth joints stay smooth; fixed curves never follow. Targets that tear \
             a joint apart are warned about before solving.",
        ),
    )
}

/// The exported plugin.
#[derive(Default)]
pub struct WarpPlugin;

impl Plugin for WarpPlugin {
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
        if filter != "warp" {
            return Err(format!("restyle-warp has no filter \"{filter}\"").into());
        }
        let opts = Options::from_params(params);
        let moving = doc
            .curves
            .iter()
            .any(|c| !c.fixed && c.target.as_ref().is_some_and(|t| *t != c.source));
        if doc.curves.is_empty() {
            host.warn("the document has no curves: nothing to move, the image is copied unchanged (pass --curves FILE, or run detect first)");
        } else if !moving {
            host.warn("no curve has a target that differs from its source: nothing to move, the image is copied unchanged");
        }
        let (doc, report) = warp_document(doc, &opts, host)?;
        if report.fold_cells > 0 {
            let advice = match opts.smoothness {
                solve::Smoothness::Harmonic => "try smoothness=biharmonic or a smaller edit",
                solve::Smoothness::Biharmonic => {
                    "try a smaller edit, smoothness=harmonic (it keeps the map closer to the \
                     curves), or pin lines near the fold"
                }
            };
            host.warn(&format!(
                "the map folds over in {} mesh cells (~{:.0} px); {advice}",
                report.fold_cells, report.fold_pixels
            ));
        }
        for w in &report.warnings {
            host.warn(w);
        }
        Ok(doc)
    }

    fn open_map(
        &self,
        filter: &str,
        width: u32,
        height: u32,
        curves: &[Curve],
        params: &Params,
    ) -> Result<Box<dyn MapService>, Error> {
        if filter != "warp" {
            return Err(format!("restyle-warp has no filter \"{filter}\"").into());
        }
        let o = Options::from_params(params);
        let map = preview::ForwardMap::new(
            curves,
            width as f64,
            height as f64,
            o.step_for(width as f64, height as f64)?,
            o.smoothness,
            o.arc_step,
        )?;
        Ok(Box::new(Preview(map)))
    }
}

/// The map service handed to the host's preview.
struct Preview(preview::ForwardMap);

impl MapService for Preview {
    fn update(&self, curves: &[Curve]) -> Result<NodeValues, Error> {
        let targets: Vec<_> = curves
            .iter()
            .filter_map(|c| c.target.clone().map(|t| (c.id.clone(), t)))
            .collect();
        let map = self.0.update(&targets)?;
        Ok(NodeValues {
            xs: map.grid.xs,
            ys: map.grid.ys,
            values: map.values,
        })
    }
}

restyle_sdk::export_plugin!(WarpPlugin);
