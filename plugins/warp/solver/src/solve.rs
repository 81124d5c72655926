//! The map on the mesh: smooth (harmonic or bi-Laplacian) node values that
//! honour the curve constraints, by sparse Cholesky (faer).
//!
//! Where the paper pins only the nodes a curve point happens to fall on,
//! every constraint here holds *between* nodes: a constraint says "the
//! bilinear interpolation of the map at point p is v", a linear equation on
//! the four nodes around p. The constraints enter as a heavily weighted
//! least-squares term next to the smoothness energy, so the system stays
//! symmetric positive definite: one Cholesky factorisation, reused for any
//! new constraint *values* (the preview's drag loop) by back-substitution.
//!
//! The harmonic system is factored in single precision — half the memory
//! traffic of the dense kernels — and [`System::solve`] refines the result
//! against the double-precision matrix (mixed-precision iterative
//! refinement) until it is as good as a double-precision factor's; the
//! preview's [`System::solve_single`] skips the refinement. The
//! bi-Laplacian, whose condition number is the harmonic one squared,
//! converges too slowly that way and is factored in double precision.
//! Single-precision solves with a supernodal factor (every mesh but the
//! smallest) go through [`crate::backsolve`], faer's own solve otherwise.
//!
//! The border nodes are fixed to the identity (the image border stays put).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::Perm;
use faer::sparse::linalg::cholesky::{
    SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use faer::traits::ComplexField;
use faer::{Conj, Mat, MatMut, Par, Side};
use restyle_sdk::Point;

use crate::backsolve::Backsolve;
use crate::mesh::Grid;

/// Which energy the free nodes minimise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Smoothness {
    /// Dirichlet energy (the paper's eqs. 2–3): local, may kink across a
    /// moved curve.
    Harmonic,
    /// Squared Laplacian: no kink across curves, smoother far field, but
    /// reaches further.
    Biharmonic,
}

/// How strongly constraints win over smoothness, relative to the mean
/// diagonal of the smoothness matrix. 2500 holds curves to ~1e-4 px while
/// keeping the condition number far from f64's limits.
const CONSTRAINT_WEIGHT: f64 = 2500.0;

/// How the Cholesky factor is kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// Single-precision factor, double-precision answers by refinement
    /// (the harmonic default; the bi-Laplacian is factored in double
    /// whatever is asked).
    Mixed,
    /// Double-precision factor, solved directly.
    Double,
}

/// Refinement stops when the estimated error left is below this, px.
const REFINED_TO: f64 = 1e-4;
/// Refinement gives up (and factors in double precision) after this many
/// single-precision solves; the harmonic system needs 2–3.
const MAX_REFINE: usize = 8;

/// The Cholesky factor's values.
enum Factor {
    /// Single precision; [`System::solve`] refines in double.
    Single(Vec<f32>),
    /// Double precision, with the single-precision copy kept by
    /// [`System::keep_single`].
    Double(Vec<f64>, Option<Vec<f32>>),
}

/// A factored system for fixed grid and constraint positions.
pub struct System {
    grid: Grid,
    /// Node → unknown index, `None` on the border.
    unknown: Vec<Option<u32>>,
    symbolic: SymbolicCholesky<usize>,
    /// The single-precision solve for a supernodal factor.
    backsolve: Option<Backsolve>,
    factor: Factor,
    /// The matrix's lower triangle, for refinement residuals.
    lower: SparseColMat<usize, f64>,
    /// Per constraint, how it reads the nodes.
    rows: Vec<ConstraintRow>,
    /// Right-hand side from the fixed border alone.
    base_rhs: Mat<f64>,
    /// The same for the displacement from the identity: `base_rhs − K·id`.
    base_rhs_displacement: Mat<f64>,
    lambda: f64,
}

/// A constraint's bilinear read of the nodes: the unknowns it touches
/// (`used` of the 4 slots) with weights, and the known border part (x, y).
struct ConstraintRow {
    unknowns: [(u32, f64); 4],
    used: usize,
    known: [f64; 2],
}

/// Map values at every node of a grid.
#[derive(Clone, Debug)]
pub struct NodeMap {
    /// The grid.
    pub grid: Grid,
    /// Value at node `j * nx + i`.
    pub values: Vec<Point>,
}

