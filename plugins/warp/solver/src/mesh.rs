//! The irregular rectilinear mesh (paper §3.2): a regular grid of step `r`
//! over the image, with extra columns (rows) where many curve points share
//! an x (y) value, so near-vertical (near-horizontal) curves run along grid
//! lines instead of across cells.

use restyle_sdk::Point;

/// Grid lines: node (i, j) is at (xs\[i\], ys\[j\]); both include 0, the
/// image size and the outermost pixel centres (0.5 and size − 0.5), so the
/// border — two lines on each side — is made of nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Column positions, increasing.
    pub xs: Vec<f64>,
    /// Row positions, increasing.
    pub ys: Vec<f64>,
}

/// How many curve points must share a pixel column (row) to add a line there.
pub const REFINE_COUNT: usize = 10;

fn lines(size: f64, step: f64, extra: &[f64], min_gap: f64, centred: bool) -> Vec<f64> {
    let offset = if centred { 0.5 } else { 0.0 };
    let n = ((size - offset) / step).ceil().max(1.0) as usize;
    // Centred lines sit on pixel centres whatever the step (the automatic
    // step is fractional for most sizes): each is the centre nearest to
    // its place on the regular spacing.
    let mut v: Vec<f64> = (0..n)
        .map(|i| {
            let at = i as f64 * step;
            offset + if centred { at.round() } else { at }
        })
        .collect();
    v.push(0.0);
    v.push(size);
    for &e in extra {
        let e = if centred { e.floor() + 0.5 } else { e };
        if e > 0.0 && e < size {
            v.push(e);
        }
    }
    v.sort_by(f64::total_cmp);
    // Drop lines closer than `min_gap` to the previous one, keeping the
    // ends: near-duplicates only make cells degenerate.
    let mut out: Vec<f64> = Vec::with_capacity(v.len());
    for x in v {
        match out.last() {
            Some(&last) if x - last < min_gap => {
                if x == size {
                    *out.last_mut().expect("not empty") = size;
                }
            }
            _ => out.push(x),
        }
    }
    // The centres of the outermost pixels are grid lines too, so the
    // border rows and columns of pixels can be pinned exactly.
    for c in [0.5, size - 0.5] {
        if c > 0.0 && c < size && !out.contains(&c) {
            out.retain(|&x| x == 0.0 || x == size || (x - c).abs() >= 0.25);
            out.push(c);
        }
    }
    out.sort_by(f64::total_cmp);
    out.dedup();
    if out.len() < 2 {
        out = vec![0.0, size];
    }
    out
}

