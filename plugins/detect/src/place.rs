//! Placement: the template put on the picture by its anchor's frame,
//! stretched ([`crate::height`]), registered by CPD and traced curve by
//! curve; and what a placement costs when a product is told from its
//! mirror image.

use restyle_sdk::template::{Anchor, Orientation, Template};

use crate::anchor::AnchorFound;
use crate::frame::Frame;
use crate::height::{RoofHold, glasshouse, stretch};
use crate::register::{self, CpdParams, Deformation};
use crate::select::{self, DistanceMap, EdgePoint, PointIndex};
use crate::tuning::RISE_RANGE;
use crate::tuning::{
    ARCH_TOP, CORNER_ARM, CORNER_GAP, CORNER_REACH, CORNER_TURN, CPD_BETA, CPD_ITERATIONS,
    CPD_LAMBDA, CPD_OUTLIERS, CPD_REACH, CPD_SIGMA0, SILL_CLEAR, SILL_FOUND, SILL_SHARE, TOP_GAP,
    TOP_SHARE,
};

/// One placement of the template and what it found.
pub(crate) struct Fit {
    pub(crate) frame: Frame,
    pub(crate) deformation: Deformation,
    pub(crate) traced: Vec<(usize, select::Traced)>,
    pub(crate) score: f64,
    pub(crate) front_is: &'static str,
    /// Root-mean-square distance (frame units, capped at 0.05) from the
    /// template's samples to the nearest edge after the height search by
    /// edges alone (not held to the silhouette's top, `height::RoofHold`):
    /// how well the shape fits before the non-rigid step bends it.
    pub(crate) chamfer: f64,
}

impl Fit {
    /// What this placement costs when the two facings are weighed (lower
    /// is better): the chamfer distance, reduced by the share of the
    /// lines found on edges. See [`crate::tuning::FACING_COVERAGE`].
    pub(crate) fn facing_cost(&self) -> f64 {
        self.chamfer * (1.0 - crate::tuning::FACING_COVERAGE * self.score)
    }
}

/// Mean position of the highest edge points above and around the wheels
/// (wheel anchors only).
pub(crate) fn top_edges(index: &PointIndex, anchor: &AnchorFound) -> Option<[f64; 2]> {
    let AnchorFound::Wheels(p) = anchor else {
        return None;
    };
    let wb = p.right.cx - p.left.cx;
    let (x0, x1) = (p.left.cx - 0.5 * wb, p.right.cx + 0.5 * wb);
    let mut ys: Vec<[f64; 2]> = index
        .points
        .iter()
        .map(|e| e.pos)
        .filter(|q| q[0] > x0 && q[0] < x1 && q[1] < p.left.cy.min(p.right.cy))
        .collect();
    if ys.len() < 50 {
        return None;
    }
    ys.sort_by(|a, b| a[1].total_cmp(&b[1]));
    let top = &ys[..(ys.len() / 30).max(10)];
    let n = top.len() as f64;
    Some([
        top.iter().map(|q| q[0]).sum::<f64>() / n,
        top.iter().map(|q| q[1]).sum::<f64>() / n,
    ])
}

/// Curves that meet at key points are traced again between their
/// neighbours' ends where they missed them, when their template asks
/// (`meet_neighbours`): a rocker traced on the ground shadow below the
/// body while both arches end on the body's lower edge.
/// A curve is re-traced when found neighbours (coverage at least
/// [`crate::tuning::JOINT_COVERAGE`]) end at both its key points and its
/// own ends lie farther than [`crate::tuning::JOINT_MISS`] (frame units)
/// from theirs: its first trace bent so its ends land on theirs, in the
/// same band. The new trace is kept when it is found and ends closer to
/// its neighbours.
fn rejoin(
    template: &Template,
    index: &PointIndex,
    traced: &mut [(usize, select::Traced)],
    frame: &Frame,
) {
    let scale = frame.scale();
    let miss = crate::tuning::JOINT_MISS * scale;
    let dist = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    // Where the found curves end, by key point (from the first traces).
    let mut ends: Vec<(&str, [f64; 2], usize)> = Vec::new();
    for (ci, t) in traced.iter() {
        if t.coverage < crate::tuning::JOINT_COVERAGE || t.points.len() < 2 {
            continue;
        }
        let c = &template.curves[*ci];
        ends.push((c.from.as_str(), t.points[0], *ci));
        ends.push((c.to.as_str(), *t.points.last().expect("two points"), *ci));
    }
    let mean_end = |name: &str, not: usize| {
        let v: Vec<[f64; 2]> = ends
            .iter()
            .filter(|(n, _, ci)| *n == name && *ci != not)
            .map(|(_, p, _)| *p)
            .collect();
        (!v.is_empty()).then(|| {
            let n = v.len() as f64;
            [
                v.iter().map(|p| p[0]).sum::<f64>() / n,
                v.iter().map(|p| p[1]).sum::<f64>() / n,
            ]
        })
    };
    let mut redone = Vec::new();
    for (k, (ci, t)) in traced.iter().enumerate() {
        let c = &template.curves[*ci];
        if !c.constraints.meet_neighbours {
            continue;
        }
        let (Some(a), Some(b)) = (mean_end(&c.from, *ci), mean_end(&c.to, *ci)) else {
            continue;
        };
        if t.points.len() < 2 {
            continue;
        }
        let (p0, p1) = (t.points[0], *t.points.last().expect("two points"));
        let off = dist(p0, a).max(dist(p1, b));
        if off <= miss {
            continue;
        }
        // The first trace, its ends moved onto the neighbours', the
        // shift shared out along it.
        let n = t.points.len() - 1;
        let (da, db) = ([a[0] - p0[0], a[1] - p0[1]], [b[0] - p1[0], b[1] - p1[1]]);
        let poly: Vec<[f64; 2]> = t
            .points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let u = i as f64 / n as f64;
                [
                    p[0] + (1.0 - u) * da[0] + u * db[0],
                    p[1] + (1.0 - u) * da[1] + u * db[1],
                ]
            })
            .collect();
        let band = c.constraints.search * scale;
        let again = select::trace(index, &poly, band, frame.axis(c.constraints.orientation));
        if again.coverage < crate::tuning::MIN_CURVE_COVERAGE || again.points.len() < 2 {
            continue;
        }
        let (q0, q1) = (again.points[0], *again.points.last().expect("two points"));
        if dist(q0, a).max(dist(q1, b)) < off {
            redone.push((k, again));
        }
    }
    replace(traced, redone);
}