impl NodeMap {
    /// The identity map on a grid.
    pub fn identity(grid: Grid) -> Self {
        let values = (0..grid.len())
            .map(|n| Point::new(grid.xs[n % grid.nx()], grid.ys[n / grid.nx()]))
            .collect();
        Self { grid, values }
    }

    /// Bilinear interpolation of the map at a point.
    pub fn eval(&self, p: Point) -> Point {
        self.grid
            .weights(p.x, p.y)
            .iter()
            .fold(Point::default(), |acc, &(n, w)| acc + self.values[n] * w)
    }
}

/// Accumulates a symmetric matrix whose entries couple only grid nodes
/// within `reach` rows and columns of each other, without a sort.
struct Stencil {
    reach: usize,
    width: usize,
    nx: usize,
    slots: Vec<f64>,
}

impl Stencil {
    fn new(grid: &Grid, reach: usize) -> Self {
        let width = 2 * reach + 1;
        Self {
            reach,
            width,
            nx: grid.nx(),
            slots: vec![0.0; grid.len() * width * width],
        }
    }

    fn add(&mut self, a: usize, b: usize, v: f64) {
        let (ai, aj) = ((a % self.nx) as isize, (a / self.nx) as isize);
        let (bi, bj) = ((b % self.nx) as isize, (b / self.nx) as isize);
        let r = self.reach as isize;
        let (di, dj) = (bi - ai + r, bj - aj + r);
        debug_assert!(di >= 0 && dj >= 0 && di <= 2 * r && dj <= 2 * r);
        self.slots[(a * self.width + dj as usize) * self.width + di as usize] += v;
    }

    fn mean_diagonal(&self, unknown: &[Option<u32>]) -> f64 {
        let c = self.reach * self.width + self.reach;
        let (mut s, mut n) = (0.0, 0usize);
        for (a, u) in unknown.iter().enumerate() {
            if u.is_some() {
                s += self.slots[a * self.width * self.width + c];
                n += 1;
            }
        }
        if n == 0 { 1.0 } else { s / n as f64 }
    }

    /// Lower triangle over the unknowns, in compressed-column form. Unknowns
    /// are numbered in node order, so each column's rows come out sorted
    /// and unique: no sort, no duplicate merging.
    fn lower_csc(&self, unknown: &[Option<u32>], n: usize) -> SparseColMat<usize, f64> {
        let r = self.reach as isize;
        let rows = unknown.len() / self.nx;
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(self.slots.len() / 2);
        let mut values = Vec::with_capacity(self.slots.len() / 2);
        col_ptr.push(0usize);
        for (a, ua) in unknown.iter().enumerate() {
            let Some(ua) = *ua else { continue };
            let (ai, aj) = ((a % self.nx) as isize, (a / self.nx) as isize);
            for dj in 0..self.width {
                for di in 0..self.width {
                    let v = self.slots[(a * self.width + dj) * self.width + di];
                    if v == 0.0 {
                        continue;
                    }
                    let (bi, bj) = (ai + di as isize - r, aj + dj as isize - r);
                    if bi < 0 || bj < 0 || bi >= self.nx as isize || bj >= rows as isize {
                        continue;
                    }
                    let b = bj as usize * self.nx + bi as usize;
                    if let Some(ub) = unknown[b]
                        && ub >= ua
                    {
                        row_idx.push(ub as usize);
                        values.push(v);
                    }
                }
            }
            col_ptr.push(row_idx.len());
        }
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        SparseColMat::new(symbolic, values)
    }
}

fn node_pos(grid: &Grid, n: usize) -> [f64; 2] {
    [grid.xs[n % grid.nx()], grid.ys[n / grid.nx()]]
}

/// Width of the dual cell around line `k` (half cells at the ends).
fn dual(lines: &[f64], k: usize) -> f64 {
    let lo = if k == 0 {
        lines[0]
    } else {
        0.5 * (lines[k - 1] + lines[k])
    };
    let hi = if k + 1 == lines.len() {
        lines[k]
    } else {
        0.5 * (lines[k] + lines[k + 1])
    };
    hi - lo
}

