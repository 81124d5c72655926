//! Chains: edge pixels linked into ordered lists of 8-connected points
//! (paper Fig. 2), split where three or more branches meet.

use crate::edges::Edges;

/// An ordered run of edge pixels (pixel centres, working scale).
pub type Chain = Vec<[f64; 2]>;

const NEIGHBOURS: [(i64, i64); 8] = [
    // 4-neighbours first: a staircase is followed step by step instead of
    // cutting its corners, which would leave stray pixels behind.
    (1, 0),
    (0, 1),
    (-1, 0),
    (0, -1),
    (1, 1),
    (-1, 1),
    (-1, -1),
    (1, -1),
];

/// Link edge pixels into chains of at least `min_len` points.
pub fn link(edges: &Edges, min_len: usize) -> Vec<Chain> {
    let (w, h) = (edges.width as i64, edges.height as i64);
    let idx = |x: i64, y: i64| (y * w + x) as usize;
    let mut used = vec![false; edges.edge.len()];
    let free = |used: &[bool], x: i64, y: i64| edges.is_edge(x, y) && !used[idx(x, y)];
    let degree = |x: i64, y: i64| {
        NEIGHBOURS
            .iter()
            .filter(|(dx, dy)| edges.is_edge(x + dx, y + dy))
            .count()
    };
    // Junction pixels end chains; they are not part of any chain, and a
    // chain that reaches one of their neighbours stops there, so it cannot
    // turn the corner into another branch.
    let mut near_junction = vec![false; edges.edge.len()];
    for y in 0..h {
        for x in 0..w {
            if edges.is_edge(x, y) && degree(x, y) >= 3 && is_junction(edges, x, y) {
                used[idx(x, y)] = true;
                for (dx, dy) in NEIGHBOURS {
                    if edges.is_edge(x + dx, y + dy) {
                        near_junction[idx(x + dx, y + dy)] = true;
                    }
                }
            }
        }
    }
    let mut chains = Vec::new();
    // Start at ends first (pixels with one free neighbour), then loops.
    for pass in 0..2 {
        for y in 0..h {
            for x in 0..w {
                if !free(&used, x, y) {
                    continue;
                }
                let nfree = NEIGHBOURS
                    .iter()
                    .filter(|(dx, dy)| free(&used, x + dx, y + dy))
                    .count();
                if pass == 0 && nfree > 1 {
                    continue;
                }
                let mut chain = vec![[x as f64 + 0.5, y as f64 + 0.5]];
                used[idx(x, y)] = true;
                let (mut cx, mut cy) = (x, y);
                while let Some(&(dx, dy)) = NEIGHBOURS
                    .iter()
                    .find(|(dx, dy)| free(&used, cx + dx, cy + dy))
                {
                    cx += dx;
                    cy += dy;
                    used[idx(cx, cy)] = true;
                    chain.push([cx as f64 + 0.5, cy as f64 + 0.5]);
                    if near_junction[idx(cx, cy)] {
                        break;
                    }
                }
                if chain.len() >= min_len {
                    chains.push(chain);
                }
            }
        }
    }
    chains
}

/// A pixel where three branches meet: its edge neighbours fall into three
/// or more separate runs around it (a thick corner is one run, not a
/// junction).
fn is_junction(edges: &Edges, x: i64, y: i64) -> bool {
    const RING: [(i64, i64); 8] = [
        (1, 0),
        (1, 1),
        (0, 1),
        (-1, 1),
        (-1, 0),
        (-1, -1),
        (0, -1),
        (1, -1),
    ];
    let on: Vec<bool> = RING
        .iter()
        .map(|(dx, dy)| edges.is_edge(x + dx, y + dy))
        .collect();
    let runs = (0..8).filter(|&k| on[k] && !on[(k + 7) % 8]).count();
    runs >= 3
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edges_from(w: usize, h: usize, pts: &[(usize, usize)]) -> Edges {
        let mut edge = vec![false; w * h];
        for &(x, y) in pts {
            edge[y * w + x] = true;
        }
        Edges {
            width: w,
            height: h,
            magnitude: vec![1.0; w * h],
            direction: vec![[1.0, 0.0]; w * h],
            edge,
        }
    }

    #[test]
    fn a_line_is_one_ordered_chain() {
        let pts: Vec<(usize, usize)> = (2..30).map(|x| (x, 5 + x / 7)).collect();
        let c = link(&edges_from(40, 20, &pts), 5);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].len(), pts.len());
        for w in c[0].windows(2) {
            let d = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            assert!(d < 1.5, "consecutive points are neighbours");
        }
    }

    #[test]
    fn a_t_junction_splits_into_three() {
        let mut pts: Vec<(usize, usize)> = (2..38).map(|x| (x, 10)).collect();
        pts.extend((11..30).map(|y| (20, y)));
        let c = link(&edges_from(40, 32, &pts), 5);
        assert_eq!(
            c.len(),
            3,
            "{:?}",
            c.iter().map(|c| c.len()).collect::<Vec<_>>()
        );
    }
}
