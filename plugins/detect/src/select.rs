//! Choosing each key curve among the image's edges (paper Fig. 4).
//!
//! The registered template curve is walked in stations 3 px apart; at each
//! station the candidates are edge points of the quadric pieces inside the
//! curve's search band (the paper's parallelogram between the registered
//! key points) whose tangent agrees with the curve's. A dynamic programme
//! over stations × 1-px offsets across the band then picks one candidate
//! (or none) per station: covered stations are rewarded, moving between
//! neighbouring stations costs the square of the offset change, which is
//! limited across gaps as well as along edges, so the result follows one
//! edge as far as it goes and picks up only an edge it could have run on
//! to — the candidate with the largest coverage of edge points, under the
//! curve's position (band) and shape (tangent, continuity) constraints.

/// An edge point with the unit tangent of its quadric piece.
#[derive(Clone, Copy, Debug)]
pub struct EdgePoint {
    /// Position, working pixels.
    pub pos: [f64; 2],
    /// Unit tangent.
    pub tangent: [f64; 2],
}

/// A uniform grid over edge points for neighbourhood queries.
pub struct PointIndex {
    cell: f64,
    cols: usize,
    rows: usize,
    cells: Vec<Vec<u32>>,
    /// The points.
    pub points: Vec<EdgePoint>,
}

impl PointIndex {
    /// Index points over a `width × height` area.
    pub fn new(points: Vec<EdgePoint>, width: f64, height: f64) -> Self {
        let cell = 8.0;
        let (cols, rows) = (
            (width / cell).ceil() as usize + 1,
            (height / cell).ceil() as usize + 1,
        );
        let mut cells = vec![Vec::new(); cols * rows];
        for (k, p) in points.iter().enumerate() {
            let (i, j) = ((p.pos[0] / cell) as usize, (p.pos[1] / cell) as usize);
            if i < cols && j < rows {
                cells[j * cols + i].push(k as u32);
            }
        }
        Self {
            cell,
            cols,
            rows,
            cells,
            points,
        }
    }

    /// Points within `r` of `q`.
    pub fn near(&self, q: [f64; 2], r: f64, out: &mut Vec<EdgePoint>) {
        out.clear();
        let lo = |v: f64| ((v - r) / self.cell).floor().max(0.0) as usize;
        let hi = |v: f64, n: usize| (((v + r) / self.cell).floor().max(0.0) as usize).min(n - 1);
        for j in lo(q[1])..=hi(q[1], self.rows) {
            for i in lo(q[0])..=hi(q[0], self.cols) {
                for &k in &self.cells[j * self.cols + i] {
                    let p = self.points[k as usize];
                    if (p.pos[0] - q[0]).hypot(p.pos[1] - q[1]) <= r {
                        out.push(p);
                    }
                }
            }
        }
    }
}

/// The curve found along one registered template curve.
#[derive(Clone, Debug)]
pub struct Traced {
    /// Points of the result, one per station from the first to the last
    /// station with an edge (gaps between interpolated).
    pub points: Vec<[f64; 2]>,
    /// Per point, whether an edge point backs it (false in a gap).
    pub backed: Vec<bool>,
    /// Fraction of stations backed by an edge point.
    pub coverage: f64,
}

pub(crate) const STEP: f64 = 3.0;

/// Largest offset change between neighbouring stations (px; offsets are
/// whole pixels, as the 3.5 px of the programme before allowed).
const MAX_JUMP: i64 = 3;

/// Resample a polyline every `step` along its length; returns positions
/// and unit tangents.
pub fn stations(poly: &[[f64; 2]], step: f64) -> Vec<([f64; 2], [f64; 2])> {
    let mut out = Vec::new();
    let mut carry = 0.0;
    for w in poly.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        if len < 1e-9 {
            continue;
        }
        let t = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
        let mut s = carry;
        while s <= len {
            out.push(([a[0] + t[0] * s, a[1] + t[1] * s], t));
            s += step;
        }
        carry = s - len;
    }
    out
}