/// A nested-dissection elimination order of the unknowns: split the grid
/// by a line of `sep` nodes, order both halves recursively, the line last.
/// On a grid this fills far less than minimum degree, and costs nothing to
/// compute. Returns unknown indices in elimination order.
fn nested_dissection(grid: &Grid, unknown: &[Option<u32>], sep: usize) -> Vec<usize> {
    struct Nd<'a> {
        nx: usize,
        unknown: &'a [Option<u32>],
        sep: usize,
        out: Vec<usize>,
    }
    impl Nd<'_> {
        fn push_box(&mut self, i0: usize, i1: usize, j0: usize, j1: usize) {
            for j in j0..j1 {
                for i in i0..i1 {
                    if let Some(u) = self.unknown[j * self.nx + i] {
                        self.out.push(u as usize);
                    }
                }
            }
        }
        fn rec(&mut self, i0: usize, i1: usize, j0: usize, j1: usize) {
            let (w, h) = (i1 - i0, j1 - j0);
            // Small leaves: measured 5.2 M factor entries at 16 nodes
            // against 6.6 M at 256 on the 1500 × 1000 benchmark grid.
            if w * h <= 16 || w.max(h) <= 2 * self.sep + 2 {
                self.push_box(i0, i1, j0, j1);
            } else if w >= h {
                let m = i0 + (w - self.sep) / 2;
                self.rec(i0, m, j0, j1);
                self.rec(m + self.sep, i1, j0, j1);
                self.push_box(m, m + self.sep, j0, j1);
            } else {
                let m = j0 + (h - self.sep) / 2;
                self.rec(i0, i1, j0, m);
                self.rec(i0, i1, m + self.sep, j1);
                self.push_box(i0, i1, m, m + self.sep);
            }
        }
    }
    let mut nd = Nd {
        nx: grid.nx(),
        unknown,
        sep,
        out: Vec::new(),
    };
    nd.rec(0, grid.nx(), 0, grid.ny());
    nd.out
}

/// `rhs − K·id`: the right-hand side for the displacement from the
/// identity, `K` given by its lower triangle.
fn minus_k_identity(
    lower: &SparseColMat<usize, f64>,
    grid: &Grid,
    unknown: &[Option<u32>],
    rhs: &Mat<f64>,
) -> Mat<f64> {
    let n = rhs.nrows();
    let mut id = [vec![0.0; n], vec![0.0; n]];
    for (node, u) in unknown.iter().enumerate() {
        if let Some(u) = u {
            let p = node_pos(grid, node);
            id[0][*u as usize] = p[0];
            id[1][*u as usize] = p[1];
        }
    }
    let mut out = Mat::<f64>::zeros(n, 2);
    let mut r = vec![0.0; n];
    for (d, id) in id.iter().enumerate() {
        let b: Vec<f64> = rhs.col(d).iter().copied().collect();
        residual(lower, &b, id, &mut r);
        for (i, v) in r.iter().enumerate() {
            out[(i, d)] = *v;
        }
    }
    out
}

/// Edges of the finite-volume Laplacian: (node a, node b, weight).
fn laplacian_edges(grid: &Grid) -> Vec<(usize, usize, f64)> {
    let mut e = Vec::with_capacity(2 * grid.len());
    for j in 0..grid.ny() {
        for i in 0..grid.nx() {
            let a = grid.node(i, j);
            if i + 1 < grid.nx() {
                let w = dual(&grid.ys, j) / (grid.xs[i + 1] - grid.xs[i]);
                e.push((a, grid.node(i + 1, j), w));
            }
            if j + 1 < grid.ny() {
                let w = dual(&grid.xs, i) / (grid.ys[j + 1] - grid.ys[j]);
                e.push((a, grid.node(i, j + 1), w));
            }
        }
    }
    e
}

impl System {
    /// Assemble and factor the system for constraints at `positions`, in
    /// mixed precision where that converges ([`Precision::Mixed`]).
    pub fn factor(grid: Grid, positions: &[Point], smoothness: Smoothness) -> Result<Self, String> {
        Self::factor_with(grid, positions, smoothness, Precision::Mixed)
    }