/// What a placement is made against: the picture's edge points (all of
/// them indexed, a sparse share for registration, their distance map)
/// and, on a plain background, how far the roof rises above the wheel
/// centres (`silhouette::Rise::roof`, wheelbases).
#[derive(Clone, Copy)]
pub(crate) struct Picture<'a> {
    pub(crate) index: &'a PointIndex,
    pub(crate) sparse: &'a [EdgePoint],
    pub(crate) distances: &'a DistanceMap,
    pub(crate) rise: Option<f64>,
}

/// Place the template by `frame`, register it, and trace every curve.
pub(crate) fn place(
    template: &Template,
    frame: Frame,
    side: &'static str,
    anchor: &AnchorFound,
    picture: Picture,
) -> Fit {
    let Picture {
        index,
        sparse,
        distances,
        rise,
    } = picture;
    let mut frame = frame;
    let mut alone = frame;
    let scale = frame.scale();
    let mut samples: Vec<[f64; 2]> = Vec::new();
    let mut dirs: Vec<[f64; 2]> = Vec::new();
    for c in &template.curves {
        let chain = c.chain();
        for s in chain.sample_by_arc_step(0.03) {
            let d = chain.derivative(s.param);
            samples.push([s.point.x, s.point.y]);
            dirs.push([d.x, d.y]);
        }
    }
    if let (AnchorFound::Wheels(_), Anchor::Wheels { radius, waist, .. }) =
        (anchor, &template.anchor)
    {
        // The wheels fix position, size and tilt; products still differ
        // in height and lean above their arches (a sketch's tall cabin, a
        // low sports car). Search those two by chamfer distance before the
        // non-rigid step; then the glasshouse's height on its own, where
        // the template has one (a van's windows over a car's body).
        // The silhouette's top, where it is known, is the roof's.
        let rise = rise
            .filter(|at| RISE_RANGE[0] <= *at && *at <= RISE_RANGE[1])
            .map(|at| RoofHold {
                at,
                top: template
                    .curves
                    .iter()
                    .filter(|c| c.constraints.topmost.is_some())
                    .flat_map(|c| c.chain().sample_by_arc_step(0.03))
                    .map(|s| [s.point.x, s.point.y])
                    .collect(),
            });
        let rise = rise.as_ref().filter(|r| !r.top.is_empty());
        let pivot = -ARCH_TOP * radius;
        let searched = |rise: Option<&RoofHold>| {
            let f = stretch(frame, pivot, &samples, distances, rise);
            // A waist below the arches' tops would tear the frame apart
            // there: it is taken at the pivot at the lowest.
            match *waist {
                Some(waist) => glasshouse(f, waist.min(pivot), &samples, distances, rise),
                None => f,
            }
        };
        // The facing is weighed by the edges alone: held to the
        // silhouette's top, the wrong facing's placement can fit as well
        // as the right one's (a bus is a box either way).
        alone = searched(None);
        frame = if rise.is_some() {
            searched(rise)
        } else {
            alone
        };
    }
    let far = (0.05 * scale) as f32;
    let chamfer = (samples
        .iter()
        .map(|&p| f64::from(distances.at(alone.apply(p), far)).powi(2))
        .sum::<f64>()
        / samples.len().max(1) as f64)
        .sqrt()
        / scale;
    let mut y0: Vec<[f64; 2]> = samples.iter().map(|&p| frame.apply(p)).collect();
    let mut anchors = Vec::new();
    if let (AnchorFound::Wheels(_), Anchor::Wheels { front, rear, .. }) = (anchor, &template.anchor)
    {
        for k in [front, rear] {
            let p = template.keypoint(k).expect("checked when read");
            let q = frame.apply([p.x, p.y]);
            anchors.push((y0.len(), q));
            y0.push(q);
        }
    }
    let params = CpdParams {
        beta: CPD_BETA * scale,
        lambda: CPD_LAMBDA,
        outliers: CPD_OUTLIERS,
        sigma0: CPD_SIGMA0 * scale,
        iterations: CPD_ITERATIONS,
    };
    // Template tangents through the frame's linear part; anchors get none.
    let unit = |a: [f64; 2]| {
        let n = a[0].hypot(a[1]);
        if n > 1e-12 {
            [a[0] / n, a[1] / n]
        } else {
            [0.0, 0.0]
        }
    };
    let mut ty: Vec<[f64; 2]> = samples
        .iter()
        .zip(&dirs)
        .map(|(&p, &d)| unit(frame.direction(p, d)))
        .collect();
    ty.resize(y0.len(), [0.0, 0.0]);
    let near = within_reach(sparse, &y0, cpd_reach() * scale);
    let xs: Vec<[f64; 2]> = near.iter().map(|e| e.pos).collect();
    let tx: Vec<[f64; 2]> = near.iter().map(|e| e.tangent).collect();
    let deformation = register::cpd(
        &y0,
        &xs,
        &anchors,
        &params,
        Some(register::Tangents {
            template: &ty,
            image: &tx,
        }),
    );
    let mut traced = Vec::new();
    for (ci, (c, poly)) in template
        .curves
        .iter()
        .zip(registered(template, &frame, &deformation))
        .enumerate()
    {
        let band = c.constraints.search * scale;
        let t = select::trace(index, &poly, band, frame.axis(c.constraints.orientation));
        traced.push((ci, t));
    }
    rejoin(template, index, &mut traced, &frame);
    keep_below(template, index, &mut traced, &frame);
    // The share of all stations backed by edges, over every curve.
    let total: f64 = traced.iter().map(|(_, t)| t.points.len() as f64).sum();
    let covered: f64 = traced
        .iter()
        .map(|(_, t)| t.points.len() as f64 * t.coverage)
        .sum();
    Fit {
        frame,
        deformation,
        traced,
        score: if total > 0.0 { covered / total } else { 0.0 },
        front_is: side,
        chamfer,
    }
}

