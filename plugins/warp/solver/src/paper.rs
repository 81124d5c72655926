//! The paper's scheme as written (§3.2–3.5), kept as the reference every
//! improvement is measured against (`solver=paper`).
//!
//! - Constraints only at grid nodes: a target-curve sample, rounded to whole
//!   pixels, constrains a node only if it falls exactly on one.
//! - Columns (rows) are added at pixel values shared by ≥ 10 rounded curve
//!   points.
//! - Free nodes satisfy the average of eqs. (2) and (3) (the paper's
//!   non-symmetric stencil); constrained and border rows are identity rows.
//! - The system is solved by banded LU without pivoting, nodes ordered along
//!   the shorter grid side so the band is `min(M, N)` wide (§3.5).

use restyle_sdk::Point;

use crate::correspondence::Pair;
use crate::mesh::{Grid, crowded};
use crate::solve::NodeMap;

/// A banded matrix with `b` sub- and super-diagonals, row-major band storage.
struct Banded {
    n: usize,
    b: usize,
    a: Vec<f64>,
}

impl Banded {
    fn new(n: usize, b: usize) -> Result<Self, String> {
        let len = n
            .checked_mul(2 * b + 1)
            .ok_or("the paper's banded matrix does not fit in memory")?;
        let mut a = Vec::new();
        a.try_reserve_exact(len).map_err(|_| {
            format!(
                "the paper's banded LU needs {} MB, more than is available",
                (len * 8) >> 20
            )
        })?;
        a.resize(len, 0.0);
        Ok(Self { n, b, a })
    }

    fn idx(&self, i: usize, j: usize) -> usize {
        i * (2 * self.b + 1) + (j + self.b - i)
    }

    fn set(&mut self, i: usize, j: usize, v: f64) {
        let k = self.idx(i, j);
        self.a[k] = v;
    }

    /// In-place LU without pivoting (Doolittle), then solve for each rhs.
    fn lu_solve(mut self, rhs: &mut [Vec<f64>]) {
        let (n, b, w) = (self.n, self.b, 2 * self.b + 1);
        for k in 0..n {
            let pivot = self.a[k * w + b];
            let end = (k + b + 1).min(n);
            let (head, tail) = self.a.split_at_mut((k + 1) * w);
            let row_k = &head[k * w..];
            for i in k + 1..end {
                let ri = &mut tail[(i - k - 1) * w..(i - k) * w];
                let lik = ri[k + b - i] / pivot;
                if lik == 0.0 {
                    continue;
                }
                ri[k + b - i] = lik;
                // Row i, columns k+1..end, against row k's same columns.
                let off_i = k + 1 + b - i;
                let off_k = b + 1;
                let len = end - k - 1;
                for (x, y) in ri[off_i..off_i + len]
                    .iter_mut()
                    .zip(&row_k[off_k..off_k + len])
                {
                    *x -= lik * y;
                }
            }
        }
        for r in rhs.iter_mut() {
            for i in 0..n {
                let lo = i.saturating_sub(b);
                let row = &self.a[self.idx(i, lo)..self.idx(i, i)];
                let s: f64 = row.iter().zip(&r[lo..i]).map(|(a, x)| a * x).sum();
                r[i] -= s;
            }
            for i in (0..n).rev() {
                let hi = (i + b + 1).min(n);
                let row = &self.a[self.idx(i, i) + 1..self.idx(i, i) + hi - i];
                let s: f64 = row.iter().zip(&r[i + 1..hi]).map(|(a, x)| a * x).sum();
                r[i] = (r[i] - s) / self.a[self.idx(i, i)];
            }
        }
    }
}

