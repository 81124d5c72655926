//! The live preview mesh: a spade constrained Delaunay triangulation of
//! the picture, built once per set of source curves, whose vertices the
//! warp's forward map moves while the user drags.
//!
//! The source curves, sampled finely, are constraint edges; a coarse
//! lattice and the image border fill the rest; spade refines it to bounded
//! angles. A vertex on a curve remembers which curve and at which
//! normalised arc length, and is placed *exactly* on that curve's target
//! (the warp pairs points by arc length too), so every line lands on its
//! target in the preview. Every other vertex moves bilinearly in the map
//! service's node values. The mesh's size follows the curves, not the
//! pixel count: a 24 MP picture gets a coarser lattice, not more triangles.

use restyle_sdk::Curve;
use restyle_sdk::geometry::{ArcSample, BezierChain, Point};
use restyle_sdk::plugin::NodeValues;
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, HasPosition, Point2, RefinementParameters,
    Triangulation,
};

/// Lattice cells across the longer image side (the rest is refinement).
pub const LATTICE_CELLS: f64 = 48.0;
/// Curve samples at most this many px apart (at least this many per
/// lattice cell along a curve: fine enough that a chord stays within a
/// fraction of a pixel of a gently bent line).
pub const CURVE_SAMPLES_PER_CELL: f64 = 6.0;
/// Smallest triangle angle asked of the refinement (spade may not
/// terminate above 30°).
pub const MIN_ANGLE_DEG: f64 = 22.0;
/// Vertices the refinement may add, so a pathological curve set cannot
/// blow the mesh up (24 MP stays under 100 k triangles).
pub const MAX_ADDED_VERTICES: usize = 30_000;

/// Where a vertex is tied to a curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OnCurve {
    /// Index of the curve in the list the mesh was built from.
    pub curve: usize,
    /// Normalised arc length along its source, in `[0, 1]`.
    pub fraction: f64,
}

#[derive(Clone, Copy, Debug)]
struct Vertex {
    pos: Point2<f64>,
    on: Option<OnCurve>,
}

impl From<Point2<f64>> for Vertex {
    fn from(pos: Point2<f64>) -> Self {
        Self { pos, on: None }
    }
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.pos
    }
}

/// A triangulated picture, ready to be warped.
#[derive(Clone, Debug)]
pub struct PreviewMesh {
    /// Image size the mesh covers.
    pub width: f64,
    /// Image height.
    pub height: f64,
    /// Vertex positions in the source picture (also the texture
    /// coordinates, divided by the size).
    pub source: Vec<Point>,
    /// The curve a vertex lies on, if any.
    pub on_curve: Vec<Option<OnCurve>>,
    /// Triangles as vertex indices, counter-clockwise in image coordinates
    /// (y down), i.e. positive [`signed_area`].
    pub triangles: Vec<[u32; 3]>,
    /// Constraint edges (curve chords) as vertex index pairs.
    pub constraints: Vec<[u32; 2]>,
    /// Curve chords left out because they crossed another curve's (curves
    /// that cross are not split: the crossing chord is skipped).
    pub skipped_constraints: usize,
    /// Whether refinement reached the angle bound within its vertex cap.
    pub refined: bool,
    /// Bilinear weights of each vertex in the last node grid.
    cache: Option<GridCache>,
}

#[derive(Clone, Debug)]
struct GridCache {
    shape: (usize, usize, u64),
    /// Per vertex: node index of the cell's top-left and weights (fx, fy).
    cells: Vec<(usize, f64, f64)>,
}