/// Curves that must lie some way below another ([`Constraints::below`]):
/// one traced closer than its gap is traced again in the band from the gap
/// to the gap plus its reach below the other, and that trace is kept where
/// it is found. A bus's side windows are tall: the car template's belt,
/// placed by the height stretch, takes their top edge.
///
/// [`Constraints::below`]: restyle_sdk::template::Constraints::below
fn keep_below(
    template: &Template,
    index: &PointIndex,
    traced: &mut [(usize, select::Traced)],
    frame: &Frame,
) {
    let scale = frame.scale();
    retrace_below(
        template,
        index,
        traced,
        frame,
        |b, _, _, top, here| {
            let from = top + b.gap * scale;
            (here - top < b.gap * scale).then_some((from, from + b.reach * scale))
        },
        |_, again| (again.coverage >= crate::tuning::MIN_CURVE_COVERAGE).then_some(again),
    );
}

/// A line held below another ([`Constraints::below`]: the belt below the
/// roof) is the first line of edges under the gap: the highest run traced
/// in the band from the gap down to [`SILL_CLEAR`] above the line's own
/// trace, where it covers at least [`SILL_SHARE`] of what that trace did.
/// The band traced first takes the longest run, which on a painted car
/// is often the reflection or the crease along the doors below the
/// windows, while the belt is the windows' lower edge. The line's
/// coverage is kept, so the choice of template does not change.
/// A line not found where it was placed is looked for first
/// ([`sill_of_missing`]).
///
/// [`Constraints::below`]: restyle_sdk::template::Constraints::below
pub(crate) fn to_sill(
    template: &Template,
    index: &PointIndex,
    traced: &mut [(usize, select::Traced)],
    frame: &Frame,
) {
    sill_of_missing(template, index, traced, frame);
    let scale = frame.scale();
    retrace_below(
        template,
        index,
        traced,
        frame,
        |b, _, t, top, here| {
            let (from, to) = (top + b.gap * scale, here - SILL_CLEAR * scale);
            // Too narrow a band to hold another line.
            (t.coverage >= crate::tuning::MIN_CURVE_COVERAGE && to - from >= 0.02 * scale)
                .then_some((from, to))
        },
        |t, again| {
            (again.coverage >= SILL_SHARE * t.coverage).then_some(select::Traced {
                coverage: t.coverage,
                ..again
            })
        },
    );
}

/// A line held below another that was not found where it was placed (a
/// van's tall glass puts its sill far below the hatchback's belt) is
/// looked for between the gap under the line above and as far below the
/// placed line as that is below the line above (at least the line's own
/// search band); the run found there, with its own coverage, where that is
/// at least [`SILL_FOUND`].
fn sill_of_missing(
    template: &Template,
    index: &PointIndex,
    traced: &mut [(usize, select::Traced)],
    frame: &Frame,
) {
    let scale = frame.scale();
    retrace_below(
        template,
        index,
        traced,
        frame,
        |b, c, t, top, here| {
            let (from, to) = (
                top + b.gap * scale,
                here + (here - top).max(c.constraints.search * scale),
            );
            (t.coverage < crate::tuning::MIN_CURVE_COVERAGE && to - from >= 0.02 * scale)
                .then_some((from, to))
        },
        |_, again| (again.coverage >= SILL_FOUND).then_some(again),
    );
}