/// Trace one curve: `poly` is the registered template curve, `band` the
/// search half-width, `axis` an optional fixed direction the edges must
/// follow (horizontal/vertical constraints), else the curve's own tangent.
pub fn trace(index: &PointIndex, poly: &[[f64; 2]], band: f64, axis: Option<[f64; 2]>) -> Traced {
    let st = stations(poly, STEP);
    let n = st.len();
    if n < 2 {
        return Traced {
            points: poly.to_vec(),
            backed: vec![false; poly.len()],
            coverage: 0.0,
        };
    }
    // Candidates per station: offsets along the normal, 1-px bins.
    let mut near = Vec::new();
    let mut cands: Vec<Vec<f64>> = Vec::with_capacity(n);
    for &(q, t) in &st {
        let nrm = [-t[1], t[0]];
        let dir = axis.unwrap_or(t);
        index.near(q, band + STEP, &mut near);
        let mut offs: Vec<f64> = near
            .iter()
            .filter(|e| {
                let d = [e.pos[0] - q[0], e.pos[1] - q[1]];
                let along = d[0] * t[0] + d[1] * t[1];
                let across = d[0] * nrm[0] + d[1] * nrm[1];
                along.abs() <= STEP * 0.5 + 0.5
                    && across.abs() <= band
                    && (e.tangent[0] * dir[0] + e.tangent[1] * dir[1]).abs() >= 0.87
            })
            .map(|e| {
                let d = [e.pos[0] - q[0], e.pos[1] - q[1]];
                (d[0] * nrm[0] + d[1] * nrm[1]).round()
            })
            .collect();
        offs.sort_by(f64::total_cmp);
        offs.dedup();
        cands.push(offs);
    }
    let offset = choose(&cands, band);
    let covered = offset.iter().filter(|o| o.is_some()).count();
    // Gaps: offsets interpolated between covered neighbours, held at ends.
    let known: Vec<(usize, f64)> = offset
        .iter()
        .enumerate()
        .filter_map(|(i, o)| o.map(|v| (i, v)))
        .collect();
    let fill = |i: usize| -> f64 {
        if known.is_empty() {
            return 0.0;
        }
        let after = known.partition_point(|&(j, _)| j < i);
        match (after.checked_sub(1).map(|a| known[a]), known.get(after)) {
            (Some((a, va)), Some(&(b, vb))) if b > a => {
                va + (vb - va) * (i - a) as f64 / (b - a) as f64
            }
            (Some((_, va)), _) => va,
            (None, Some(&(_, vb))) => vb,
            (None, None) => 0.0,
        }
    };
    // Ends without edges are not invented: the curve stops where the
    // edges stop (unless too little is left to be a curve).
    let (first, last) = match (known.first(), known.last()) {
        (Some(&(a, _)), Some(&(b, _))) if (b - a + 1) * 10 >= n * 3 => (a, b),
        _ => (0, n - 1),
    };
    let points = st
        .iter()
        .enumerate()
        .take(last + 1)
        .skip(first)
        .map(|(i, &(q, t))| {
            let d = offset[i].unwrap_or_else(|| fill(i));
            [q[0] - t[1] * d, q[1] + t[0] * d]
        })
        .collect();
    let backed = (first..=last).map(|i| offset[i].is_some()).collect();
    Traced {
        points,
        backed,
        coverage: covered as f64 / n as f64,
    }
}

/// Per station, the offset of the edge point taken, or none: the path
/// over stations × 1-px offsets across the band that earns the most
/// covered stations. Between neighbouring stations the offset moves by at
/// most [`MAX_JUMP`] px and pays for it, across gaps too: a curve leaves
/// an edge and meets the next one where it could have run on smoothly,
/// not anywhere in the band.
fn choose(cands: &[Vec<f64>], band: f64) -> Vec<Option<f64>> {
    const REWARD: f64 = -1.0;
    const SWITCH: f64 = 0.4;
    const JUMP: f64 = 0.15;
    let n = cands.len();
    let half = band.ceil() as i64;
    let width = (2 * half + 1) as usize;
    let prior = |o: i64| 0.3 * (o as f64).abs() / band;
    // State index: offset bin × 2 (+0 on an edge, +1 in a gap).
    let states = 2 * width;
    let mut cost = vec![f64::INFINITY; states];
    let mut next = vec![f64::INFINITY; states];
    let mut back: Vec<u32> = vec![0; n * states];
    let mut on_edge = vec![false; width];
    let mark = |c: &[f64], on: &mut Vec<bool>| {
        on.iter_mut().for_each(|v| *v = false);
        for &d in c {
            let k = d as i64 + half;
            if (0..width as i64).contains(&k) {
                on[k as usize] = true;
            }
        }
    };
    mark(&cands[0], &mut on_edge);
    for k in 0..width {
        if on_edge[k] {
            cost[2 * k] = REWARD + prior(k as i64 - half);
        }
        cost[2 * k + 1] = 0.0;
    }
    for s in 1..n {
        mark(&cands[s], &mut on_edge);
        for k in 0..width {
            let lo = (k as i64 - MAX_JUMP).max(0) as usize;
            let hi = ((k as i64 + MAX_JUMP) as usize).min(width - 1);
            for gap in [false, true] {
                if !gap && !on_edge[k] {
                    next[2 * k] = f64::INFINITY;
                    continue;
                }
                let mut best = (f64::INFINITY, 0u32);
                for j in lo..=hi {
                    let step = JUMP * ((k as f64) - (j as f64)).powi(2);
                    for was_gap in [false, true] {
                        let from = 2 * j + was_gap as usize;
                        let v = cost[from] + step + if was_gap != gap { SWITCH } else { 0.0 };
                        if v < best.0 {
                            best = (v, from as u32);
                        }
                    }
                }
                let here = if gap {
                    0.0
                } else {
                    REWARD + prior(k as i64 - half)
                };
                next[2 * k + gap as usize] = best.0 + here;
                back[s * states + 2 * k + gap as usize] = best.1;
            }
        }
        std::mem::swap(&mut cost, &mut next);
    }
    let mut state = (0..states)
        .min_by(|&a, &b| cost[a].total_cmp(&cost[b]))
        .unwrap_or(1);
    let mut offset = vec![None; n];
    for s in (0..n).rev() {
        if state % 2 == 0 {
            offset[s] = Some((state / 2) as f64 - half as f64);
        }
        state = back[s * states + state] as usize;
    }
    offset
}