/// Twice the signed area of a triangle (positive when counter-clockwise in
/// y-down image coordinates as spade gives them).
pub fn signed_area(a: Point, b: Point, c: Point) -> f64 {
    (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
}

/// Arc samples this far apart place a vertex on its target within far
/// less than 0.01 px (the parameter is interpolated between samples, then
/// evaluated on the curve).
const TABLE_STEP: f64 = 2.0;

/// The map service's grid for the preview: at most this many nodes across
/// the longer side (the full warp's own grid may be finer).
pub const PREVIEW_NODES_ACROSS: f64 = 200.0;

/// The warp parameters the preview's map session is opened with: the
/// chain's warp settings, with a grid no finer than
/// [`PREVIEW_NODES_ACROSS`] nodes across and the coarsest curve sampling.
/// The preview needs no more: its vertices on curves are put on the
/// targets exactly, the rest are bilinear in these nodes (and
/// `preview-bench` reports how far that is from the full-quality map).
pub fn preview_params(full: &restyle_sdk::Params, width: u32, height: u32) -> restyle_sdk::Params {
    let longest = width.max(height) as f64;
    let given = full.f64("mesh_step").unwrap_or(0.0);
    // The warp's own automatic step (4 px per 1500 px of picture).
    let auto = 4.0 * (longest / 1500.0).max(1.0);
    let step = if given > 0.0 { given } else { auto }.max(longest / PREVIEW_NODES_ACROSS);
    let mut p = full.clone();
    p.0.insert("mesh_step".into(), serde_json::json!(step.min(64.0)));
    p.0.insert("arc_step".into(), serde_json::json!(2.0));
    p
}

impl PreviewMesh {
    /// Triangulate a `width × height` picture around these curves' sources.
    pub fn build(curves: &[Curve], width: u32, height: u32) -> Self {
        let (w, h) = (width.max(1) as f64, height.max(1) as f64);
        let cell = w.max(h) / LATTICE_CELLS;
        let sample_step = (cell / CURVE_SAMPLES_PER_CELL).max(1.0);
        let inside = |p: Point| p.x >= 0.0 && p.y >= 0.0 && p.x <= w && p.y <= h;

        let mut vertices: Vec<Vertex> = Vec::new();
        let mut edges: Vec<[usize; 2]> = Vec::new();
        for (ci, c) in curves.iter().enumerate() {
            let samples = c.source.sample_by_arc_step(sample_step);
            let total = samples.last().map_or(0.0, |s| s.arc);
            let mut prev: Option<usize> = None;
            for s in &samples {
                if !s.point.is_finite() || !inside(s.point) {
                    prev = None;
                    continue;
                }
                let fraction = if total > 0.0 { s.arc / total } else { 0.0 };
                vertices.push(Vertex {
                    pos: Point2::new(s.point.x, s.point.y),
                    on: Some(OnCurve {
                        curve: ci,
                        fraction,
                    }),
                });
                let k = vertices.len() - 1;
                if let Some(p) = prev {
                    edges.push([p, k]);
                }
                prev = Some(k);
            }
        }
        // The lattice, border included (nx+1 × ny+1 points).
        let nx = (w / cell).ceil().max(1.0) as usize;
        let ny = (h / cell).ceil().max(1.0) as usize;
        for j in 0..=ny {
            for i in 0..=nx {
                let p = Point2::new(w * i as f64 / nx as f64, h * j as f64 / ny as f64);
                vertices.push(Vertex { pos: p, on: None });
            }
        }
        let mut skipped = 0;
        let mut cdt: ConstrainedDelaunayTriangulation<Vertex> =
            ConstrainedDelaunayTriangulation::try_bulk_load_cdt(vertices, edges, |_| skipped += 1)
                .unwrap_or_default();
        let result = cdt.refine(
            RefinementParameters::<f64>::new()
                .keep_constraint_edges()
                .with_angle_limit(AngleLimit::from_deg(MIN_ANGLE_DEG))
                .with_max_allowed_area(cell * cell)
                .with_min_required_area(sample_step * sample_step * 0.25)
                .with_max_additional_vertices(MAX_ADDED_VERTICES),
        );

        let mut source = Vec::with_capacity(cdt.num_vertices());
        let mut on_curve = Vec::with_capacity(cdt.num_vertices());
        for v in cdt.vertices() {
            let p = v.position();
            source.push(Point::new(p.x, p.y));
            on_curve.push(v.data().on);
        }
        let mut constraints = Vec::new();
        for e in cdt.undirected_edges() {
            if e.is_constraint_edge() {
                let [a, b] = e.vertices().map(|v| v.fix().index() as u32);
                constraints.push([a, b]);
            }
        }
        // Refinement splits chords with new vertices that know no curve:
        // walk the chord both ways to the nearest sampled vertices and
        // interpolate their fractions by distance.
        let mut adjacent: Vec<Vec<usize>> = vec![Vec::new(); source.len()];
        for &[a, b] in &constraints {
            adjacent[a as usize].push(b as usize);
            adjacent[b as usize].push(a as usize);
        }
        let known = on_curve.clone();
        for x in 0..source.len() {
            if known[x].is_some() || adjacent[x].len() != 2 {
                continue;
            }
            let walk = |first: usize| -> Option<(OnCurve, f64)> {
                let (mut prev, mut at, mut dist) = (x, first, source[x].distance(source[first]));
                for _ in 0..64 {
                    if let Some(o) = known[at] {
                        return Some((o, dist));
                    }
                    let next = *adjacent[at].iter().find(|&&n| n != prev)?;
                    dist += source[at].distance(source[next]);
                    (prev, at) = (at, next);
                }
                None
            };
            if let (Some((a, da)), Some((b, db))) = (walk(adjacent[x][0]), walk(adjacent[x][1]))
                && a.curve == b.curve
            {
                let f = if da + db > 0.0 { da / (da + db) } else { 0.5 };
                on_curve[x] = Some(OnCurve {
                    curve: a.curve,
                    fraction: a.fraction + (b.fraction - a.fraction) * f,
                });
            }
        }
        let triangles = cdt
            .inner_faces()
            .map(|f| f.vertices().map(|v| v.fix().index() as u32))
            .map(|[a, b, c]| {
                // spade is counter-clockwise with y up; flip to our sense.
                if signed_area(source[a as usize], source[b as usize], source[c as usize]) >= 0.0 {
                    [a, b, c]
                } else {
                    [a, c, b]
                }
            })
            .collect();
        Self {
            width: w,
            height: h,
            source,
            on_curve,
            triangles,
            constraints,
            skipped_constraints: skipped,
            refined: result.refinement_complete,
            cache: None,
        }
    }

    /// Where every vertex goes: exactly onto its curve's target (or source,
    /// for a pinned curve or one without a target) when on a curve,
    /// bilinearly in the map's node values elsewhere. `curves` are the ones
    /// the mesh was built from, in the same order, with their new targets.
    pub fn warp(&mut self, map: &NodeValues, curves: &[Curve]) -> Vec<Point> {
        self.ensure_cache(map);
        let cache = self.cache.as_ref().expect("just built");
        let held: Vec<&BezierChain> = curves
            .iter()
            .map(|c| {
                if c.fixed {
                    &c.source
                } else {
                    c.target_or_source()
                }
            })
            .collect();
        // A curve going nowhere keeps its vertices exactly where they are.
        let still: Vec<bool> = curves
            .iter()
            .zip(&held)
            .map(|(c, h)| **h == c.source)
            .collect();
        let tables: Vec<Vec<ArcSample>> = held
            .iter()
            .zip(&still)
            .map(|(c, s)| {
                if *s {
                    Vec::new()
                } else {
                    c.sample_by_arc_step(TABLE_STEP)
                }
            })
            .collect();
        let nx = map.xs.len();
        self.source
            .iter()
            .zip(&self.on_curve)
            .zip(&cache.cells)
            .map(|((p, on), &(k, fx, fy))| {
                if let Some(o) = on
                    && let Some(chain) = held.get(o.curve)
                {
                    if still[o.curve] {
                        return *p;
                    }
                    return chain.at_arc_fraction(&tables[o.curve], o.fraction);
                }
                if map.values.is_empty() {
                    return *p;
                }
                let v = &map.values;
                let at = |d: usize| v.get(k + d).copied().unwrap_or(*p);
                let (a, b, c, d) = (at(0), at(1), at(nx), at(nx + 1));
                let top = a.lerp(b, fx);
                let bottom = c.lerp(d, fx);
                top.lerp(bottom, fy)
            })
            .collect()
    }

    /// Which triangles fold over (turn inside out, or collapse) at these
    /// warped positions: the preview tints them.
    pub fn folded(&self, warped: &[Point]) -> Vec<bool> {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| warped[i as usize]);
                let [sa, sb, sc] = t.map(|i| self.source[i as usize]);
                let before = signed_area(sa, sb, sc);
                signed_area(a, b, c) <= before * 1e-3
            })
            .collect()
    }

    fn ensure_cache(&mut self, map: &NodeValues) {
        let key = {
            // The grid's shape and a hash of its positions.
            let mut h: u64 = 1469598103934665603;
            for v in map.xs.iter().chain(&map.ys) {
                h = (h ^ v.to_bits()).wrapping_mul(1099511628211);
            }
            (map.xs.len(), map.ys.len(), h)
        };
        if self.cache.as_ref().is_some_and(|c| c.shape == key) {
            return;
        }
        let cell = |axis: &[f64], x: f64| -> (usize, f64) {
            if axis.len() < 2 {
                return (0, 0.0);
            }
            let i = axis.partition_point(|a| *a <= x).clamp(1, axis.len() - 1) - 1;
            let span = axis[i + 1] - axis[i];
            let f = if span > 0.0 {
                ((x - axis[i]) / span).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (i, f)
        };
        let cells = self
            .source
            .iter()
            .map(|p| {
                let (i, fx) = cell(&map.xs, p.x);
                let (j, fy) = cell(&map.ys, p.y);
                (j * map.xs.len() + i, fx, fy)
            })
            .collect();
        self.cache = Some(GridCache { shape: key, cells });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(pts: &[(f64, f64)]) -> BezierChain {
        BezierChain::new(pts.iter().map(|&(x, y)| Point::new(x, y)).collect()).unwrap()
    }

    fn car_like() -> Vec<Curve> {
        let mut roof = Curve::new(
            "roof",
            chain(&[
                (200.0, 300.0),
                (400.0, 150.0),
                (900.0, 150.0),
                (1200.0, 320.0),
            ]),
        );
        roof.target = Some(chain(&[
            (200.0, 300.0),
            (400.0, 130.0),
            (900.0, 130.0),
            (1200.0, 320.0),
        ]));
        let belt = Curve::new(
            "belt",
            chain(&[
                (100.0, 450.0),
                (500.0, 440.0),
                (1000.0, 430.0),
                (1400.0, 450.0),
            ]),
        );
        vec![roof, belt]
    }

    /// The identity map on a coarse grid.
    fn identity(w: f64, h: f64, n: usize) -> NodeValues {
        let xs: Vec<f64> = (0..=n).map(|i| w * i as f64 / n as f64).collect();
        let ys: Vec<f64> = (0..=n).map(|j| h * j as f64 / n as f64).collect();
        let values = ys
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| Point::new(x, y)))
            .collect();
        NodeValues { xs, ys, values }
    }

    #[test]
    fn curves_are_constraint_edges_and_the_mesh_covers_the_picture() {
        let curves = car_like();
        let mesh = PreviewMesh::build(&curves, 1500, 1000);
        assert_eq!(mesh.skipped_constraints, 0);
        assert!(mesh.refined, "refinement completed within its cap");
        // Every curve sample is a vertex tied to its curve, and the chords
        // between consecutive ones are constraint edges.
        let on_roof: Vec<usize> = (0..mesh.source.len())
            .filter(|&i| mesh.on_curve[i].is_some_and(|o| o.curve == 0))
            .collect();
        assert!(on_roof.len() > 20, "{}", on_roof.len());
        for &i in &on_roof {
            let touching = mesh
                .constraints
                .iter()
                .filter(|e| e.contains(&(i as u32)))
                .count();
            assert!((1..=2).contains(&touching), "vertex {i}: {touching} chords");
        }
        // Triangles tile the picture: their areas sum to its area.
        let area: f64 = mesh
            .triangles
            .iter()
            .map(|t| {
                signed_area(
                    mesh.source[t[0] as usize],
                    mesh.source[t[1] as usize],
                    mesh.source[t[2] as usize],
                ) / 2.0
            })
            .sum();
        assert!((area - 1500.0 * 1000.0).abs() < 1.0, "{area}");
        assert!(mesh.triangles.iter().all(|t| {
            signed_area(
                mesh.source[t[0] as usize],
                mesh.source[t[1] as usize],
                mesh.source[t[2] as usize],
            ) > 0.0
        }));
        assert!(mesh.triangles.len() < 100_000);
    }

    #[test]
    fn vertices_on_curves_land_on_the_targets_and_the_rest_follow_the_map() {
        let curves = car_like();
        let mut mesh = PreviewMesh::build(&curves, 1500, 1000);
        let map = identity(1500.0, 1000.0, 30);
        let warped = mesh.warp(&map, &curves);
        let target = curves[0].target.as_ref().unwrap();
        let table = target.sample_by_arc_step(0.25);
        let mut on = 0;
        for (i, w) in warped.iter().enumerate() {
            match mesh.on_curve[i] {
                Some(o) if o.curve == 0 => {
                    // On the target curve: nearest target sample is close.
                    let d = table
                        .iter()
                        .map(|s| s.point.distance(*w))
                        .fold(f64::MAX, f64::min);
                    assert!(d < 0.3, "vertex {i} is {d} px off the target");
                    on += 1;
                }
                // The belt has no target: it stays.
                Some(_) => assert!(w.distance(mesh.source[i]) < 1e-9),
                // The identity map leaves everything else in place.
                None => assert!(
                    w.distance(mesh.source[i]) < 1e-6,
                    "{w:?} vs {:?}",
                    mesh.source[i]
                ),
            }
        }
        assert!(on > 20);
        // The ends of the roof are on the target ends exactly.
        assert!(warped.iter().any(|w| w.distance(target.start()) < 1e-6));
        assert!(warped.iter().any(|w| w.distance(target.end()) < 1e-6));
    }

    #[test]
    fn triangles_that_turn_inside_out_are_flagged() {
        let mut curves = car_like();
        curves[0].target = None;
        let mut mesh = PreviewMesh::build(&curves, 1500, 1000);
        let mut map = identity(1500.0, 1000.0, 30);
        let warped = mesh.warp(&map, &curves);
        assert!(mesh.folded(&warped).iter().all(|f| !f));
        // Mirror one node far over its neighbour: the cells around it fold.
        let k = 15 * 31 + 15;
        map.values[k] = Point::new(map.values[k].x + 200.0, map.values[k].y);
        let warped = mesh.warp(&map, &curves);
        let folded = mesh.folded(&warped).iter().filter(|f| **f).count();
        assert!(folded > 0);
        assert!(
            folded < mesh.triangles.len() / 10,
            "only around the node: {folded}"
        );
    }

    #[test]
    fn a_huge_picture_gets_a_mesh_sized_by_its_curves_not_its_pixels() {
        let scale = 4.0;
        let curves: Vec<Curve> = car_like()
            .into_iter()
            .map(|mut c| {
                let s = |ch: &BezierChain| {
                    BezierChain::new(ch.points().iter().map(|p| *p * scale).collect()).unwrap()
                };
                c.target = c.target.as_ref().map(s);
                c.source = s(&c.source);
                c
            })
            .collect();
        let small = PreviewMesh::build(&car_like(), 1500, 1000);
        let big = PreviewMesh::build(&curves, 6000, 4000);
        let ratio = big.triangles.len() as f64 / small.triangles.len() as f64;
        assert!(
            (0.5..2.0).contains(&ratio),
            "{} vs {}",
            big.triangles.len(),
            small.triangles.len()
        );
    }
}