/// Each traced curve held below another ([`held_below`]) for which `band`
/// gives a band (its top and bottom depths along the frame's y axis, from
/// the `below`, the template curve, the first trace and the depths of the
/// curve above and of the curve itself) is traced again in that band, and
/// replaced by what `keep` makes of the first trace and the new one (a
/// new trace of fewer than two points is never kept).
fn retrace_below(
    template: &Template,
    index: &PointIndex,
    traced: &mut [(usize, select::Traced)],
    frame: &Frame,
    band: impl Fn(
        &restyle_sdk::template::Below,
        &restyle_sdk::template::TemplateCurve,
        &select::Traced,
        f64,
        f64,
    ) -> Option<(f64, f64)>,
    keep: impl Fn(&select::Traced, select::Traced) -> Option<select::Traced>,
) {
    let mut redone = Vec::new();
    for (k, b, top, here) in held_below(template, traced, frame) {
        let (t, c) = (&traced[k].1, &template.curves[traced[k].0]);
        let Some((from, to)) = band(b, c, t, top, here) else {
            continue;
        };
        let half = 0.5 * (to - from);
        let again = traced_shifted(index, t, from + half - here, half, frame, c);
        if again.points.len() >= 2
            && let Some(kept) = keep(t, again)
        {
            redone.push((k, kept));
        }
    }
    replace(traced, redone);
}

/// The traced curves held below another ([`Constraints::below`]) whose
/// curve above was found: each one's index in `traced`, its `below`, and
/// the mean depths (along the frame's y axis) of the curve above and of
/// itself.
///
/// [`Constraints::below`]: restyle_sdk::template::Constraints::below
fn held_below<'t>(
    template: &'t Template,
    traced: &[(usize, select::Traced)],
    frame: &Frame,
) -> Vec<(usize, &'t restyle_sdk::template::Below, f64, f64)> {
    let down = frame.axis(Orientation::Vertical).expect("a vertical axis");
    let depth = |pts: &[[f64; 2]]| {
        pts.iter()
            .map(|p| p[0] * down[0] + p[1] * down[1])
            .sum::<f64>()
            / pts.len().max(1) as f64
    };
    let mut out = Vec::new();
    for (k, (ci, t)) in traced.iter().enumerate() {
        let Some(b) = &template.curves[*ci].constraints.below else {
            continue;
        };
        let Some((_, above)) = traced
            .iter()
            .find(|(a, _)| template.curves[*a].label == b.curve)
        else {
            continue;
        };
        if above.coverage < crate::tuning::MIN_CURVE_COVERAGE
            || above.points.is_empty()
            || t.points.len() < 2
        {
            continue;
        }
        out.push((k, b, depth(&above.points), depth(&t.points)));
    }
    out
}

/// `t` traced again `shift` px down the frame's y axis, in a band `half`
/// wide either side, along `c`'s orientation.
fn traced_shifted(
    index: &PointIndex,
    t: &select::Traced,
    shift: f64,
    half: f64,
    frame: &Frame,
    c: &restyle_sdk::template::TemplateCurve,
) -> select::Traced {
    let down = frame.axis(Orientation::Vertical).expect("a vertical axis");
    let poly: Vec<[f64; 2]> = t
        .points
        .iter()
        .map(|p| [p[0] + shift * down[0], p[1] + shift * down[1]])
        .collect();
    select::trace(index, &poly, half, frame.axis(c.constraints.orientation))
}

/// Each template curve placed by `frame` and bent by `deformation`, as a
/// polyline (samples 0.004 frame units apart).
pub(crate) fn registered(
    template: &Template,
    frame: &Frame,
    deformation: &Deformation,
) -> Vec<Vec<[f64; 2]>> {
    template
        .curves
        .iter()
        .map(|c| {
            c.chain()
                .sample_by_arc_step(0.004)
                .iter()
                .map(|s| deformation.apply(frame.apply([s.point.x, s.point.y])))
                .collect()
        })
        .collect()
}

