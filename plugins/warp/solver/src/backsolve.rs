//! Back-substitution with a supernodal Cholesky factor, written out for one
//! single-precision column: the preview's drag loop.
//!
//! faer's general solve calls its dense triangular-solve and matrix-product
//! kernels once per supernode. The warp mesh's nested-dissection factor has
//! thousands of small supernodes (8565 of median width 13 on the preview
//! mesh of the benchmark's moderate scene: `RESTYLE_WARP_TIMING=1
//! warp-bench resolve moderate`), where that dispatch costs more than the
//! arithmetic.
//! Here the same two passes are plain loops over the factor's values in
//! faer's own layout (each supernode a column-major block: its diagonal
//! block on top, the rows of its pattern below), with the inner products
//! split over eight lanes so the compiler vectorises them.

use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};

/// One supernode: columns `start..start + width` of the factor.
struct Block {
    start: usize,
    width: usize,
    /// Its off-diagonal rows: `rows[pattern.0..pattern.1]`.
    pattern: (usize, usize),
    /// Where its values begin in the factor.
    offset: usize,
}

/// The solve plan for one symbolic factorisation.
pub struct Backsolve {
    /// `x_perm[i] = x[fwd[i]]`.
    fwd: Vec<usize>,
    blocks: Vec<Block>,
    rows: Vec<usize>,
    /// The longest pattern (scratch length).
    longest: usize,
    len_val: usize,
}

impl Backsolve {
    /// The plan for `symbolic`, or `None` where faer chose a simplicial
    /// factor (small meshes), which faer's own solve handles well.
    pub fn new(symbolic: &SymbolicCholesky<usize>) -> Option<Self> {
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else {
            return None;
        };
        let n = sn.nrows();
        let fwd = match symbolic.perm() {
            Some(p) => p.arrays().0.to_vec(),
            None => (0..n).collect(),
        };
        let mut blocks = Vec::with_capacity(sn.n_supernodes());
        let mut rows = Vec::new();
        let mut longest = 0;
        for s in 0..sn.n_supernodes() {
            let start = sn.supernode_begin()[s];
            let width = sn.supernode_end()[s] - start;
            let pattern = sn.supernode(s).pattern();
            longest = longest.max(pattern.len());
            blocks.push(Block {
                start,
                width,
                pattern: (rows.len(), rows.len() + pattern.len()),
                offset: sn.col_ptr_for_val()[s],
            });
            rows.extend_from_slice(pattern);
        }
        Some(Self {
            fwd,
            blocks,
            rows,
            longest,
            len_val: sn.len_val(),
        })
    }

    /// How many supernodes, and the median one's width (columns): what
    /// `RESTYLE_WARP_TIMING=1` reports.
    pub fn shape(&self) -> (usize, usize) {
        let mut widths: Vec<usize> = self.blocks.iter().map(|b| b.width).collect();
        widths.sort_unstable();
        (
            widths.len(),
            widths.get(widths.len() / 2).copied().unwrap_or(0),
        )
    }

    /// Solve `K x = b` in place (`b` in the matrix's own order) with the
    /// factor values `l` (`K = P' L Lᵀ P`).
    pub fn solve(&self, l: &[f32], b: &mut [f32]) {
        assert_eq!(l.len(), self.len_val, "factor values of this plan");
        assert_eq!(b.len(), self.fwd.len(), "one value per unknown");
        let mut z: Vec<f32> = self.fwd.iter().map(|&i| b[i]).collect();
        let mut tmp = vec![0.0f32; self.longest];
        // L y = P b.
        for blk in &self.blocks {
            let pattern = &self.rows[blk.pattern.0..blk.pattern.1];
            let height = blk.width + pattern.len();
            let vals = &l[blk.offset..blk.offset + height * blk.width];
            let tmp = &mut tmp[..pattern.len()];
            tmp.fill(0.0);
            let top = &mut z[blk.start..blk.start + blk.width];
            for (c, col) in vals.chunks_exact(height).enumerate() {
                let v = top[c] / col[c];
                top[c] = v;
                axpy(&mut top[c + 1..], &col[c + 1..blk.width], v);
                axpy(tmp, &col[blk.width..], v);
            }
            // `tmp` holds −L_below · y_top.
            for (&r, &t) in pattern.iter().zip(tmp.iter()) {
                z[r] += t;
            }
        }
        // Lᵀ (P x) = y.
        for blk in self.blocks.iter().rev() {
            let pattern = &self.rows[blk.pattern.0..blk.pattern.1];
            let height = blk.width + pattern.len();
            let vals = &l[blk.offset..blk.offset + height * blk.width];
            let tmp = &mut tmp[..pattern.len()];
            for (t, &r) in tmp.iter_mut().zip(pattern) {
                *t = z[r];
            }
            let top = &mut z[blk.start..blk.start + blk.width];
            for (c, col) in vals.chunks_exact(height).enumerate().rev() {
                let s = dot(&col[blk.width..], tmp) + dot(&col[c + 1..blk.width], &top[c + 1..]);
                top[c] = (top[c] - s) / col[c];
            }
        }
        for (&i, &v) in self.fwd.iter().zip(&z) {
            b[i] = v;
        }
    }
}

