//! The height search: before the non-rigid step, the template's part
//! above the arches is stretched in height and leaned to the edges'
//! chamfer distance ([`stretch`]); where the template names a waist, its
//! glasshouse above it is then stretched on its own ([`glasshouse`]).
//! On a plain background the silhouette's top says how tall the vehicle
//! is, and both searches prefer the heights that agree with it ([`RoofHold`]).

use crate::frame::Frame;
use crate::select::DistanceMap;
use crate::tuning::{RISE_SLACK, RISE_TOL};

/// How far the silhouette rises above the wheel centres
/// (`silhouette::rise_above`, wheelbases) and the template's points that
/// should reach it: its `topmost` curves (the roof), between the axles.
pub(crate) struct RoofHold {
    pub(crate) at: f64,
    pub(crate) top: Vec<[f64; 2]>,
}

impl RoofHold {
    /// Whether the template's top, placed by `f`, is within [`RISE_TOL`]
    /// of the silhouette's.
    fn holds(&self, f: &Frame) -> bool {
        let top = self
            .top
            .iter()
            .map(|&p| f.lifted(p))
            .filter(|p| (0.0..=1.0).contains(&p[0]))
            .map(|p| -p[1])
            .fold(f64::NEG_INFINITY, f64::max);
        (top - self.at).abs() <= RISE_TOL
    }
}

/// The cheapest frame of a search, and the cheapest whose top agrees with
/// the silhouette's ([`RoofHold`]); the second wins where it costs at most
/// [`RISE_SLACK`] times the first. Edges alone leave a roof's height
/// ambiguous (the belt and the window sill are long straight edges too,
/// and a stretch that puts the roof on the belt may cost less); where the
/// silhouette is known it settles it, unless the edges clearly disagree
/// (the silhouette's top is then something else: a pole, a gradient
/// wall, paint the colour of the background).
struct Best<'r> {
    rise: Option<&'r RoofHold>,
    any: (f32, Frame),
    agreeing: Option<(f32, Frame)>,
}

impl<'r> Best<'r> {
    fn new(rise: Option<&'r RoofHold>, cost: f32, f: Frame) -> Self {
        let mut b = Self {
            rise,
            any: (cost, f),
            agreeing: None,
        };
        b.offer(cost, f);
        b
    }

    fn offer(&mut self, cost: f32, f: Frame) {
        if cost < self.any.0 {
            self.any = (cost, f);
        }
        if self.rise.is_some_and(|r| r.holds(&f)) && self.agreeing.is_none_or(|(c, _)| cost < c) {
            self.agreeing = Some((cost, f));
        }
    }

    fn frame(&self) -> Frame {
        match self.agreeing {
            Some((c, f)) if f64::from(c) <= RISE_SLACK * f64::from(self.any.0) => f,
            _ => self.any.1,
        }
    }
}

/// The frame with the template's upper part — everything above `pivot`
/// in frame y — stretched in height and leaned so that the template's
/// points come closest to the edges (chamfer distance). Below the pivot
/// (wheel arches, rocker, the bumpers' feet) the template stays as the
/// wheels placed it: a car's arches are round whatever its height.
/// Stretching them with the cabin, as the whole-template search before
/// did, made a tall drawing's arches pull the search towards a low roof:
/// on the cartoon sketch, padded by 4 % or recompressed, the roof was
/// placed on the window sill (docs/benchmarks.md).
pub(crate) fn stretch(
    frame: Frame,
    pivot: f64,
    samples: &[[f64; 2]],
    distances: &DistanceMap,
    rise: Option<&RoofHold>,
) -> Frame {
    let with = |height: f64, lean: f64| Frame {
        pivot,
        height,
        lean,
        ..frame
    };
    let cost = |f: &Frame| chamfer_cost(f, samples, distances);
    let mut best = Best::new(rise, cost(&frame), frame);
    // Upper part 0.45 to 2.5 times the template's height: at 0.45 the
    // template's roof is at a convertible's windscreen top; lower, a load
    // bed or bonnet line could pass for the roof.
    let heights = || (0..=41).map(|k| 0.45 + 0.05 * k as f64);
    let leans = || (-5..=5).map(|k| 0.05 * k as f64);
    for h in heights() {
        for s in leans() {
            let f = with(h, s);
            best.offer(cost(&f), f);
        }
    }
    let found = best.frame();
    if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
        let row: Vec<String> = heights()
            .map(|h| {
                let m = leans()
                    .map(|s| cost(&with(h, s)))
                    .fold(f32::INFINITY, f32::min);
                format!("{h:.2}:{:.0}", m / 1000.0)
            })
            .collect();
        eprintln!(
            "stretch u={:?}: height {:.2} lean {:.2} (rise {:?}, edges alone {:.2}); cost/1000 by height {}",
            frame.u.map(f64::round),
            found.height,
            found.lean,
            rise.map(|r| r.at),
            best.any.1.height,
            row.join(" ")
        );
    }
    found
}