/// A horizontal line between two others (a roof between the windshield
/// and the rear window, a rocker between the arches) ends where the
/// picture's edge turns off it, not where the registered template ends:
/// an estate's roof runs on past the hatchback's to an upright tailgate,
/// a sports car's stops short where its fastback begins. The line is
/// traced again along its registered curve continued by
/// [`CORNER_REACH`] at both ends; the run of that trace around the first
/// trace's middle, up to a gap longer than [`CORNER_GAP`], is searched
/// near each end for the corner nearest that end (a turn of at least
/// [`CORNER_TURN`] between chords [`CORNER_ARM`] either side, sharper
/// than its neighbours'; failing that, the run's own end past the first
/// trace's and short of the continued curve's, reached along the line's
/// axis, where the edge turned too sharply to be traced); the line ends
/// there, or where it ended before when there is none. The neighbour that shares the key point is cut
/// at (or extended to) the same corner. A line traced between its
/// neighbours' ends (`meet_neighbours`, a rocker) keeps them.
///
/// The coverage of each line is left as the first trace measured it, so
/// the choice of template and facing does not depend on this step, which
/// runs once per template on the placement chosen (`polys` from
/// [`registered`]).
pub(crate) fn to_corners(
    template: &Template,
    index: &PointIndex,
    traced: &mut [(usize, select::Traced)],
    polys: &[Vec<[f64; 2]>],
    frame: &Frame,
) {
    let scale = frame.scale();
    let stations = |len: f64| (len * scale / select::STEP).round().max(1.0) as usize;
    let (reach, gap, arm) = (
        stations(CORNER_REACH),
        stations(CORNER_GAP),
        stations(CORNER_ARM).max(2),
    );
    let min_cos = CORNER_TURN.to_radians().cos();
    let shared = |name: &str, not: usize| {
        template
            .curves
            .iter()
            .enumerate()
            .any(|(k, c)| k != not && (c.from == name || c.to == name))
    };
    let mut corners: Vec<(usize, &str, [f64; 2])> = Vec::new();
    let mut redone = Vec::new();
    for (k, (ci, t)) in traced.iter().enumerate() {
        let c = &template.curves[*ci];
        if c.constraints.orientation != Orientation::Horizontal
            || c.constraints.meet_neighbours
            || !shared(&c.from, *ci)
            || !shared(&c.to, *ci)
            || t.coverage < crate::tuning::MIN_CURVE_COVERAGE
            || t.points.len() < 4 * arm
        {
            continue;
        }
        let Some(longer) = continued(&polys[*ci], CORNER_REACH * scale) else {
            continue;
        };
        let band = c.constraints.search * scale;
        let Some(axis) = frame.axis(c.constraints.orientation) else {
            continue;
        };
        let e = select::trace(index, &longer, band, Some(axis));
        if e.points.len() < 4 * arm {
            continue;
        }
        // The run around the first trace's middle, up to a long gap.
        let (lo, hi) = run_around(
            &e.backed,
            nearest(&e.points, t.points[t.points.len() / 2]),
            gap,
        );
        if hi < lo + 4 * arm {
            continue;
        }
        let p = &e.points;
        let cos_turn = |i: usize| {
            let (a, b) = (sub(p[i], p[i - arm]), sub(p[i + arm], p[i]));
            (a[0] * b[0] + a[1] * b[1]) / (a[0].hypot(a[1]) * b[0].hypot(b[1])).max(1e-12)
        };
        let (start, end) = (
            nearest(p, t.points[0]),
            nearest(p, *t.points.last().expect("points")),
        );
        // The corner nearest the first trace's end: of the turns of at
        // least CORNER_TURN that are sharper than their neighbours, the
        // one closest to it (a sedan's rear window meets its deck at a
        // sharper corner than the roof meets the window).
        // Where there is no such turn and the run stops past the first
        // trace's end, the edge turned off the line too sharply to be
        // traced (an estate's tailgate): that end is the corner.
        let corner = |range: std::ops::Range<usize>, from: usize, run_end: usize| {
            range
                .filter(|&i| {
                    let c = cos_turn(i);
                    c <= min_cos
                        && (i <= arm || cos_turn(i - 1) >= c)
                        && (i + arm + 1 >= p.len() || cos_turn(i + 1) >= c)
                })
                .min_by_key(|&i| i.abs_diff(from))
                .or((run_end.abs_diff(from) > arm).then_some(run_end))
        };
        // A run that reaches the continued curve's end ran out of reach,
        // not off an edge; one that bent away before it ends (a fastback
        // leaving the band) did not leave the line at a corner.
        let (first, last) = (longer[0], *longer.last().expect("points"));
        let short_of = |i: usize, q: [f64; 2]| crate::fit::dist(p[i], q) > CORNER_ARM * scale;
        let along = |a: [f64; 2], b: [f64; 2]| {
            let d = sub(b, a);
            (d[0] * axis[0] + d[1] * axis[1]).abs() >= min_cos * d[0].hypot(d[1])
        };
        let (lo_end, hi_end) = (
            if lo < start && short_of(lo, first) && along(p[lo], p[lo + arm]) {
                lo
            } else {
                start
            },
            if hi > end && short_of(hi, last) && along(p[hi - arm], p[hi]) {
                hi
            } else {
                end
            },
        );
        let mid = (lo + hi) / 2;
        let a = corner(
            (lo + arm).max(start.saturating_sub(reach))..(start + reach).min(mid),
            start,
            lo_end,
        )
        .unwrap_or(start.max(lo));
        let b = corner(
            (end.saturating_sub(reach)).max(mid)..(end + reach).min(hi + 1 - arm),
            end,
            hi_end,
        )
        .unwrap_or(end.min(hi));
        if b <= a + 2 * arm {
            continue;
        }
        if a != start {
            corners.push((*ci, c.from.as_str(), p[a]));
        }
        if b != end {
            corners.push((*ci, c.to.as_str(), p[b]));
        }
        redone.push((
            k,
            select::Traced {
                points: p[a..=b].to_vec(),
                backed: e.backed[a..=b].to_vec(),
                coverage: t.coverage,
            },
        ));
    }
    replace(traced, redone);
    // Neighbours meet the line at its corner.
    for (owner, name, q) in corners {
        for (ci, t) in traced.iter_mut() {
            let c = &template.curves[*ci];
            if *ci == owner || t.points.len() < 2 {
                continue;
            }
            let near = nearest(&t.points, q);
            if c.from == name {
                t.points.drain(..near);
                t.backed.drain(..near);
                t.points.insert(0, q);
                t.backed.insert(0, true);
            } else if c.to == name {
                t.points.truncate(near + 1);
                t.backed.truncate(near + 1);
                t.points.push(q);
                t.backed.push(true);
            }
        }
    }
}

/// `poly` continued by `by` along its end tangents at both ends (None for
/// a polyline without length at an end).
fn continued(poly: &[[f64; 2]], by: f64) -> Option<Vec<[f64; 2]>> {
    let (&p0, &p1) = (poly.first()?, poly.get(1)?);
    let (&q1, &q0) = (poly.last()?, poly.get(poly.len() - 2)?);
    let unit = |a: [f64; 2]| {
        let n = a[0].hypot(a[1]);
        (n > 1e-9).then(|| [a[0] / n, a[1] / n])
    };
    let (back, ahead) = (unit(sub(p0, p1))?, unit(sub(q1, q0))?);
    let mut out = vec![[p0[0] + back[0] * by, p0[1] + back[1] * by]];
    out.extend_from_slice(poly);
    out.push([q1[0] + ahead[0] * by, q1[1] + ahead[1] * by]);
    Some(out)
}