/// Distance (px, chamfer 3-4 approximation of Euclidean) from every pixel
/// to the nearest edge point: scores a placement of the template in one
/// lookup per template point.
pub struct DistanceMap {
    width: usize,
    height: usize,
    d: Vec<f32>,
}

impl DistanceMap {
    /// The map of these points over `width × height`.
    pub fn new(points: &[EdgePoint], width: usize, height: usize) -> Self {
        let mut d = vec![f32::INFINITY; width * height];
        for p in points {
            let (x, y) = (p.pos[0] as usize, p.pos[1] as usize);
            if x < width && y < height {
                d[y * width + x] = 0.0;
            }
        }
        let (a, b) = (1.0f32, std::f32::consts::SQRT_2);
        for y in 0..height {
            for x in 0..width {
                let i = y * width + x;
                let mut v = d[i];
                if x > 0 {
                    v = v.min(d[i - 1] + a);
                }
                if y > 0 {
                    v = v.min(d[i - width] + a);
                    if x > 0 {
                        v = v.min(d[i - width - 1] + b);
                    }
                    if x + 1 < width {
                        v = v.min(d[i - width + 1] + b);
                    }
                }
                d[i] = v;
            }
        }
        for y in (0..height).rev() {
            for x in (0..width).rev() {
                let i = y * width + x;
                let mut v = d[i];
                if x + 1 < width {
                    v = v.min(d[i + 1] + a);
                }
                if y + 1 < height {
                    v = v.min(d[i + width] + a);
                    if x + 1 < width {
                        v = v.min(d[i + width + 1] + b);
                    }
                    if x > 0 {
                        v = v.min(d[i + width - 1] + b);
                    }
                }
                d[i] = v;
            }
        }
        Self { width, height, d }
    }

    /// Distance at a point; `far` outside the image.
    pub fn at(&self, p: [f64; 2], far: f32) -> f32 {
        if p[0] < 0.0 || p[1] < 0.0 {
            return far;
        }
        let (x, y) = (p[0] as usize, p[1] as usize);
        if x >= self.width || y >= self.height {
            return far;
        }
        self.d[y * self.width + x].min(far)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_the_edge_inside_the_band_and_ignores_a_crossing_one() {
        // The true line is 9 px below the registered guess; a vertical edge
        // crosses it (wrong tangent) and a parallel one lies outside the band.
        let mut pts = Vec::new();
        for i in 0..300 {
            let x = 100.0 + i as f64;
            pts.push(EdgePoint {
                pos: [x, 209.0],
                tangent: [1.0, 0.0],
            });
            pts.push(EdgePoint {
                pos: [x, 240.0],
                tangent: [1.0, 0.0],
            });
        }
        for j in 0..80 {
            pts.push(EdgePoint {
                pos: [250.0, 170.0 + j as f64],
                tangent: [0.0, 1.0],
            });
        }
        let index = PointIndex::new(pts, 500.0, 400.0);
        let guess = [[110.0, 200.0], [390.0, 200.0]];
        let t = trace(&index, &guess, 20.0, None);
        assert!(t.coverage > 0.95, "{}", t.coverage);
        assert!(
            t.points.iter().all(|p| (p[1] - 209.0).abs() < 0.6),
            "{:?}",
            &t.points[..5]
        );
    }

    #[test]
    fn a_trace_does_not_leap_across_a_gap_onto_another_edge() {
        // Edge A at y = 200 stops at x = 250; after a gap of eight
        // stations it runs on as C at y = 203. B at y = 235 fills the gap,
        // inside the band around the guess at y = 215 too. Reaching B from
        // A, or C from B, means a step of 32–35 px, more than the trace
        // may drift over the gap: it takes A and C and leaves B out.
        let mut pts = Vec::new();
        let mut edge = |x: std::ops::RangeInclusive<i32>, y: f64| {
            for x in x {
                pts.push(EdgePoint {
                    pos: [x as f64, y],
                    tangent: [1.0, 0.0],
                });
            }
        };
        edge(100..=250, 200.0);
        edge(253..=274, 235.0);
        edge(277..=376, 203.0);
        let index = PointIndex::new(pts, 500.0, 400.0);
        let t = trace(&index, &[[100.0, 215.0], [376.0, 215.0]], 22.0, None);
        assert!(
            t.points.iter().all(|p| p[1] < 204.0),
            "{:?}",
            t.points.iter().find(|p| p[1] >= 204.0)
        );
        assert!(t.points.first().unwrap()[0] < 102.0);
        assert!(t.points.last().unwrap()[0] > 372.0);
    }
}
