//! Tyre growth: a wheel circle found by the Hough transform may be the
//! rim or the arch; the tyre is the concentric circle with lower-half
//! edge support, grown as a pair of one size.

use crate::edges::Edges;
use crate::hough::{self, Circle};
use crate::tuning::{TYRE_BELOW, TYRE_FLANK, TYRE_FLANK_SHARE, TYRE_NEAR, TYRE_RATIO, TYRE_WEAKER};

/// Both wheels grown to their tyres ([`tyre_radii`]). A car's two tyres
/// are one size (perspective changes that by a few per cent), so the pair
/// is the largest candidate of each within [`TYRE_RATIO`] of the other;
/// where no such pair exists, each wheel's own largest.
pub(crate) fn tyres_of(edges: &Edges, a: Circle, b: Circle) -> (Circle, Circle) {
    let (ra, rb) = (tyre_radii(edges, a), tyre_radii(edges, b));
    let (pa, pb) = ra
        .iter()
        .flat_map(|&x| rb.iter().map(move |&y| (x, y)))
        .filter(|&(x, y)| x.max(y) as f64 <= TYRE_RATIO * x.min(y) as f64)
        .max_by_key(|&(x, y)| (x + y, x))
        .unwrap_or((ra[0], rb[0]));
    let grown = |c: Circle, rho: usize| {
        hough::refine(
            edges,
            Circle {
                r: rho as f64 + 0.5,
                ..c
            },
        )
    };
    (grown(a, pa), grown(b, pb))
}

/// A rim and its tyre are concentric circles, and the arch above them
/// another; the template means the tyre. The tyre's lower half is always
/// seen against the ground or background, the arch never has one: the
/// candidates are the radii from [`TYRE_BELOW`] of the Hough's outward
/// (it may have taken the arch) whose lower-half edge support is a peak
/// over ±3 px and at least a third of the best there, with their flanks
/// carrying their share of it ([`TYRE_FLANK_SHARE`]), largest first (the
/// Hough radius where none is).
pub(crate) fn tyre_radii(edges: &Edges, c: Circle) -> Vec<usize> {
    let r_max = 2.1 * c.r;
    let bins = r_max.ceil() as usize + 2;
    let mut count = vec![0.0f64; bins];
    let mut flank_count = vec![0.0f64; bins];
    let flank = TYRE_FLANK.to_radians().cos();
    let (x0, x1) = (
        (c.cx - r_max).max(0.0) as usize,
        ((c.cx + r_max) as usize).min(edges.width),
    );
    let (y0, y1) = (
        c.cy.max(0.0) as usize,
        ((c.cy + r_max) as usize).min(edges.height),
    );
    for y in y0..y1 {
        for x in x0..x1 {
            let i = y * edges.width + x;
            if !edges.edge[i] {
                continue;
            }
            let (dx, dy) = (x as f64 + 0.5 - c.cx, y as f64 + 0.5 - c.cy);
            let d = dx.hypot(dy);
            if d < (TYRE_BELOW - 0.1) * c.r || d >= r_max || dy < 0.3 * d {
                continue;
            }
            let [cs, sn] = edges.direction[i].map(f64::from);
            if ((dx * cs + dy * sn) / d).abs() > 0.8 {
                count[d as usize] += 1.0;
                if dy <= flank * d {
                    flank_count[d as usize] += 1.0;
                }
            }
        }
    }
    // Lower sector: |angle from straight down| < acos(0.3) ≈ 72.5°; its
    // flanks leave out the ground contact ([`TYRE_FLANK`]).
    let arc = 2.0 * 0.3f64.acos();
    let flank_arc = 2.0 * (0.3f64.acos() - TYRE_FLANK.to_radians());
    let summed = |count: &[f64], rho: usize, arc: f64| -> f64 {
        // ±2 px: drawn tyres are often slightly elliptical.
        let s: f64 = count[rho.saturating_sub(2)..(rho + 3).min(bins)]
            .iter()
            .sum();
        s / (arc * rho.max(1) as f64)
    };
    let support = |rho: usize| summed(&count, rho, arc);
    let flanks = |rho: usize| summed(&flank_count, rho, flank_arc);
    let lo = (TYRE_BELOW * c.r) as usize;
    let hi = (r_max as usize).min(bins - 2);
    let best = (lo..hi).map(support).fold(0.0, f64::max);
    let mut radii: Vec<usize> = (lo..hi)
        .rev()
        .filter(|&rho| {
            let v = support(rho);
            // A peak over ±3 px: texture in the lower half (grass)
            // ripples the profile from pixel to pixel, a tyre's edge
            // stands out. With the pair rule of `tyres_of`, ±1 px took
            // the orchard photo's rear tyre at 96 px for 82, ±2 to ±4 px
            // all give 87 (without the rule: 101) — trials with the window
            // changed; `RESTYLE_DETECT_TRACE=1` prints the candidates.
            v >= (0.3 * best).max(0.25)
                && (1..=3).all(|k| v >= support(rho + k) && v >= support(rho.saturating_sub(k)))
                && flanks(rho) >= TYRE_FLANK_SHARE * v
        })
        .collect();
    // A larger candidate close to a clearly stronger smaller one is the
    // texture or shadow around a tyre, not the tyre: one contour stands
    // out, the ripples next to it are weaker ([`TYRE_NEAR`]).
    let all = radii.clone();
    radii.retain(|&a| {
        !all.iter().any(|&b| {
            b < a && a as f64 <= TYRE_NEAR * b as f64 && support(a) < TYRE_WEAKER * support(b)
        })
    });
    if radii.is_empty() {
        radii.push(c.r as usize);
    }
    if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
        eprintln!(
            "tyre_radii r={:.1} best={best:.2} candidates={radii:?} profile={:?}",
            c.r,
            (lo..hi)
                .step_by(3)
                .map(|r| (r, (support(r) * 100.0).round()))
                .collect::<Vec<_>>()
        );
    }
    radii
}