/// The index of the point of `pts` (not empty) nearest `q`.
fn nearest(pts: &[[f64; 2]], q: [f64; 2]) -> usize {
    (0..pts.len())
        .min_by(|&a, &b| dist2(pts[a], q).total_cmp(&dist2(pts[b], q)))
        .expect("points")
}

/// The first and last backed points of the run through `m` that no gap
/// of more than `gap` points breaks.
fn run_around(backed: &[bool], m: usize, gap: usize) -> (usize, usize) {
    let reach = |ks: &mut dyn Iterator<Item = usize>| {
        let (mut last, mut run) = (m, 0);
        for i in ks {
            if backed[i] {
                (last, run) = (i, 0);
            } else {
                run += 1;
                if run > gap {
                    break;
                }
            }
        }
        last
    };
    (reach(&mut (0..m).rev()), reach(&mut (m..backed.len())))
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// The edge points within `reach` of some template point: the only ones
/// registration may move the template onto ([`CPD_REACH`]). After the
/// height search the template lies within a few hundredths of a
/// wheelbase of its lines; what lies farther is mostly another object's,
/// and in clutter (foliage, a street behind) such points outnumber the
/// product's, widen CPD's σ and draw the template onto them. On a plain
/// background they can be the product's own (a pickup's bed, a tall
/// van's roof), which CPD then no longer reaches (docs/benchmarks.md).
fn within_reach<'a>(
    points: &'a [EdgePoint],
    template: &[[f64; 2]],
    reach: f64,
) -> Vec<&'a EdgePoint> {
    points
        .iter()
        .filter(|e| template.iter().any(|q| dist2(*q, e.pos) <= reach * reach))
        .collect()
}

/// [`CPD_REACH`], or `RESTYLE_DETECT_CPD_REACH` where set (sensitivity
/// runs of `detect-eval`).
fn cpd_reach() -> f64 {
    std::env::var("RESTYLE_DETECT_CPD_REACH")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(CPD_REACH)
}

/// A line that is the top of the outline ([`Constraints::topmost`], a
/// roof) is traced again in the band from [`TOP_GAP`] to its `topmost`
/// reach above its trace; that trace is the line where it covers at least
/// [`TOP_SHARE`] of what the first one did. Registration draws the
/// template's roof onto the strongest edge near it, which on a van or an
/// SUV with pale paint is the top of the side windows a little under the
/// roof; nothing on the product lies above its roof, so an edge that runs
/// alongside, close above, is the roof. The line's coverage is kept, so
/// the choice of template does not change.
///
/// [`Constraints::topmost`]: restyle_sdk::template::Constraints::topmost
pub(crate) fn to_top(
    template: &Template,
    index: &PointIndex,
    traced: &mut [(usize, select::Traced)],
    frame: &Frame,
) {
    let scale = frame.scale();
    let mut redone = Vec::new();
    for (k, (ci, t)) in traced.iter().enumerate() {
        let c = &template.curves[*ci];
        let Some(reach) = c.constraints.topmost else {
            continue;
        };
        if reach <= TOP_GAP || t.coverage < crate::tuning::MIN_CURVE_COVERAGE || t.points.len() < 2
        {
            continue;
        }
        let half = 0.5 * (reach - TOP_GAP) * scale;
        let again = traced_shifted(index, t, -(TOP_GAP * scale + half), half, frame, c);
        if again.points.len() >= 2 && again.coverage >= TOP_SHARE * t.coverage {
            redone.push((
                k,
                select::Traced {
                    coverage: t.coverage,
                    ..again
                },
            ));
        }
    }
    replace(traced, redone);
}

