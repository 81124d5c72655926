//! Tyre growth: a wheel circle found by the Hough transform may be the
//! rim or the arch; the tyre is the concentric circle with lower-half
//! edge support, grown as a pair of one size ([`tyres_of`]). Where the
//! tyre's outline shows no edge (dark rubber on a dark shadow, a small
//! picture enlarged), a light rim inside dark rubber is grown to the
//! rubber's end by brightness instead ([`rim_to_tyre`]).

use crate::edges::Edges;
use crate::hough::{self, Circle};
use crate::raster::Rgbf;
use crate::tuning::{
    RIM_DARKER, RUBBER_END, TYRE_BELOW, TYRE_FLANK, TYRE_FLANK_SHARE, TYRE_FLOOR, TYRE_NEAR,
    TYRE_PROMINENCE, TYRE_RATIO, TYRE_WEAKER,
};

/// Both wheels grown to their tyres (`tyre_radii`, a test helper). A car's two tyres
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

    /// Whether the support at `rho` stands out of its surroundings: at
    /// least [`TYRE_PROMINENCE`] × the mean support 6–9 px away on the
    /// quieter side. A tyre's outline is one sharp ring (another ring
    /// beside it, a rim's or an arch's, raises one side only); the broad
    /// hump of a blurred ground shadow or wheel well around a tyre is
    /// raised on both, and peaks somewhere too.
    fn prominent(&self, rho: usize) -> bool {
        let side = |r: &mut dyn Iterator<Item = usize>| {
            let v: Vec<f64> = r
                .filter(|&r| r >= self.lo && r < self.hi)
                .map(|r| self.support(r))
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        let inner = side(&mut (6..=9).filter_map(|k| rho.checked_sub(k)));
        let outer = side(&mut (6..=9).map(|k| rho + k));
        // At the end of the radii searched one side is unseen: the ring
        // may stand out there, and counts as sharp.
        let quiet = match (inner, outer) {
            (Some(a), Some(b)) => a.min(b),
            _ => 0.0,
        };
        self.support(rho) >= TYRE_PROMINENCE * quiet
    }

    /// The candidates (as `tyre_radii` lists them).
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
        // Humps outside the largest sharp ring (the radii run from the
        // largest down) are the shadow or the well around a tyre; where no
        // ring is sharp (a tyre in grass), all stay.
        if let Some(&sharp) = radii.iter().find(|&&r| self.prominent(r)) {
            radii.retain(|&r| r <= sharp);
        }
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

/// Whether `c` is a light rim in dark rubber, and the tyre's radius
/// around it by brightness alone where the rubber's end is seen. A rim is
/// lighter just inside its circle (all round) than just outside (the
/// lower sides: the top is in the arch's dark well, the bottom often in
/// the shadow) by [`RIM_DARKER`] of itself; a tyre's circle is the other
/// way round, or even. The tyre ends where the brightness rises most
/// steeply going outward, along rays of the lower sides (0–60° below the
/// horizontal, both sides), by more than [`RUBBER_END`] of the rim's
/// brightness; the median over the rays that show one, when at least
/// 40 % do.
pub(crate) fn rim_to_tyre(rgb: &Rgbf, c: Circle) -> Rubber {
    let (w, h) = (rgb.width() as f64, rgb.height() as f64);
    let lum = |x: f64, y: f64| -> Option<f64> {
        if x < 0.0 || y < 0.0 || x + 1.0 >= w || y + 1.0 >= h {
            return None;
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let at = |dx: u32, dy: u32| {
            let p = rgb.get_pixel(x0 as u32 + dx, y0 as u32 + dy).0;
            0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64
        };
        Some(
            at(0, 0) * (1.0 - fx) * (1.0 - fy)
                + at(1, 0) * fx * (1.0 - fy)
                + at(0, 1) * (1.0 - fx) * fy
                + at(1, 1) * fx * fy,
        )
    };
    let ray = |deg: f64, k: f64| {
        let t = deg.to_radians();
        lum(c.cx + k * c.r * t.cos(), c.cy + k * c.r * t.sin())
    };
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (!v.is_empty()).then(|| v[v.len() / 2])
    };
    // y points down: positive angles are below the horizontal.
    let sides: Vec<f64> = (0..=10)
        .map(|k| 6.0 * k as f64)
        .flat_map(|a| [a, 180.0 - a])
        .collect();
    let all: Vec<f64> = (0..36).map(|k| 10.0 * k as f64).collect();
    let ring = |lo: f64, hi: f64, angles: &[f64]| {
        median(
            angles
                .iter()
                .flat_map(|&a| (0..4).filter_map(move |j| ray(a, lo + (hi - lo) * j as f64 / 3.0)))
                .collect(),
        )
    };
    let (Some(inside), Some(outside)) = (ring(0.75, 0.92, &all), ring(1.08, 1.25, &sides)) else {
        return Rubber::NotRim;
    };
    if outside > (1.0 - RIM_DARKER) * inside || inside - outside < 0.02 {
        return Rubber::NotRim;
    }
    // Steps of 0.05 radii from 1.1 to 2.05; the rise is taken over ±0.1.
    let ends: Vec<f64> = sides
        .iter()
        .filter_map(|&a| {
            let profile: Vec<Option<f64>> =
                (0..20).map(|i| ray(a, 1.1 + 0.05 * i as f64)).collect();
            (2..profile.len() - 2)
                .filter_map(|i| Some((i, profile[i + 2]? - profile[i - 2]?)))
                .filter(|&(_, rise)| rise > RUBBER_END * inside.max(0.05))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| 1.1 + 0.05 * i as f64)
        })
        .collect();
    if (ends.len() as f64) < 0.4 * sides.len() as f64 {
        return Rubber::Rim(None);
    }
    Rubber::Rim(median(ends).map(|k| k * c.r))
}