    /// [`System::factor`] with the factor's precision chosen.
    pub fn factor_with(
        grid: Grid,
        positions: &[Point],
        smoothness: Smoothness,
        precision: Precision,
    ) -> Result<Self, String> {
        let t_start = std::time::Instant::now();
        let mut unknown = vec![None; grid.len()];
        let mut count = 0u32;
        for j in 0..grid.ny() {
            for i in 0..grid.nx() {
                if !grid.on_border(i, j) {
                    unknown[grid.node(i, j)] = Some(count);
                    count += 1;
                }
            }
        }
        let n = count as usize;
        let mut base_rhs = Mat::<f64>::zeros(n, 2);
        let reach = match smoothness {
            Smoothness::Harmonic => 1,
            Smoothness::Biharmonic => 2,
        };
        let mut k = Stencil::new(&grid, reach);
        let edges = laplacian_edges(&grid);
        match smoothness {
            Smoothness::Harmonic => {
                for &(a, b, w) in &edges {
                    for (p, q) in [(a, b), (b, a)] {
                        if let Some(up) = unknown[p] {
                            k.add(p, p, w);
                            match unknown[q] {
                                Some(_) => k.add(p, q, -w),
                                None => {
                                    let v = node_pos(&grid, q);
                                    base_rhs[(up as usize, 0)] += w * v[0];
                                    base_rhs[(up as usize, 1)] += w * v[1];
                                }
                            }
                        }
                    }
                }
            }
            Smoothness::Biharmonic => {
                // Rows of the Laplacian at interior nodes, then Lᵀ D⁻¹ L.
                let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); grid.len()];
                for &(a, b, w) in &edges {
                    rows[a].push((b, w));
                    rows[a].push((a, -w));
                    rows[b].push((a, w));
                    rows[b].push((b, -w));
                }
                for (i, row) in rows.iter().enumerate() {
                    if unknown[i].is_none() {
                        continue;
                    }
                    let area = dual(&grid.xs, i % grid.nx()) * dual(&grid.ys, i / grid.nx());
                    let mut known = [0.0; 2];
                    for &(q, w) in row {
                        if unknown[q].is_none() {
                            let v = node_pos(&grid, q);
                            known[0] += w * v[0];
                            known[1] += w * v[1];
                        }
                    }
                    for &(p, wp) in row {
                        let Some(up) = unknown[p] else { continue };
                        for &(q, wq) in row {
                            if unknown[q].is_some() {
                                k.add(p, q, wp * wq / area);
                            }
                        }
                        base_rhs[(up as usize, 0)] -= wp * known[0] / area;
                        base_rhs[(up as usize, 1)] -= wp * known[1] / area;
                    }
                }
            }
        }
        let lambda = CONSTRAINT_WEIGHT * k.mean_diagonal(&unknown);
        let mut rows = Vec::with_capacity(positions.len());
        for p in positions {
            let w = grid.weights(p.x, p.y);
            let mut entry = [(u32::MAX, 0.0); 4];
            let mut used = 0;
            let mut known = [0.0; 2];
            for &(node, wn) in &w {
                match unknown[node] {
                    Some(u) => {
                        entry[used] = (u, wn);
                        used += 1;
                    }
                    None => {
                        let v = node_pos(&grid, node);
                        known[0] += wn * v[0];
                        known[1] += wn * v[1];
                    }
                }
            }
            for &(a, wa) in &w {
                if unknown[a].is_none() {
                    continue;
                }
                for &(b, wb) in &w {
                    if unknown[b].is_some() {
                        k.add(a, b, lambda * wa * wb);
                    }
                }
            }
            rows.push(ConstraintRow {
                unknowns: entry,
                used,
                known,
            });
        }
        if n == 0 {
            return Err("the image is too small for a warp mesh (no interior nodes)".into());
        }
        let mat = k.lower_csc(&unknown, n);
        let t_assembled = std::time::Instant::now();
        let order = nested_dissection(&grid, &unknown, reach);
        let mut inverse = vec![0usize; n];
        for (k, &u) in order.iter().enumerate() {
            inverse[u] = k;
        }
        let perm = Perm::new_checked(order.into_boxed_slice(), inverse.into_boxed_slice(), n);
        let symbolic = factorize_symbolic_cholesky(
            mat.symbolic(),
            Side::Lower,
            SymmetricOrdering::Custom(perm.as_ref()),
            Default::default(),
        )
        .map_err(|e| format!("cannot analyse the warp system: {e:?}"))?;
        let t_symbolic = std::time::Instant::now();
        let single = match (smoothness, precision) {
            (Smoothness::Harmonic, Precision::Mixed) => {
                let values: Vec<f32> = mat.val().iter().map(|&v| v as f32).collect();
                numeric(
                    &symbolic,
                    SparseColMatRef::new(mat.symbolic(), &values),
                    0.0f32,
                )
                .ok()
            }
            _ => None,
        };
        let factor = match single {
            Some(f) => Factor::Single(f),
            // Rounding can make a single-precision factor fail where the
            // double one holds: then double.
            None => Factor::Double(double_factor(&symbolic, &mat)?, None),
        };
        let t_numeric = std::time::Instant::now();
        let base_rhs_displacement = minus_k_identity(&mat, &grid, &unknown, &base_rhs);
        let backsolve = Backsolve::new(&symbolic);
        if std::env::var_os("RESTYLE_WARP_TIMING").is_some() {
            let layout = match &backsolve {
                Some(b) => {
                    let (count, median) = b.shape();
                    format!("{count} supernodes (median width {median})")
                }
                None => "simplicial".into(),
            };
            eprintln!(
                "warp: {n} unknowns, {} entries, factor {} values, {layout}, in {} precision; assemble {:.1} ms, symbolic {:.1} ms, numeric {:.1} ms",
                mat.compute_nnz(),
                symbolic.len_val(),
                match factor {
                    Factor::Single(_) => "single",
                    Factor::Double(..) => "double",
                },
                (t_assembled - t_start).as_secs_f64() * 1e3,
                (t_symbolic - t_assembled).as_secs_f64() * 1e3,
                (t_numeric - t_symbolic).as_secs_f64() * 1e3
            );
        }
        Ok(Self {
            grid,
            unknown,
            symbolic,
            backsolve,
            factor,
            lower: mat,
            rows,
            base_rhs,
            base_rhs_displacement,
            lambda,
        })
    }

    /// The grid this system lives on.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Make [`System::solve_single`] fast: a single-precision copy of a
    /// double-precision factor (a single-precision factor is used as is).
    pub fn keep_single(&mut self) {
        if let Factor::Double(f, copy @ None) = &mut self.factor {
            *copy = Some(f.iter().map(|&v| v as f32).collect());
        }
    }

    /// `rhs` plus the constraint terms for these values.
    fn with_constraints(&self, mut rhs: Mat<f64>, values: &[Point]) -> Mat<f64> {
        assert_eq!(values.len(), self.rows.len(), "one value per constraint");
        for (row, v) in self.rows.iter().zip(values) {
            let r = [v.x - row.known[0], v.y - row.known[1]];
            for &(u, w) in &row.unknowns[..row.used] {
                rhs[(u as usize, 0)] += self.lambda * w * r[0];
                rhs[(u as usize, 1)] += self.lambda * w * r[1];
            }
        }
        rhs
    }

    /// Node values for these constraint values (one per position given to
    /// [`System::factor`]), to double precision: back-substitution only
    /// (with refinement on a single-precision factor).
    pub fn solve(&self, values: &[Point]) -> NodeMap {
        let t0 = std::time::Instant::now();
        let map = match &self.factor {
            Factor::Double(f, _) => {
                let rhs = self.with_constraints(self.base_rhs.clone(), values);
                self.positions(solve_columns(&self.symbolic, f, rhs))
            }
            Factor::Single(f) => {
                let rhs = self.with_constraints(self.base_rhs_displacement.clone(), values);
                let (d, converged) = self.refine(f, rhs.as_ref());
                // Not seen on harmonic systems: factor in double, slow but
                // exact (and keep the best refined answer should even that fail).
                let exact = (!converged)
                    .then(|| double_factor(&self.symbolic, &self.lower).ok())
                    .flatten();
                let d = match exact {
                    Some(f) => solve_columns(&self.symbolic, &f, rhs),
                    None => d,
                };
                self.displaced(|u| [d[(u, 0)], d[(u, 1)]])
            }
        };
        if std::env::var_os("RESTYLE_WARP_TIMING").is_some() {
            eprintln!("solve: {:.1} ms", t0.elapsed().as_secs_f64() * 1e3);
        }
        map
    }

    /// The displacement solving `K d = b` to double precision by
    /// iterative refinement on the single-precision factor `f`, each
    /// column on its own core; and whether both converged.
    fn refine(&self, f: &[f32], b: faer::MatRef<'_, f64>) -> (Mat<f64>, bool) {
        let column = |j: usize| -> (Vec<f64>, bool) {
            let b: Vec<f64> = b.col(j).iter().copied().collect();
            let mut x = vec![0.0; b.len()];
            let mut r = b.clone();
            let mut last = f64::INFINITY;
            for _ in 0..MAX_REFINE {
                let mut d: Vec<f32> = r.iter().map(|&v| v as f32).collect();
                self.solve_f32(f, &mut d);
                let mut size = 0.0f64;
                for (x, d) in x.iter_mut().zip(&d) {
                    *x += *d as f64;
                    size = size.max(d.abs() as f64);
                }
                // Corrections shrink geometrically; what is left after
                // this one is about size · ρ / (1 − ρ), ρ measured from
                // the last two (so at least two solves).
                let rho = size / last;
                if size == 0.0
                    || last.is_finite() && rho < 0.5 && size * rho / (1.0 - rho) < REFINED_TO
                {
                    return (x, true);
                }
                last = size;
                residual(&self.lower, &b, &x, &mut r);
            }
            (x, false)
        };
        let ((x, cx), (y, cy)) = rayon::join(|| column(0), || column(1));
        let d = Mat::from_fn(x.len(), 2, |i, j| if j == 0 { x[i] } else { y[i] });
        (d, cx && cy)
    }

    /// Node values from solved positions of the unknowns.
    fn positions(&self, p: Mat<f64>) -> NodeMap {
        let mut map = NodeMap::identity(self.grid.clone());
        for (node, u) in self.unknown.iter().enumerate() {
            if let Some(u) = u {
                map.values[node] = Point::new(p[(*u as usize, 0)], p[(*u as usize, 1)]);
            }
        }
        map
    }

    /// Node values from the displacement of each unknown (by index).
    fn displaced(&self, d: impl Fn(usize) -> [f64; 2]) -> NodeMap {
        let mut map = NodeMap::identity(self.grid.clone());
        for (value, u) in map.values.iter_mut().zip(&self.unknown) {
            if let Some(u) = u {
                let [dx, dy] = d(*u as usize);
                value.x += dx;
                value.y += dy;
            }
        }
        map
    }

    /// [`System::solve`] without refinement, on the single-precision factor
    /// (or the copy kept by [`System::keep_single`]; without either, in
    /// double precision): half the memory traffic of a double-precision
    /// back-substitution, for re-solves where speed matters more than the
    /// last digits — the preview's drag loop. It solves for the
    /// displacement from the identity, so the rounding scales with how far
    /// things move rather than with where they are (a throwaway trial
    /// solving the positions themselves in single precision was 1.2 px off
    /// on the benchmark scene). Measured from the refined map (`warp-bench
    /// resolve`): 0.020 px on the benchmark's moderate edit, 0.043 px on
    /// the ×3 edit, 0.20 px at 24 MP where everything moves 4× as far — fine
    /// for display, not for the final render, which uses [`System::solve`].
    /// The two columns (x and y) are solved on two cores.
    pub fn solve_single(&self, values: &[Point]) -> NodeMap {
        let single = match &self.factor {
            Factor::Single(f) | Factor::Double(_, Some(f)) => f,
            Factor::Double(_, None) => return self.solve(values),
        };
        // Summed in double precision: the constraint terms nearly cancel
        // the base's (both scale with the weight and the image size).
        let rhs = self.with_constraints(self.base_rhs_displacement.clone(), values);
        let mut x: Vec<f32> = rhs.col(0).iter().map(|&v| v as f32).collect();
        let mut y: Vec<f32> = rhs.col(1).iter().map(|&v| v as f32).collect();
        rayon::join(
            || self.solve_f32(single, &mut x),
            || self.solve_f32(single, &mut y),
        );
        self.displaced(|u| [x[u] as f64, y[u] as f64])
    }

    /// `K d = b` in place on a single-precision factor.
    fn solve_f32(&self, f: &[f32], b: &mut [f32]) {
        match &self.backsolve {
            Some(plan) => plan.solve(f, b),
            None => solve_in_place(&self.symbolic, f, b),
        }
    }
}