/// Second traces in place of the first.
fn replace(traced: &mut [(usize, select::Traced)], redone: Vec<(usize, select::Traced)>) {
    for (k, again) in redone {
        traced[k].1 = again;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A roof edge at y = 100, a window's top edge at y = 115 and its
    /// bottom (the belt) at y = 180; wheelbase 400 px.
    fn bus_edges() -> PointIndex {
        let line = |y: f64| {
            (0..400).map(move |x| EdgePoint {
                pos: [x as f64 + 0.5, y],
                tangent: [1.0, 0.0],
            })
        };
        let points = line(100.0).chain(line(115.0)).chain(line(180.0)).collect();
        PointIndex::new(points, 400.0, 300.0)
    }

    fn roof_and_belt() -> Template {
        let curve = |label: &str, extra: &str| {
            format!(
                r#"{{"label": "{label}", "from": "a", "to": "b",
                    "points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]],
                    "constraints": {{"orientation": "horizontal"{extra}}}}}"#
            )
        };
        let json = format!(
            r#"{{"format": 1, "id": "com.acme.bus", "version": "1", "kind": "bus",
                "anchor": {{"type": "box"}}, "keypoints": {{"a": [0, 0], "b": [1, 0]}},
                "curves": [{}, {}]}}"#,
            curve("roof_line", ""),
            curve(
                "belt_line",
                r#", "below": {"curve": "roof_line", "gap": 0.08}"#
            )
        );
        Template::from_json(&json, "bus.json").unwrap()
    }

    fn traced_at(y: f64) -> select::Traced {
        select::Traced {
            points: (0..100).map(|k| [20.0 + 3.6 * k as f64, y]).collect(),
            backed: vec![true; 100],
            coverage: 1.0,
        }
    }

    #[test]
    fn a_belt_on_the_window_top_is_traced_again_below_the_gap() {
        let (template, index) = (roof_and_belt(), bus_edges());
        let frame = Frame::affine([0.0, 0.0], [400.0, 0.0], [0.0, 400.0]);
        let belt_y = |start: f64| {
            let mut traced = vec![(0, traced_at(100.0)), (1, traced_at(start))];
            keep_below(&template, &index, &mut traced, &frame);
            let p = &traced[1].1.points;
            p.iter().map(|q| q[1]).sum::<f64>() / p.len() as f64
        };
        // 15 px (0.04 wheelbases) under the roof: the window's top edge.
        assert!((belt_y(115.0) - 180.0).abs() < 1.0, "{}", belt_y(115.0));
        // Already 0.2 wheelbases under it: left alone.
        assert!((belt_y(180.0) - 180.0).abs() < 1e-9);
    }

    #[test]
    fn a_belt_on_a_reflection_below_the_windows_moves_up_to_their_edge() {
        let template = roof_and_belt();
        let frame = Frame::affine([0.0, 0.0], [400.0, 0.0], [0.0, 400.0]);
        // The roof at 100; the windows' lower edge at 150 over their
        // length (x 60–340); a reflection along the whole side at 190.
        let line = |y: f64, x: std::ops::Range<u32>| {
            x.map(move |x| EdgePoint {
                pos: [x as f64 + 0.5, y],
                tangent: [1.0, 0.0],
            })
        };
        let belt_y = |sill: std::ops::Range<u32>| {
            let points = line(100.0, 0..400)
                .chain(line(150.0, sill))
                .chain(line(190.0, 0..400))
                .collect();
            let index = PointIndex::new(points, 400.0, 300.0);
            let mut traced = vec![(0, traced_at(100.0)), (1, traced_at(190.0))];
            to_sill(&template, &index, &mut traced, &frame);
            assert_eq!(
                traced[1].1.coverage, 1.0,
                "the first trace's coverage is kept"
            );
            let p = &traced[1].1.points;
            p.iter().map(|q| q[1]).sum::<f64>() / p.len() as f64
        };
        assert!((belt_y(60..340) - 150.0).abs() < 1.0, "{}", belt_y(60..340));
        // A short run up there (a mirror's edge) is not the belt.
        assert!(
            (belt_y(180..240) - 190.0).abs() < 1e-9,
            "{}",
            belt_y(180..240)
        );
    }

    #[test]
    fn a_belt_not_found_where_placed_is_found_on_the_tall_glass_below() {
        let template = roof_and_belt();
        let frame = Frame::affine([0.0, 0.0], [400.0, 0.0], [0.0, 400.0]);
        // The roof at 100; the belt placed at 160 on no edge at all.
        let found = |sill: f64| {
            let points = (0..400)
                .flat_map(|x| {
                    [100.0, sill].map(|y| EdgePoint {
                        pos: [x as f64 + 0.5, y],
                        tangent: [1.0, 0.0],
                    })
                })
                .collect();
            let index = PointIndex::new(points, 400.0, 400.0);
            let lost = select::Traced {
                coverage: 0.0,
                backed: vec![false; 100],
                ..traced_at(160.0)
            };
            let mut traced = vec![(0, traced_at(100.0)), (1, lost)];
            to_sill(&template, &index, &mut traced, &frame);
            let t = &traced[1].1;
            let y = t.points.iter().map(|q| q[1]).sum::<f64>() / t.points.len() as f64;
            (t.coverage, y)
        };
        // A van's sill 50 px under the placed belt: found, with its own
        // coverage.
        let (coverage, y) = found(210.0);
        assert!(coverage > 0.9 && (y - 210.0).abs() < 1.0, "{coverage} {y}");
        // An edge farther below than the placed belt is below the roof
        // (a rocker) is not the belt.
        let (coverage, y) = found(300.0);
        assert!(
            coverage == 0.0 && (y - 160.0).abs() < 1e-9,
            "{coverage} {y}"
        );
    }

    #[test]
    fn a_roof_on_the_windows_top_edge_moves_up_to_the_outline() {
        let roof = |extra: &str| {
            let json = format!(
                r#"{{"format": 1, "id": "com.acme.van", "version": "1", "kind": "van",
                    "anchor": {{"type": "box"}}, "keypoints": {{"a": [0, 0], "b": [1, 0]}},
                    "curves": [{{"label": "roof_line", "from": "a", "to": "b",
                        "points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]],
                        "constraints": {{"orientation": "horizontal"{extra}}}}}]}}"#
            );
            Template::from_json(&json, "van.json").unwrap()
        };
        let frame = Frame::affine([0.0, 0.0], [400.0, 0.0], [0.0, 400.0]);
        // The windows' top edge at 115 along the whole roof; the outline
        // at 100 over `top` (0.04 wheelbases above).
        let roof_y = |template: &Template, top: std::ops::Range<u32>| {
            let line = |y: f64, x: std::ops::Range<u32>| {
                x.map(move |x| EdgePoint {
                    pos: [x as f64 + 0.5, y],
                    tangent: [1.0, 0.0],
                })
            };
            let points = line(100.0, top).chain(line(115.0, 0..400)).collect();
            let index = PointIndex::new(points, 400.0, 300.0);
            let mut traced = vec![(0, traced_at(115.0))];
            to_top(template, &index, &mut traced, &frame);
            assert_eq!(
                traced[0].1.coverage, 1.0,
                "the first trace's coverage is kept"
            );
            let p = &traced[0].1.points;
            p.iter().map(|q| q[1]).sum::<f64>() / p.len() as f64
        };
        let topmost = roof(r#", "topmost": 0.05"#);
        assert!(
            (roof_y(&topmost, 0..400) - 100.0).abs() < 1.0,
            "{}",
            roof_y(&topmost, 0..400)
        );
        // A short edge above (a roof box, a branch) is not the roof.
        assert!((roof_y(&topmost, 150..250) - 115.0).abs() < 1e-9);
        // An outline farther above than the reach is not looked for.
        let near = roof(r#", "topmost": 0.03"#);
        assert!((roof_y(&near, 0..400) - 115.0).abs() < 1e-9);
        // Without `topmost` the line stays where it was traced.
        assert!((roof_y(&roof(""), 0..400) - 115.0).abs() < 1e-9);
    }

    /// A windshield, a roof and a rear window meeting at key points; the
    /// roof ends at 0.7 (280 px on a 400-px frame).
    fn glasshouse() -> Template {
        let json = r#"{"format": 1, "id": "com.acme.car", "version": "1", "kind": "car",
            "anchor": {"type": "box"},
            "keypoints": {"ws": [0.05, 0.45], "rf": [0.25, 0.25], "rr": [0.7, 0.25], "tl": [0.85, 0.5]},
            "curves": [
              {"label": "windshield_line", "from": "ws", "to": "rf",
               "points": [[0.05, 0.45], [0.12, 0.38], [0.18, 0.31], [0.25, 0.25]],
               "constraints": {"orientation": "any"}},
              {"label": "roof_line", "from": "rf", "to": "rr",
               "points": [[0.25, 0.25], [0.4, 0.25], [0.55, 0.25], [0.7, 0.25]],
               "constraints": {"orientation": "horizontal"}},
              {"label": "rear_window_line", "from": "rr", "to": "tl",
               "points": [[0.7, 0.25], [0.75, 0.3], [0.8, 0.4], [0.85, 0.5]],
               "constraints": {"orientation": "any"}}]}"#;
        Template::from_json(json, "car.json").unwrap()
    }

    /// Edge points every pixel along the polyline `pts`.
    fn outline(pts: &[[f64; 2]]) -> PointIndex {
        let mut points = Vec::new();
        for w in pts.windows(2) {
            let d = sub(w[1], w[0]);
            let n = d[0].hypot(d[1]);
            for k in 0..n as usize {
                let u = k as f64 / n;
                points.push(EdgePoint {
                    pos: [w[0][0] + u * d[0], w[0][1] + u * d[1]],
                    tangent: [d[0] / n, d[1] / n],
                });
            }
        }
        PointIndex::new(points, 520.0, 300.0)
    }

    /// The roof's ends and the rear window's start after `to_corners`,
    /// the frame's origin 40 px in.
    fn roof_on(index: &PointIndex) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let template = glasshouse();
        let frame = Frame::affine([40.0, 0.0], [400.0, 0.0], [0.0, 400.0]);
        let polys = registered(&template, &frame, &Deformation::identity());
        let mut traced: Vec<(usize, select::Traced)> = template
            .curves
            .iter()
            .zip(&polys)
            .enumerate()
            .map(|(ci, (c, poly))| {
                let band = c.constraints.search * 400.0;
                (
                    ci,
                    select::trace(index, poly, band, frame.axis(c.constraints.orientation)),
                )
            })
            .collect();
        to_corners(&template, index, &mut traced, &polys, &frame);
        let roof = &traced[1].1.points;
        (roof[0], *roof.last().unwrap(), traced[2].1.points[0])
    }

    #[test]
    fn a_roof_ends_where_the_edge_turns_off_it() {
        // Frame x 0.25..0.7 (the template's roof) is 140..320 px here; a
        // windshield up to the roof at 140 px, the roof to `corner`, then
        // down to `tail`.
        let car = |corner: [f64; 2], tail: [f64; 2]| {
            outline(&[[80.0, 180.0], [140.0, 100.0], corner, tail])
        };
        // An estate: the roof runs on to an upright tailgate at 380 px,
        // 60 px past the template's roof.
        let (front, rear, window) = roof_on(&car([380.0, 100.0], [384.0, 200.0]));
        assert!((rear[0] - 380.0).abs() < 8.0, "{rear:?}");
        assert!((front[0] - 140.0).abs() < 8.0, "{front:?}");
        assert!((window[0] - rear[0]).abs() < 1e-9, "{window:?} {rear:?}");
        // A fastback: the roof turns 17 degrees down at 260 px, 60 px short
        // of the template's end; the traced edge would run on down it.
        let (_, rear, window) = roof_on(&car([260.0, 100.0], [440.0, 155.0]));
        assert!((rear[0] - 260.0).abs() < 8.0, "{rear:?}");
        assert!((window[0] - rear[0]).abs() < 1e-9, "{window:?} {rear:?}");
        // An edge that runs on straight past the reach (a horizon behind
        // the roof) is no corner: the roof keeps its ends.
        let long = outline(&[[0.0, 100.0], [520.0, 100.0]]);
        let (front, rear, _) = roof_on(&long);
        assert!(
            (front[0] - 140.0).abs() < 4.0 && (rear[0] - 320.0).abs() < 4.0,
            "{front:?} {rear:?}"
        );
    }
}