/// What brightness says of a wheel circle ([`rim_to_tyre`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Rubber {
    /// Not a light rim in dark rubber (a tyre, a drawn wheel, no wheel).
    NotRim,
    /// A rim, with its tyre's radius where the rubber's end is seen.
    Rim(Option<f64>),
}

/// Both wheels of a pair grown from rim to tyre by brightness, where the
/// edges could not ([`rim_to_tyre`]), keeping the pair one size: a growth
/// that leaves the two more than [`TYRE_RATIO`] apart is refused (a dark
/// pole across a tyre made it look like a rim), and a rim whose rubber's
/// end is unseen takes its partner's tyre when the two were one size.
pub(crate) fn rubber_pair(rgb: &Rgbf, a: Circle, b: Circle) -> (Circle, Circle) {
    let one_size = |x: f64, y: f64| x.max(y) <= TYRE_RATIO * x.min(y);
    let (ja, jb) = (rim_to_tyre(rgb, a), rim_to_tyre(rgb, b));
    if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
        eprintln!("rubber r {:.1} {ja:?}, r {:.1} {jb:?}", a.r, b.r);
    }
    // One wheel's radius from its own reading and its partner's.
    let grown = |own: Rubber, other: Rubber, r: f64, partner: f64| match (own, other) {
        (Rubber::Rim(Some(x)), Rubber::Rim(Some(_))) => x,
        (Rubber::Rim(Some(x)), Rubber::NotRim) if one_size(x, partner) => x,
        (Rubber::Rim(None), Rubber::Rim(Some(y))) if one_size(r, partner) => y,
        _ => r,
    };
    let (ra, rb) = (grown(ja, jb, a.r, b.r), grown(jb, ja, b.r, a.r));
    (Circle { r: ra, ..a }, Circle { r: rb, ..b })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A painted wheel at (100, 100): a light rim of radius 20 in black
    /// rubber to 30, under a dark well to 36 (upper half), over a dark
    /// shadow (below 120), on a light grey background; `rubber` and
    /// `rim` set the two brightnesses.
    fn wheel(rubber: f32, rim: f32) -> Rgbf {
        Rgbf::from_fn(200, 200, |x, y| {
            let (dx, dy) = (x as f32 + 0.5 - 100.0, y as f32 + 0.5 - 100.0);
            let d = dx.hypot(dy);
            let v = if d < 20.0 {
                rim
            } else if d < 30.0 {
                rubber
            } else if (d < 36.0 && dy < 0.0) || (y > 120 && dx.abs() < 15.0) {
                0.1
            } else {
                0.7
            };
            image::Rgb([v; 3])
        })
    }

    fn circle(r: f64) -> Circle {
        Circle {
            cx: 100.0,
            cy: 100.0,
            r,
            score: 1.0,
        }
    }

    #[test]
    fn a_light_rim_in_dark_rubber_grows_to_the_rubbers_end() {
        let img = wheel(0.08, 0.75);
        let Rubber::Rim(Some(r)) = rim_to_tyre(&img, circle(20.0)) else {
            panic!("a rim")
        };
        assert!((r - 30.0).abs() < 2.0, "{r}");
        // The same in low light (an eighth as bright): the tests are
        // relative to the rim's brightness.
        let dark = Rgbf::from_fn(200, 200, |x, y| {
            image::Rgb(img.get_pixel(x, y).0.map(|v| v / 8.0))
        });
        let Rubber::Rim(Some(r)) = rim_to_tyre(&dark, circle(20.0)) else {
            panic!("a rim in low light")
        };
        assert!((r - 30.0).abs() < 2.0, "{r}");
    }

    #[test]
    fn the_pair_stays_one_size() {
        // Two rims: both grown.
        let rims = wheel(0.08, 0.75);
        let (a, b) = rubber_pair(&rims, circle(20.0), circle(20.0));
        assert!(
            (a.r - 30.0).abs() < 2.0 && (b.r - 30.0).abs() < 2.0,
            "{a:?} {b:?}"
        );
        // A tyre (dark rubber to 30) beside a wheel whose circle at 30 is
        // a light disc in rubber to 45 (a dark pole across its tyre, say):
        // growing that one would leave the pair half as large again.
        let scene = Rgbf::from_fn(400, 200, |x, y| {
            let at = |cx: f32| (x as f32 + 0.5 - cx).hypot(y as f32 + 0.5 - 100.0);
            let (l, r) = (at(100.0), at(300.0));
            let v = if l < 20.0 || r < 30.0 {
                0.75
            } else if l < 30.0 || r < 45.0 {
                0.08
            } else {
                0.7
            };
            image::Rgb([v; 3])
        });
        let tyre = circle(30.0);
        let other = Circle { cx: 300.0, ..tyre };
        assert_eq!(rim_to_tyre(&scene, tyre), Rubber::NotRim);
        assert!(matches!(rim_to_tyre(&scene, other), Rubber::Rim(Some(_))));
        let (a, b) = rubber_pair(&scene, tyre, other);
        assert_eq!((a.r, b.r), (30.0, 30.0));
    }

    #[test]
    fn a_tyre_or_a_drawn_wheel_is_left_alone() {
        // The tyre's own circle: dark inside, lighter outside.
        assert_eq!(
            rim_to_tyre(&wheel(0.08, 0.75), circle(30.0)),
            Rubber::NotRim
        );
        // A line drawing's wheel: rubber as light as the rim.
        assert_eq!(
            rim_to_tyre(&wheel(0.75, 0.75), circle(20.0)),
            Rubber::NotRim
        );
        // A circle on a plain patch.
        assert_eq!(rim_to_tyre(&wheel(0.7, 0.7), circle(40.0)), Rubber::NotRim);
    }
}