/// `y -= a · v`.
fn axpy(y: &mut [f32], a: &[f32], v: f32) {
    for (y, a) in y.iter_mut().zip(a) {
        *y -= a * v;
    }
}

/// `a · b`, summed in eight lanes (a fixed order, so the compiler may keep
/// them in vector registers).
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut lanes = [0.0f32; 8];
    let (ac, bc) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (a, b) in ac.zip(bc) {
        for k in 0..8 {
            lanes[k] += a[k] * b[k];
        }
    }
    let mut s: f32 = ar.iter().zip(br).map(|(a, b)| a * b).sum();
    for l in lanes {
        s += l;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::linalg::cholesky::{
        CholeskySymbolicParams, LltRef, SymmetricOrdering, factorize_symbolic_cholesky,
    };
    use faer::sparse::{SparseColMat, Triplet};
    use faer::{Conj, MatMut, Par, Side};

    /// The lower triangle of a 2-D Laplacian plus a diagonal shift on a
    /// `w × h` grid: symmetric positive definite, grid-shaped like the warp.
    fn laplacian(w: usize, h: usize) -> SparseColMat<usize, f32> {
        let id = |i: usize, j: usize| j * w + i;
        let mut t = Vec::new();
        for j in 0..h {
            for i in 0..w {
                t.push(Triplet::new(
                    id(i, j),
                    id(i, j),
                    4.1f32 + (i % 3) as f32 * 0.1,
                ));
                if i + 1 < w {
                    t.push(Triplet::new(id(i + 1, j), id(i, j), -1.0));
                }
                if j + 1 < h {
                    t.push(Triplet::new(id(i, j + 1), id(i, j), -1.0));
                }
            }
        }
        SparseColMat::try_new_from_triplets(w * h, w * h, &t).expect("matrix")
    }

    #[test]
    fn matches_faers_supernodal_solve() {
        let mat = laplacian(40, 30);
        let n = mat.nrows();
        let symbolic = factorize_symbolic_cholesky(
            mat.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .expect("symbolic");
        let mut l = vec![0.0f32; symbolic.len_val()];
        let mut mem = MemBuffer::new(
            symbolic.factorize_numeric_llt_scratch::<f32>(Par::Seq, Default::default()),
        );
        symbolic
            .factorize_numeric_llt(
                &mut l,
                mat.as_ref(),
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .expect("positive definite");
        let plan = Backsolve::new(&symbolic).expect("forced supernodal");
        let b: Vec<f32> = (0..n).map(|i| ((i * 37) % 11) as f32 - 5.0).collect();
        let mut ours = b.clone();
        plan.solve(&l, &mut ours);
        let mut theirs = b.clone();
        let mut mem = MemBuffer::new(symbolic.solve_in_place_scratch::<f32>(1, Par::Seq));
        LltRef::new(&symbolic, &l).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut theirs, n, 1),
            Par::Seq,
            MemStack::new(&mut mem),
        );
        let worst = ours
            .iter()
            .zip(&theirs)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        let scale = theirs.iter().map(|v| v.abs()).fold(0.0f32, f32::max);
        assert!(
            worst <= 1e-5 * scale,
            "max difference {worst} (scale {scale})"
        );
        // And it solves the system: K x ≈ b.
        let mut kx = vec![0.0f32; n];
        for c in 0..n {
            let col = mat.col_range(c);
            for k in col {
                let r = mat.row_idx()[k];
                let v = mat.val()[k];
                kx[r] += v * ours[c];
                if r != c {
                    kx[c] += v * ours[r];
                }
            }
        }
        for (a, b) in kx.iter().zip(&b) {
            assert!((a - b).abs() < 1e-3, "residual {a} vs {b}");
        }
    }

    #[test]
    fn simplicial_factors_are_left_to_faer() {
        let mat = laplacian(4, 3);
        let symbolic = factorize_symbolic_cholesky(
            mat.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
                ..Default::default()
            },
        )
        .expect("symbolic");
        assert!(Backsolve::new(&symbolic).is_none());
    }
}