/// The sum of squared distances from the template's points, placed by
/// `f`, to the nearest edges, each capped at 0.05 wheelbases.
fn chamfer_cost(f: &Frame, samples: &[[f64; 2]], distances: &DistanceMap) -> f32 {
    let far = (0.05 * f.scale()) as f32;
    samples
        .iter()
        .map(|&p| {
            let d = distances.at(f.apply(p), far);
            d * d
        })
        .sum()
}

/// The frame with the glasshouse — the template above `waist` — stretched
/// on its own, 1 to 2.6 times the rest's stretch, where the chamfer
/// distance says so: a van's or a minibus's windows are tall over a car's
/// body, and one stretch for both left the car template's roof on the
/// window sill (the chamfer cost preferred the window band to the 1.6×
/// stretch the roof needed). Lower glasshouses are the single stretch's
/// (a sports car is low all over).
pub(crate) fn glasshouse(
    frame: Frame,
    waist: f64,
    samples: &[[f64; 2]],
    distances: &DistanceMap,
    rise: Option<&RoofHold>,
) -> Frame {
    let cost = |f: &Frame| chamfer_cost(f, samples, distances);
    let mut best = Best::new(rise, cost(&frame), frame);
    for k in 0..=41 {
        let height = 0.45 + 0.05 * k as f64;
        for q in [1.0, 1.15, 1.3, 1.5, 1.75, 2.0, 2.3, 2.6] {
            let f = Frame {
                height,
                waist,
                upper: q * height,
                ..frame
            };
            best.offer(cost(&f), f);
        }
    }
    let found = best.frame();
    for k in -5..=5 {
        let f = Frame {
            lean: 0.05 * k as f64,
            ..found
        };
        best.offer(cost(&f), f);
    }
    let found = best.frame();
    if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
        eprintln!(
            "glasshouse: height {:.2} upper {:.2} lean {:.2}, cost {:.0} (single stretch {:.0})",
            found.height,
            found.upper,
            found.lean,
            cost(&found),
            cost(&frame)
        );
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::select::EdgePoint;

    /// Horizontal edges from x = 60 to 540 px at pixel rows `rows`; the
    /// frame puts its wheelbase (400 px) from x = 100 and its y = 0 at
    /// row 500.
    fn lines(rows: &[usize]) -> DistanceMap {
        let pts: Vec<EdgePoint> = rows
            .iter()
            .flat_map(|&y| {
                (60..540).map(move |x| EdgePoint {
                    pos: [x as f64, y as f64],
                    tangent: [1.0, 0.0],
                })
            })
            .collect();
        DistanceMap::new(&pts, 700, 700)
    }

    /// A template of a roof at −0.5 (21 points) over a belt at −0.3 (16);
    /// the picture's roof is 2 px higher, its belt where the template's
    /// is, and a sill 2 px under where a squeezed template (height 0.5)
    /// puts the belt, with the roof on the picture's belt. By edges alone
    /// the squeeze costs less (16 points 2 px off against 21): the roof
    /// is put on the belt. The silhouette's top at the roof settles it.
    #[test]
    fn the_silhouettes_top_holds_the_roof_at_its_height() {
        let frame = Frame::affine([100.0, 500.0], [400.0, 0.0], [0.0, 400.0]);
        let roof: Vec<[f64; 2]> = (0..=20).map(|k| [k as f64 / 20.0, -0.5]).collect();
        let belt = (4..=19).map(|k| [k as f64 / 20.0, -0.3]);
        let samples: Vec<[f64; 2]> = roof.iter().copied().chain(belt).collect();
        let distances = lines(&[298, 380, 422]);
        let pivot = -0.1;
        let roof_at = |f: &Frame| -f.lifted([0.5, -0.5])[1];
        let alone = stretch(frame, pivot, &samples, &distances, None);
        assert!(
            (roof_at(&alone) - 0.3).abs() < 1e-9,
            "edges alone put the roof at {:.2}, not on the belt",
            roof_at(&alone)
        );
        let rise = |at| RoofHold {
            at,
            top: roof.clone(),
        };
        let held = stretch(frame, pivot, &samples, &distances, Some(&rise(0.5)));
        assert!(
            (roof_at(&held) - 0.5).abs() < 1e-9,
            "roof at {:.2}",
            roof_at(&held)
        );
        // A silhouette whose top no frame near the edges reaches (a pole
        // behind the car) is overruled by them.
        let pole = stretch(frame, pivot, &samples, &distances, Some(&rise(0.9)));
        assert!((roof_at(&pole) - 0.3).abs() < 1e-9, "{:.2}", roof_at(&pole));
    }
}