/// The numeric Cholesky factor of `lower` (the lower triangle).
fn numeric<T: ComplexField + Copy>(
    symbolic: &SymbolicCholesky<usize>,
    lower: SparseColMatRef<'_, usize, T>,
    zero: T,
) -> Result<Vec<T>, String> {
    let mut factor = vec![zero; symbolic.len_val()];
    // Sequential: on few cores faer's parallel sparse kernels were
    // slower here (measured 229 ms vs 155 ms for the numeric factor).
    let par = Par::Seq;
    let mut mem =
        MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<T>(par, Default::default()));
    symbolic
        .factorize_numeric_llt(
            &mut factor,
            lower,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| format!("the warp system is not positive definite: {e:?}"))?;
    Ok(factor)
}

fn double_factor(
    symbolic: &SymbolicCholesky<usize>,
    lower: &SparseColMat<usize, f64>,
) -> Result<Vec<f64>, String> {
    numeric(symbolic, lower.as_ref(), 0.0f64)
}

/// Solve in place for the columns of `rhs` (one per core).
fn solve_columns(symbolic: &SymbolicCholesky<usize>, f: &[f64], mut rhs: Mat<f64>) -> Mat<f64> {
    let (cx, cy) = rhs.as_mut().split_at_col_mut(1);
    rayon::join(|| solve_mat(symbolic, f, cx), || solve_mat(symbolic, f, cy));
    rhs
}

