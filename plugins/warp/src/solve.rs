//! The map on the mesh: smooth (harmonic or bi-Laplacian) node values that
//! honour the curve constraints, by sparse Cholesky (faer).
//!
//! Where the paper pins only the nodes a curve point happens to fall on,
//! every constraint here holds *between* nodes: a constraint says "the
//! bilinear interpolation of the map at point p is v", a linear equation on
//! the four nodes around p. The constraints enter as a heavily weighted
//! least-squares term next to the smoothness energy, so the system stays
//! symmetric positive definite: one Cholesky factorisation, reused for any
//! new constraint *values* (the preview's drag loop) by back-substitution —
//! for the preview on a single-precision copy of the factor
//! ([`System::solve_single`]).
//!
//! The border nodes are fixed to the identity (the image border stays put).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::Perm;
use faer::sparse::linalg::cholesky::{
    SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, Mat, Par, Side};
use restyle_sdk::Point;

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

/// A factored system for fixed grid and constraint positions.
pub struct System {
    grid: Grid,
    /// Node → unknown index, `None` on the border.
    unknown: Vec<Option<u32>>,
    symbolic: SymbolicCholesky<usize>,
    factor: Vec<f64>,
    /// Per constraint, how it reads the nodes.
    rows: Vec<ConstraintRow>,
    /// Right-hand side from the fixed border alone.
    base_rhs: Mat<f64>,
    /// The same for the displacement from the identity: `base_rhs − K·id`.
    base_rhs_displacement: Mat<f64>,
    lambda: f64,
    /// Single-precision copy of `factor` (see [`System::keep_single`]).
    single: Option<Vec<f32>>,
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
    let mut id = Mat::<f64>::zeros(n, 2);
    for (node, u) in unknown.iter().enumerate() {
        if let Some(u) = u {
            let p = node_pos(grid, node);
            id[(*u as usize, 0)] = p[0];
            id[(*u as usize, 1)] = p[1];
        }
    }
    let mut out = rhs.clone();
    let (cp, ri, val) = (
        lower.symbolic().col_ptr(),
        lower.symbolic().row_idx(),
        lower.val(),
    );
    for c in 0..n {
        for k in cp[c]..cp[c + 1] {
            let (r, v) = (ri[k], val[k]);
            for d in 0..2 {
                out[(r, d)] -= v * id[(c, d)];
                if r != c {
                    out[(c, d)] -= v * id[(r, d)];
                }
            }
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
    /// Assemble and factor the system for constraints at `positions`.
    pub fn factor(grid: Grid, positions: &[Point], smoothness: Smoothness) -> Result<Self, String> {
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
        let mut factor = vec![0.0; symbolic.len_val()];
        // Sequential: on few cores faer's parallel sparse kernels were
        // slower here (measured 229 ms vs 155 ms for the numeric factor).
        let par = Par::Seq;
        let mut mem =
            MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
        symbolic
            .factorize_numeric_llt(
                &mut factor,
                mat.as_ref(),
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| format!("the warp system is not positive definite: {e:?}"))?;
        let t_numeric = std::time::Instant::now();
        let base_rhs_displacement = minus_k_identity(&mat, &grid, &unknown, &base_rhs);
        if std::env::var_os("RESTYLE_WARP_TIMING").is_some() {
            eprintln!(
                "warp: {n} unknowns, {} entries, factor {} values; assemble {:.1} ms, symbolic {:.1} ms, numeric {:.1} ms",
                mat.compute_nnz(),
                factor.len(),
                (t_assembled - t_start).as_secs_f64() * 1e3,
                (t_symbolic - t_assembled).as_secs_f64() * 1e3,
                (t_numeric - t_symbolic).as_secs_f64() * 1e3
            );
        }
        Ok(Self {
            grid,
            unknown,
            symbolic,
            factor,
            rows,
            base_rhs,
            base_rhs_displacement,
            lambda,
            single: None,
        })
    }

    /// The grid this system lives on.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Keep a single-precision copy of the factor for [`System::solve_single`].
    pub fn keep_single(&mut self) {
        self.single = Some(self.factor.iter().map(|&v| v as f32).collect());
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
    /// [`System::factor`]): back-substitution only.
    pub fn solve(&self, values: &[Point]) -> NodeMap {
        let t0 = std::time::Instant::now();
        let mut rhs = self.with_constraints(self.base_rhs.clone(), values);
        // x and y are independent right-hand sides: one per core.
        let llt = faer::sparse::linalg::cholesky::LltRef::new(&self.symbolic, &self.factor);
        let solve_col = |col: faer::MatMut<'_, f64>| {
            let mut mem = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
            llt.solve_in_place_with_conj(Conj::No, col, Par::Seq, MemStack::new(&mut mem));
        };
        let t1 = std::time::Instant::now();
        let (cx, cy) = rhs.as_mut().split_at_col_mut(1);
        rayon::join(|| solve_col(cx), || solve_col(cy));
        if std::env::var_os("RESTYLE_WARP_TIMING").is_some() {
            eprintln!(
                "solve: rhs {:.1} ms, triangular {:.1} ms",
                (t1 - t0).as_secs_f64() * 1e3,
                t1.elapsed().as_secs_f64() * 1e3
            );
        }
        let mut map = NodeMap::identity(self.grid.clone());
        for (node, u) in self.unknown.iter().enumerate() {
            if let Some(u) = u {
                map.values[node] = Point::new(rhs[(*u as usize, 0)], rhs[(*u as usize, 1)]);
            }
        }
        map
    }

    /// [`System::solve`] with the single-precision factor kept by
    /// [`System::keep_single`] (or in double precision without one): half
    /// the memory traffic of the back-substitution, for re-solves where
    /// speed matters more than the last digits — the preview's drag loop.
    /// It solves for the displacement from the identity, so the rounding
    /// scales with how far things move rather than with where they are
    /// (a throwaway trial solving the positions themselves in single
    /// precision was 1.2 px off on the benchmark scene). Measured from
    /// the double-precision map (`warp-bench resolve`): 0.03 px on the
    /// benchmark's moderate edit, 0.09 px on the ×3 edit, 0.3 px at 24 MP
    /// where everything moves 4× as far — fine for display, not for the
    /// final render, which uses [`System::solve`].
    pub fn solve_single(&self, values: &[Point]) -> NodeMap {
        let Some(single) = &self.single else {
            return self.solve(values);
        };
        let rhs = self.with_constraints(self.base_rhs_displacement.clone(), values);
        let mut d = Mat::<f32>::from_fn(rhs.nrows(), 2, |i, j| rhs[(i, j)] as f32);
        let llt = faer::sparse::linalg::cholesky::LltRef::new(&self.symbolic, single);
        let solve_col = |col: faer::MatMut<'_, f32>| {
            let mut mem = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f32>(1, Par::Seq));
            llt.solve_in_place_with_conj(Conj::No, col, Par::Seq, MemStack::new(&mut mem));
        };
        let (cx, cy) = d.as_mut().split_at_col_mut(1);
        rayon::join(|| solve_col(cx), || solve_col(cy));
        let mut map = NodeMap::identity(self.grid.clone());
        for (node, u) in self.unknown.iter().enumerate() {
            if let Some(u) = u {
                let (dx, dy) = (d[(*u as usize, 0)] as f64, d[(*u as usize, 1)] as f64);
                map.values[node] = map.values[node] + Point::new(dx, dy);
            }
        }
        map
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

    #[test]
    fn single_precision_resolve_stays_close_to_double() {
        let pos: Vec<Point> = (0..40)
            .map(|k| Point::new(6.5 + k as f64 * 1.3, 20.2 + 0.2 * k as f64))
            .collect();
        let vals: Vec<Point> = pos.iter().map(|p| *p + Point::new(2.0, -7.0)).collect();
        let mut sys = System::factor(grid(), &pos, Smoothness::Harmonic).unwrap();
        let exact = sys.solve(&vals);
        assert_eq!(
            sys.solve_single(&vals).values,
            exact.values,
            "no copy: double"
        );
        sys.keep_single();
        let fast = sys.solve_single(&vals);
        let worst = fast
            .values
            .iter()
            .zip(&exact.values)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f64::max);
        assert!(worst < 0.01, "{worst}");
        assert!(worst > 0.0, "really single precision");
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
