//! Tyre growth: a wheel circle found by the Hough transform may be the
//! rim or the arch; the tyre is the concentric circle with lower-half
//! edge support, grown as a pair of one size.

use crate::edges::Edges;
use crate::hough::{self, Circle};
use crate::tuning::{
    TYRE_BELOW, TYRE_FLANK, TYRE_FLANK_SHARE, TYRE_FLOOR, TYRE_NEAR, TYRE_RATIO, TYRE_WEAKER,
};

/// Both wheels grown to their tyres ([`tyre_radii`]). A car's two tyres
/// are one size (perspective changes that by a few per cent), so the pair
/// is the largest candidate of each within [`TYRE_RATIO`] of the other;
/// where no such pair exists, each wheel's own largest.
pub(crate) fn tyres_of(edges: &Edges, a: Circle, b: Circle) -> (Circle, Circle) {
    let (fa, fb) = (Profile::of(edges, a), Profile::of(edges, b));
    let (mut ra, mut rb) = (fa.candidates(a), fb.candidates(b));
    // The two are one size: each wheel's candidates are joined by its
    // outline at the other's candidate sizes, where it shows one at all
    // (on a small picture enlarged, one tyre's lower edge may fall under
    // the candidates' bar while the other's clears it).
    let (ea, eb) = (
        rb.iter().filter_map(|&y| fa.partner(y)).collect::<Vec<_>>(),
        ra.iter().filter_map(|&x| fb.partner(x)).collect::<Vec<_>>(),
    );
    ra.extend(ea);
    rb.extend(eb);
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

/// Lower-half edge support of the circles concentric with a wheel
/// circle, per pixel of radius: all of the lower sector, and its flanks
/// ([`TYRE_FLANK`]).
struct Profile {
    count: Vec<f64>,
    flank_count: Vec<f64>,
    /// The radii searched: from [`TYRE_BELOW`] of the circle to 2.1 times it.
    lo: usize,
    hi: usize,
}

impl Profile {
    fn of(edges: &Edges, c: Circle) -> Self {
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
        Self {
            count,
            flank_count,
            lo: (TYRE_BELOW * c.r) as usize,
            hi: (r_max as usize).min(bins - 2),
        }
    }

    /// Support per unit of arc at `rho` (±2 px: drawn tyres are often
    /// slightly elliptical) over `arc` radians.
    fn summed(count: &[f64], rho: usize, arc: f64) -> f64 {
        let s: f64 = count[rho.saturating_sub(2)..(rho + 3).min(count.len())]
            .iter()
            .sum();
        s / (arc * rho.max(1) as f64)
    }

    /// Over the lower sector: |angle from straight down| < acos(0.3) ≈ 72.5°.
    fn support(&self, rho: usize) -> f64 {
        Self::summed(&self.count, rho, 2.0 * 0.3f64.acos())
    }

    /// Over its flanks, leaving out the ground contact ([`TYRE_FLANK`]).
    fn flanks(&self, rho: usize) -> f64 {
        let arc = 2.0 * (0.3f64.acos() - TYRE_FLANK.to_radians());
        Self::summed(&self.flank_count, rho, arc)
    }

    /// A peak over ±3 px.
    fn peak(&self, rho: usize) -> bool {
        let v = self.support(rho);
        (1..=3).all(|k| v >= self.support(rho + k) && v >= self.support(rho.saturating_sub(k)))
    }

    /// The candidates ([`tyre_radii`]).
    fn candidates(&self, c: Circle) -> Vec<usize> {
        let (lo, hi) = (self.lo, self.hi);
        let best = (lo..hi).map(|r| self.support(r)).fold(0.0, f64::max);
        let mut radii: Vec<usize> = (lo..hi)
            .rev()
            .filter(|&rho| {
                let v = self.support(rho);
                // A peak over ±3 px: texture in the lower half (grass)
                // ripples the profile from pixel to pixel, a tyre's edge
                // stands out. With the pair rule of `tyres_of`, ±1 px took
                // the orchard photo's rear tyre at 96 px for 82, ±2 to ±4
                // px all give 87 (without the rule: 101) — trials with the
                // window changed; `RESTYLE_DETECT_TRACE=1` prints the
                // candidates.
                v >= (0.3 * best).max(TYRE_FLOOR)
                    && self.peak(rho)
                    && self.flanks(rho) >= TYRE_FLANK_SHARE * v
            })
            .collect();
        // A larger candidate close to a clearly stronger smaller one is the
        // texture or shadow around a tyre, not the tyre: one contour stands
        // out, the ripples next to it are weaker ([`TYRE_NEAR`]).
        let all = radii.clone();
        radii.retain(|&a| {
            !all.iter().any(|&b| {
                b < a
                    && a as f64 <= TYRE_NEAR * b as f64
                    && self.support(a) < TYRE_WEAKER * self.support(b)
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
                    .map(|r| (r, (self.support(r) * 100.0).round()))
                    .collect::<Vec<_>>()
            );
        }
        radii
    }

    /// This wheel's tyre of the partner's size `rho`: the strongest radius
    /// within [`TYRE_RATIO`] of it that would be a candidate but for the
    /// bar relative to the wheel's best ring (`None` where there is none).
    fn partner(&self, rho: usize) -> Option<usize> {
        let (a, b) = (
            ((rho as f64 / TYRE_RATIO).ceil() as usize).max(self.lo),
            ((rho as f64 * TYRE_RATIO) as usize).min(self.hi.saturating_sub(1)),
        );
        (a..=b)
            .filter(|&r| {
                let v = self.support(r);
                v >= TYRE_FLOOR && self.peak(r) && self.flanks(r) >= TYRE_FLANK_SHARE * v
            })
            .max_by(|&x, &y| self.support(x).total_cmp(&self.support(y)))
    }
}

/// A rim and its tyre are concentric circles, and the arch above them
/// another; the template means the tyre. The tyre's lower half is always
/// seen against the ground or background, the arch never has one: the
/// candidates are the radii from [`TYRE_BELOW`] of the Hough's outward
/// (it may have taken the arch) whose lower-half edge support is a peak
/// over ±3 px and at least 0.3 of the best there and [`TYRE_FLOOR`],
/// with their flanks
/// carrying their share of it ([`TYRE_FLANK_SHARE`]), largest first (the
/// Hough radius where none is).
#[cfg(test)]
pub(crate) fn tyre_radii(edges: &Edges, c: Circle) -> Vec<usize> {
    Profile::of(edges, c).candidates(c)
}