fn solve_in_place<T: ComplexField>(symbolic: &SymbolicCholesky<usize>, f: &[T], col: &mut [T]) {
    let n = col.len();
    solve_mat(symbolic, f, MatMut::from_column_major_slice_mut(col, n, 1));
}

fn solve_mat<T: ComplexField>(symbolic: &SymbolicCholesky<usize>, f: &[T], rhs: MatMut<'_, T>) {
    let llt = faer::sparse::linalg::cholesky::LltRef::new(symbolic, f);
    let mut mem = MemBuffer::new(symbolic.solve_in_place_scratch::<T>(rhs.ncols(), Par::Seq));
    llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut mem));
}

/// `r = b − K·x`, `K` given by its lower triangle.
fn residual(lower: &SparseColMat<usize, f64>, b: &[f64], x: &[f64], r: &mut [f64]) {
    r.copy_from_slice(b);
    let (cp, ri, val) = (
        lower.symbolic().col_ptr(),
        lower.symbolic().row_idx(),
        lower.val(),
    );
    for c in 0..x.len() {
        let mut below = 0.0;
        for k in cp[c]..cp[c + 1] {
            let (row, v) = (ri[k], val[k]);
            r[row] -= v * x[c];
            if row != c {
                below += v * x[row];
            }
        }
        r[c] -= below;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        Grid::new(64.0, 48.0, 4.0, &[], &[])
    }

    #[test]
    fn no_constraints_is_identity() {
        for s in [Smoothness::Harmonic, Smoothness::Biharmonic] {
            let sys = System::factor(grid(), &[], s).unwrap();
            let m = sys.solve(&[]);
            let id = NodeMap::identity(grid());
            for (a, b) in m.values.iter().zip(&id.values) {
                assert!(a.distance(*b) < 1e-9, "{s:?}");
            }
        }
    }

    #[test]
    fn off_node_constraints_hold_sub_pixel() {
        // Points between nodes, all shifted by (3, -2): the map must pass
        // through every one of them, not just near nodes.
        let pos: Vec<Point> = (0..60)
            .map(|k| Point::new(10.3 + 0.7 * k as f64, 20.1 + 0.13 * k as f64))
            .collect();
        let vals: Vec<Point> = pos.iter().map(|p| *p + Point::new(3.0, -2.0)).collect();
        for s in [Smoothness::Harmonic, Smoothness::Biharmonic] {
            let sys = System::factor(grid(), &pos, s).unwrap();
            let m = sys.solve(&vals);
            let worst = pos
                .iter()
                .zip(&vals)
                .map(|(p, v)| m.eval(*p).distance(*v))
                .fold(0.0, f64::max);
            assert!(worst < 0.01, "{s:?}: {worst}");
            // The border stays fixed.
            assert_eq!(m.values[0], Point::new(0.0, 0.0));
            assert_eq!(m.values[m.grid.nx() - 1], Point::new(64.0, 0.0));
        }
    }

    fn worst(a: &NodeMap, b: &NodeMap) -> f64 {
        a.values
            .iter()
            .zip(&b.values)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f64::max)
    }

    /// `a` within `tol` of `b` at every node.
    fn assert_within(a: &NodeMap, b: &NodeMap, tol: f64) {
        let w = worst(a, b);
        assert!(w < tol, "{w} px apart (allowed {tol})");
    }

    fn lifted() -> (Vec<Point>, Vec<Point>) {
        let pos: Vec<Point> = (0..40)
            .map(|k| Point::new(6.5 + k as f64 * 1.3, 20.2 + 0.2 * k as f64))
            .collect();
        let vals = pos.iter().map(|p| *p + Point::new(2.0, -7.0)).collect();
        (pos, vals)
    }

    #[test]
    fn mixed_precision_solve_matches_a_double_precision_factor() {
        let (pos, vals) = lifted();
        let double = System::factor_with(grid(), &pos, Smoothness::Harmonic, Precision::Double)
            .unwrap()
            .solve(&vals);
        let mixed = System::factor(grid(), &pos, Smoothness::Harmonic).unwrap();
        assert!(
            matches!(mixed.factor, Factor::Single(_)),
            "harmonic: single factor"
        );
        let refined = mixed.solve(&vals);
        assert_within(&refined, &double, 1e-4);
        // Without refinement it is visibly less exact: the refinement did
        // the work.
        let unrefined = mixed.solve_single(&vals);
        assert!(worst(&unrefined, &double) > 10.0 * worst(&refined, &double));
        // The bi-Laplacian is factored in double whatever is asked.
        let bi = System::factor(grid(), &pos, Smoothness::Biharmonic).unwrap();
        assert!(matches!(bi.factor, Factor::Double(_, None)));
    }

    #[test]
    fn single_precision_resolve_stays_close_to_double() {
        let (pos, vals) = lifted();
        let mut sys =
            System::factor_with(grid(), &pos, Smoothness::Harmonic, Precision::Double).unwrap();
        let exact = sys.solve(&vals);
        assert_eq!(
            sys.solve_single(&vals).values,
            exact.values,
            "no copy: double"
        );
        sys.keep_single();
        let fast = sys.solve_single(&vals);
        let w = worst(&fast, &exact);
        assert!(w < 0.01, "{w}");
        assert!(w > 0.0, "really single precision");
    }

    #[test]
    fn supernodal_factors_are_solved_by_the_written_out_backsolve() {
        // A mesh big enough for faer to choose a supernodal factor: both
        // single-precision paths (the refinement's and the preview's) then
        // go through `Backsolve`, and agree with a double factor.
        let grid = Grid::new(800.0, 600.0, 4.0, &[], &[]);
        let pos: Vec<Point> = (0..300)
            .map(|k| Point::new(40.3 + k as f64 * 1.3, 150.2 + 0.1 * k as f64))
            .collect();
        let vals: Vec<Point> = pos.iter().map(|p| *p + Point::new(4.0, -9.0)).collect();
        let sys = System::factor(grid.clone(), &pos, Smoothness::Harmonic).unwrap();
        assert!(sys.backsolve.is_some(), "supernodal factor");
        let double = System::factor_with(grid, &pos, Smoothness::Harmonic, Precision::Double)
            .unwrap()
            .solve(&vals);
        assert_within(&sys.solve(&vals), &double, 1e-4);
        assert_within(&sys.solve_single(&vals), &double, 0.01);
    }

    #[test]
    fn refinement_residual_is_b_minus_kx() {
        // K from a tiny system, checked against a dense product.
        let (pos, _) = lifted();
        let sys = System::factor(grid(), &pos, Smoothness::Harmonic).unwrap();
        let n = sys.lower.nrows();
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
        let mut r = vec![0.0; n];
        residual(&sys.lower, &b, &x, &mut r);
        let dense = sys.lower.to_dense();
        for i in 0..n {
            let mut kx = 0.0;
            for j in 0..n {
                let v = if i >= j { dense[(i, j)] } else { dense[(j, i)] };
                kx += v * x[j];
            }
            assert!(
                (r[i] - (b[i] - kx)).abs() < 1e-6 * (1.0 + kx.abs()),
                "row {i}"
            );
        }
    }

    #[test]
    fn resolve_with_new_values_matches_fresh_factorisation() {
        let pos: Vec<Point> = (0..20)
            .map(|k| Point::new(8.5 + k as f64 * 2.0, 24.2))
            .collect();
        let sys = System::factor(grid(), &pos, Smoothness::Harmonic).unwrap();
        let v1: Vec<Point> = pos.iter().map(|p| *p + Point::new(0.0, 5.0)).collect();
        let a = sys.solve(&v1);
        let b = System::factor(grid(), &pos, Smoothness::Harmonic)
            .unwrap()
            .solve(&v1);
        for (p, q) in a.values.iter().zip(&b.values) {
            assert!(p.distance(*q) < 1e-9);
        }
    }
}
