//! The preview's map service: the FORWARD map (source → warped) on a mesh
//! over the source image, for a stream of target edits.
//!
//! While a user drags a target curve, the source curves do not move. The
//! constraint positions are therefore fixed points on the source curves
//! (sampled once by arc length), and only their values — the target points
//! at the same normalised arc length — change. The matrix depends only on
//! the positions, so it is factored once in [`ForwardMap::new`] and each
//! [`ForwardMap::update`] is a back-substitution, in single precision. Rasterising the
//! forward-mapped mesh as textured triangles inverts it for display; the
//! final render uses the exact inverse map of [`crate::warp`].

use restyle_sdk::Curve;
use restyle_sdk::geometry::{ArcSample, BezierChain, Point};

use crate::correspondence::at_fraction;
use crate::mesh::Grid;
use crate::solve::{NodeMap, Smoothness, System};

struct Track {
    id: String,
    fixed: bool,
    /// Normalised arc length of each of this curve's constraint points.
    fractions: Vec<f64>,
    /// The constraint values while the curve is not moved (its own points).
    rest: Vec<Point>,
}

/// A factored forward map for fixed source curves.
pub struct ForwardMap {
    system: System,
    tracks: Vec<Track>,
}

fn fractions(samples: &[ArcSample]) -> Vec<f64> {
    let total = samples.last().map_or(0.0, |s| s.arc);
    samples
        .iter()
        .map(|s| if total > 0.0 { s.arc / total } else { 0.0 })
        .collect()
}

impl ForwardMap {
    /// Factor the forward map for these source curves on a
    /// `width × height` image.
    pub fn new(
        curves: &[Curve],
        width: f64,
        height: f64,
        mesh_step: f64,
        smoothness: Smoothness,
        arc_step: f64,
    ) -> Result<Self, String> {
        let mut tracks = Vec::new();
        let mut positions = Vec::new();
        for c in curves {
            c.validate().map_err(|e| e.to_string())?;
            let samples = c.source.sample_by_arc_step(arc_step);
            let inside = |p: Point| p.x >= 0.0 && p.y >= 0.0 && p.x <= width && p.y <= height;
            let (pos, fr): (Vec<Point>, Vec<f64>) = samples
                .iter()
                .zip(fractions(&samples))
                .filter(|(s, _)| inside(s.point))
                .map(|(s, f)| (s.point, f))
                .unzip();
            positions.extend(pos.iter().copied());
            tracks.push(Track {
                id: c.id.clone(),
                fixed: c.fixed,
                fractions: fr,
                rest: pos,
            });
        }
        let grid = Grid::around(width, height, mesh_step, &positions);
        crate::warp::check_mesh(grid.len(), width, height, mesh_step)?;
        // The drag loop re-solves in single precision without refinement
        // (0.02–0.20 px from the refined map on the benchmark scenes,
        // `warp-bench resolve`): this map is for display; the final render
        // solves the inverse map to double precision. The harmonic factor
        // is single already; the bi-Laplacian's gets a single copy.
        let mut system = System::factor(grid, &positions, smoothness)?;
        system.keep_single();
        Ok(Self { system, tracks })
    }

    /// The mesh the map lives on.
    pub fn grid(&self) -> &Grid {
        self.system.grid()
    }

    /// Forward map at every node for new targets (`(curve id, target)`);
    /// curves not named, and fixed curves, stay where they are.
    pub fn update(&self, targets: &[(String, BezierChain)]) -> Result<NodeMap, String> {
        let mut values = Vec::new();
        for t in &self.tracks {
            let target = if t.fixed {
                None
            } else {
                targets.iter().find(|(id, _)| *id == t.id).map(|(_, c)| c)
            };
            match target {
                None => values.extend_from_slice(&t.rest),
                Some(c) => {
                    c.validate()
                        .map_err(|e| format!("target of curve \"{}\": {e}", t.id))?;
                    let table = c.sample_by_arc_step(0.5);
                    values.extend(t.fractions.iter().map(|&u| at_fraction(c, &table, u)));
                }
            }
        }
        Ok(self.system.solve_single(&values))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(pts: &[(f64, f64)]) -> BezierChain {
        BezierChain::new(pts.iter().map(|&(x, y)| Point::new(x, y)).collect()).unwrap()
    }

    #[test]
    fn forward_map_sends_source_curve_to_target_and_matches_a_fresh_solve() {
        let src = chain(&[(20.0, 50.0), (60.0, 50.0), (100.0, 50.0), (140.0, 50.0)]);
        let curves = vec![Curve::new("a", src.clone())];
        let fm = ForwardMap::new(&curves, 160.0, 100.0, 4.0, Smoothness::Harmonic, 0.5).unwrap();
        for lift in [5.0, 12.0, 20.0] {
            let tgt = chain(&[
                (20.0, 50.0),
                (60.0, 50.0 - lift),
                (100.0, 50.0 - lift),
                (140.0, 50.0),
            ]);
            let map = fm.update(&[("a".into(), tgt.clone())]).unwrap();
            // Points of the source curve land on the target curve.
            let mid = map.eval(src.eval(0.5));
            assert!(mid.distance(tgt.eval(0.5)) < 0.05, "{mid:?}");
            let fresh = ForwardMap::new(&curves, 160.0, 100.0, 4.0, Smoothness::Harmonic, 0.5)
                .unwrap()
                .update(&[("a".into(), tgt)])
                .unwrap();
            for (p, q) in map.values.iter().zip(&fresh.values) {
                assert!(p.distance(*q) < 1e-9);
            }
        }
    }
}