/// Coordinates (x or y) shared by at least [`REFINE_COUNT`] points, bucketed
/// by `bucket` px: the mean of each full bucket.
pub fn crowded(coords: impl Iterator<Item = f64>, bucket: f64) -> Vec<f64> {
    let mut sums: std::collections::HashMap<i64, (f64, usize)> = Default::default();
    for c in coords {
        let e = sums.entry((c / bucket).floor() as i64).or_insert((0.0, 0));
        e.0 += c;
        e.1 += 1;
    }
    let mut v: Vec<f64> = sums
        .into_values()
        .filter(|&(_, n)| n >= REFINE_COUNT)
        .map(|(s, n)| s / n as f64)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

impl Grid {
    /// A grid of step `r` over `width × height`, with extra lines.
    /// Lines at multiples of `r` (pixel edges): the paper's layout.
    pub fn new(width: f64, height: f64, r: f64, extra_x: &[f64], extra_y: &[f64]) -> Self {
        let gap = (r * 0.25).max(0.5);
        Self {
            xs: lines(width, r, extra_x, gap, false),
            ys: lines(height, r, extra_y, gap, false),
        }
    }

    /// [`Grid::centred`] with the extra lines the paper adds where curve
    /// points crowd ([`crowded`]): the mesh every Restyle solve runs on,
    /// for constraints at `points`.
    pub fn around(width: f64, height: f64, r: f64, points: &[Point]) -> Self {
        Self::centred(
            width,
            height,
            r,
            &crowded(points.iter().map(|p| p.x), 1.0),
            &crowded(points.iter().map(|p| p.y), 1.0),
        )
    }

    /// Every line through pixel centres (0.5 + round(k·r), extra lines snapped to
    /// the nearest centre), plus the image edges. Each square between four
    /// neighbouring pixel centres then lies inside one mesh cell, where the
    /// map is bilinear — so reading the warped image bilinearly between pixel
    /// centres reproduces the map exactly instead of cutting across its kinks.
    pub fn centred(width: f64, height: f64, r: f64, extra_x: &[f64], extra_y: &[f64]) -> Self {
        // Snapped lines one pixel apart would double the rows along a
        // gently sloped curve; keep at most every other pixel centre.
        let gap = (r * 0.25).max(1.5);
        Self {
            xs: lines(width, r, extra_x, gap, true),
            ys: lines(height, r, extra_y, gap, true),
        }
    }

    /// Number of columns.
    pub fn nx(&self) -> usize {
        self.xs.len()
    }

    /// Number of rows.
    pub fn ny(&self) -> usize {
        self.ys.len()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nx() * self.ny()
    }

    /// No nodes (never, for a built grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of node (i, j), row-major.
    pub fn node(&self, i: usize, j: usize) -> usize {
        j * self.nx() + i
    }

    /// Whether node (i, j) is on the image border: the edge itself or the
    /// centre line of the outermost pixels, both held to the identity.
    pub fn on_border(&self, i: usize, j: usize) -> bool {
        let edge = |k: usize, n: usize, lines: &[f64]| {
            k == 0 || k + 1 == n || lines[k] <= 0.5 || lines[k] >= lines[n - 1] - 0.5
        };
        edge(i, self.nx(), &self.xs) || edge(j, self.ny(), &self.ys)
    }

    /// Cell containing `x` along one axis and the fraction across it.
    pub fn locate(lines: &[f64], x: f64) -> (usize, f64) {
        let k = lines.partition_point(|&l| l <= x).clamp(1, lines.len() - 1) - 1;
        let t = ((x - lines[k]) / (lines[k + 1] - lines[k])).clamp(0.0, 1.0);
        (k, t)
    }

    /// The four nodes around a point and their bilinear weights.
    pub fn weights(&self, x: f64, y: f64) -> [(usize, f64); 4] {
        let (i, tx) = Self::locate(&self.xs, x);
        let (j, ty) = Self::locate(&self.ys, y);
        [
            (self.node(i, j), (1.0 - tx) * (1.0 - ty)),
            (self.node(i + 1, j), tx * (1.0 - ty)),
            (self.node(i, j + 1), (1.0 - tx) * ty),
            (self.node(i + 1, j + 1), tx * ty),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_grid_includes_border() {
        let g = Grid::new(10.0, 7.0, 4.0, &[], &[]);
        assert_eq!(g.xs, vec![0.0, 0.5, 4.0, 8.0, 9.5, 10.0]);
        assert_eq!(g.ys, vec![0.0, 0.5, 4.0, 6.5, 7.0]);
        assert!(g.on_border(1, 2) && g.on_border(4, 2) && !g.on_border(2, 2));
    }

    #[test]
    fn centred_grid_lines_sit_on_pixel_centres() {
        let g = Grid::centred(10.0, 12.0, 4.0, &[], &[6.2, 9.1]);
        assert_eq!(g.xs, vec![0.0, 0.5, 4.5, 8.5, 9.5, 10.0]);
        // 6.2 snaps to 6.5; 9.5 is one pixel from 8.5, so it gives way.
        assert_eq!(g.ys, vec![0.0, 0.5, 4.5, 6.5, 8.5, 11.5, 12.0]);
        // A fractional step (the automatic one at 1600 px is 4.27) too.
        let g = Grid::centred(20.0, 8.0, 4.27, &[], &[]);
        assert_eq!(g.xs, vec![0.0, 0.5, 4.5, 9.5, 13.5, 17.5, 19.5, 20.0]);
    }

    #[test]
    fn crowded_rows_are_added() {
        let pts = (0..30).map(|i| 5.3 + 0.01 * (i % 3) as f64);
        let extra = crowded(pts, 1.0);
        assert_eq!(extra.len(), 1);
        let g = Grid::new(20.0, 20.0, 4.0, &[], &extra);
        assert!(g.ys.iter().any(|&y| (y - extra[0]).abs() < 1e-12));
    }

    #[test]
    fn weights_interpolate_position() {
        let g = Grid::new(16.0, 16.0, 4.0, &[], &[3.0]);
        let w = g.weights(5.0, 3.5);
        let sum: f64 = w.iter().map(|&(_, w)| w).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        let x: f64 = w.iter().map(|&(n, w)| w * g.xs[n % g.nx()]).sum();
        let y: f64 = w.iter().map(|&(n, w)| w * g.ys[n / g.nx()]).sum();
        assert!((x - 5.0).abs() < 1e-12 && (y - 3.5).abs() < 1e-12);
    }
}
