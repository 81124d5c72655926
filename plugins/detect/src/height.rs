//! The height search: before the non-rigid step, the template's part
//! above the arches is stretched in height and leaned to the edges'
//! chamfer distance ([`stretch`]); where the template names a waist, its
//! glasshouse above it is then stretched on its own ([`glasshouse`]).

use crate::frame::Frame;
use crate::select::DistanceMap;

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
) -> Frame {
    let with = |height: f64, lean: f64| Frame {
        pivot,
        height,
        lean,
        ..frame
    };
    let cost = |f: &Frame| chamfer_cost(f, samples, distances);
    let mut best = (cost(&frame), frame);
    // Upper part 0.45 to 2.5 times the template's height: at 0.45 the
    // template's roof is at a convertible's windscreen top; lower, a load
    // bed or bonnet line could pass for the roof.
    let heights = || (0..=41).map(|k| 0.45 + 0.05 * k as f64);
    let leans = || (-5..=5).map(|k| 0.05 * k as f64);
    for h in heights() {
        for s in leans() {
            let f = with(h, s);
            let c = cost(&f);
            if c < best.0 {
                best = (c, f);
            }
        }
    }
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
            "stretch u={:?}: height {:.2} lean {:.2}; cost/1000 by height {}",
            frame.u.map(f64::round),
            best.1.height,
            best.1.lean,
            row.join(" ")
        );
    }
    best.1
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
) -> Frame {
    let cost = |f: &Frame| chamfer_cost(f, samples, distances);
    let mut best = (cost(&frame), frame);
    for k in 0..=41 {
        let height = 0.45 + 0.05 * k as f64;
        for q in [1.0, 1.15, 1.3, 1.5, 1.75, 2.0, 2.3, 2.6] {
            let f = Frame {
                height,
                waist,
                upper: q * height,
                ..frame
            };
            let c = cost(&f);
            if c < best.0 {
                best = (c, f);
            }
        }
    }
    for k in -5..=5 {
        let f = Frame {
            lean: 0.05 * k as f64,
            ..best.1
        };
        let c = cost(&f);
        if c < best.0 {
            best = (c, f);
        }
    }
    if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
        eprintln!(
            "glasshouse: height {:.2} upper {:.2} lean {:.2}, cost {:.0} (single stretch {:.0})",
            best.1.height,
            best.1.upper,
            best.1.lean,
            best.0,
            cost(&frame)
        );
    }
    best.1
}