/// The inverse map by the paper's scheme.
pub fn paper_map(width: f64, height: f64, r: f64, pairs: &[Pair]) -> Result<NodeMap, String> {
    let snapped: Vec<(f64, f64, Point)> = pairs
        .iter()
        .map(|p| (p.target.x.round(), p.target.y.round(), p.source))
        .collect();
    let extra_x = crowded(snapped.iter().map(|s| s.0 + 0.5), 1.0)
        .into_iter()
        .map(f64::floor)
        .collect::<Vec<_>>();
    let extra_y = crowded(snapped.iter().map(|s| s.1 + 0.5), 1.0)
        .into_iter()
        .map(f64::floor)
        .collect::<Vec<_>>();
    let grid = Grid::new(width, height, r, &extra_x, &extra_y);
    let (nx, ny) = (grid.nx(), grid.ny());
    let col = |x: f64| grid.xs.binary_search_by(|v| v.total_cmp(&x)).ok();
    let row = |y: f64| grid.ys.binary_search_by(|v| v.total_cmp(&y)).ok();
    let mut fixed: Vec<Option<Point>> = vec![None; grid.len()];
    for &(x, y, src) in &snapped {
        if let (Some(i), Some(j)) = (col(x), row(y)) {
            fixed[grid.node(i, j)] = Some(src);
        }
    }
    for j in 0..ny {
        for i in 0..nx {
            if grid.on_border(i, j) {
                fixed[grid.node(i, j)] = Some(Point::new(grid.xs[i], grid.ys[j]));
            }
        }
    }
    // Order along the shorter side to keep the band narrow (§3.5).
    let by_rows = nx <= ny;
    let order = |i: usize, j: usize| if by_rows { j * nx + i } else { i * ny + j };
    let band = if by_rows { nx } else { ny };
    let n = grid.len();
    let mut t = Banded::new(n, band)?;
    let mut rhs = vec![vec![0.0; n], vec![0.0; n]];
    for j in 0..ny {
        for i in 0..nx {
            let k = order(i, j);
            t.set(k, k, 1.0);
            if let Some(v) = fixed[grid.node(i, j)] {
                rhs[0][k] = v.x;
                rhs[1][k] = v.y;
                continue;
            }
            let (xs, ys) = (&grid.xs, &grid.ys);
            let dx = xs[i + 1] - xs[i - 1];
            let dy = ys[j + 1] - ys[j - 1];
            t.set(k, order(i - 1, j), -(xs[i + 1] - xs[i]) / dx / 2.0);
            t.set(k, order(i + 1, j), -(xs[i] - xs[i - 1]) / dx / 2.0);
            t.set(k, order(i, j - 1), -(ys[j + 1] - ys[j]) / dy / 2.0);
            t.set(k, order(i, j + 1), -(ys[j] - ys[j - 1]) / dy / 2.0);
        }
    }
    t.lu_solve(&mut rhs);
    let mut map = NodeMap::identity(grid.clone());
    for j in 0..ny {
        for i in 0..nx {
            let k = order(i, j);
            map.values[grid.node(i, j)] = Point::new(rhs[0][k], rhs[1][k]);
        }
    }
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn banded_lu_solves_a_small_system() {
        // Tridiagonal [2 -1; -1 2 -1; -1 2] x = [1 0 1] → x = [1 1 1].
        let mut m = Banded::new(3, 1).unwrap();
        for i in 0..3 {
            m.set(i, i, 2.0);
            if i > 0 {
                m.set(i, i - 1, -1.0);
                m.set(i - 1, i, -1.0);
            }
        }
        let mut r = vec![vec![1.0, 0.0, 1.0]];
        m.lu_solve(&mut r);
        for v in &r[0] {
            assert!((v - 1.0).abs() < 1e-12, "{r:?}");
        }
    }

    #[test]
    fn node_constraints_hold_and_border_is_fixed() {
        let pairs = vec![Pair {
            target: Point::new(16.0, 12.0),
            source: Point::new(18.0, 10.0),
        }];
        let m = paper_map(40.0, 30.0, 4.0, &pairs).unwrap();
        let g = &m.grid;
        let i = g.xs.iter().position(|&x| x == 16.0).unwrap();
        let j = g.ys.iter().position(|&y| y == 12.0).unwrap();
        assert!(m.values[g.node(i, j)].distance(Point::new(18.0, 10.0)) < 1e-9);
        assert_eq!(m.values[0], Point::new(0.0, 0.0));
    }
}
