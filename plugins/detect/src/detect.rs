//! The detection pipeline of the paper's §2.1, read top to bottom:
//! normalise ([`raster`]), edges ([`edges`]), chains ([`chains`]), quadric
//! pieces ([`quadric`]), the anchor (wheels: [`hough`] then
//! [`crate::tyres`]; boxes: [`crate::silhouette`]), then per template the
//! placement ([`crate::place`]: frame, height search, CPD, tracing), the
//! facing voted on by a kind's templates ([`crate::facing`]), and
//! the result ([`crate::fit`] and [`crate::assemble`]). Each stage is its own
//! module; this one only strings them together. Tuned constants live in
//! [`crate::tuning`].

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use rayon::prelude::*;

use restyle_sdk::template::{Anchor, Template};
use restyle_sdk::{Curve, Host, Image};

use crate::anchor::AnchorFound;
use crate::assemble::{extreme_direction, outline, round3, snap_joints};
use crate::chains::{self, Chain};
use crate::debug::Debug;
use crate::edges::{self, EdgeParams, Edges};
use crate::facing::{Evidence, axle_vote, facing, headlamp_vote, lamp_vote, top_vote};
use crate::fit::{dist, fit_chain};
use crate::frame::Frame;
use crate::hough::{self, Circle};
use crate::place::{Fit, Picture, place, top_edges};
use crate::quadric::{self, Piece};
use crate::raster;
use crate::select::{DistanceMap, EdgePoint, PointIndex};
use crate::silhouette::{rise_above, silhouette_box};
pub use crate::tuning::{
    DARK, JOINT_SNAP, LINK_GAP, LINK_TURN, LOG_EPSILON, MIN_CURVE_COVERAGE, ON_TYRE, TEXTURE_PIECE,
    TYRE_EDGE,
};
use crate::tyres::tyres_of;

fn mean_brightness(rgb: &raster::Rgbf) -> f32 {
    let n = (rgb.width() as usize * rgb.height() as usize).max(1) as f32;
    rgb.pixels()
        .map(|p| 0.299 * p.0[0] + 0.587 * p.0[1] + 0.114 * p.0[2])
        .sum::<f32>()
        / n
}

/// Detection settings.
#[derive(Clone, Debug)]
pub struct Options {
    /// Edge detector settings.
    pub edges: EdgeParams,
    /// Quadric fitting error when splitting chains (working px).
    pub split_tol: f64,
    /// Quadric fitting error when merging pieces (working px).
    pub merge_tol: f64,
    /// Pieces shorter than this are dropped (working px).
    pub min_piece: f64,
    /// Below this overall confidence no curves are returned.
    pub min_confidence: f64,
    /// Write one image per stage here.
    pub debug: Option<PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            edges: EdgeParams::default(),
            split_tol: 3.0,
            merge_tol: 5.0,
            min_piece: 15.0,
            min_confidence: 0.25,
            debug: None,
        }
    }
}

/// What detection found, in the input image's pixels.
#[derive(Clone, Debug, Default)]
pub struct Detection {
    /// One curve per template curve found (id = label).
    pub curves: Vec<Curve>,
    /// Confidence (coverage of edge points, 0..1) per curve label.
    pub curve_confidence: Vec<(String, f64)>,
    /// Key points by name.
    pub keypoints: BTreeMap<String, [f64; 2]>,
    /// Wheels, front first (wheel-anchored templates): the front and the
    /// rear axle.
    pub wheels: Vec<Circle>,
    /// Axles between those, front to rear (lorries, buses).
    pub middle_wheels: Vec<Circle>,
    /// Overall confidence (0..1): [`Detection::fit`] × the share of the
    /// template's curves found.
    pub confidence: f64,
    /// How well the template lies on the picture: √(anchor score × mean
    /// curve coverage). Templates are ranked by it.
    pub fit: f64,
    /// Which side the product's front is on, for wheel anchors.
    pub front_is: Option<&'static str>,
    /// Milliseconds per stage.
    pub timings: Vec<(&'static str, f64)>,
    /// Things a user should know.
    pub warnings: Vec<String>,
    /// Stage images for `debug=DIR`, with their paths, for the host to
    /// write.
    pub debug_images: Vec<(std::path::PathBuf, restyle_sdk::Image)>,
    /// Id of the template that was used.
    pub template: String,
    /// Every template tried with its fit, best first.
    pub ranking: Vec<(String, f64)>,
    /// How far the chosen template's fit is ahead of the next one's (None
    /// with one template).
    pub margin: Option<f64>,
    /// The host asked to stop: the rest is incomplete.
    pub cancelled: bool,
    /// What the confidence was made from, by name (0..1 unless said):
    /// `anchor` (the wheel pair's score), `coverage`, `chamfer` (the
    /// placement's distance to the edges before CPD, wheelbases), `found`
    /// (share of the template's curves found), `facing_margin` (how much
    /// more the other facing cost, relative).
    pub evidence: Vec<(&'static str, f64)>,
}

impl Detection {
    fn stopped() -> Self {
        Self {
            cancelled: true,
            ..Self::default()
        }
    }
}

struct Clock {
    last: Instant,
    timings: Vec<(&'static str, f64)>,
}

impl Clock {
    fn lap(&mut self, stage: &'static str) {
        let now = Instant::now();
        self.timings
            .push((stage, (now - self.last).as_secs_f64() * 1e3));
        self.last = now;
    }
}

/// Run the whole pipeline with one template.
pub fn detect(img: &Image, template: &Template, opts: &Options, host: &Host<'_>) -> Detection {
    detect_any(img, std::slice::from_ref(template), opts, host)
}

/// Run the pipeline for several templates of a kind (the car side view
/// and the pickup, say) and keep the most confident result. Edges, chains,
/// quadric pieces and wheel candidates are found once; registration and
/// selection run per template, in parallel.
pub fn detect_any(
    img: &Image,
    templates: &[Template],
    opts: &Options,
    host: &Host<'_>,
) -> Detection {
    // Optional curves (light contours) name labels for editing rules and
    // hand-made curves files; detection does not look for them yet.
    let templates: Vec<Template> = templates
        .iter()
        .map(|t| {
            let mut t = t.clone();
            t.curves.retain(|c| !c.optional);
            t
        })
        .collect();
    let templates = templates.as_slice();
    let mut clock = Clock {
        last: Instant::now(),
        timings: Vec::new(),
    };
    let min = crate::tuning::MIN_SIDE;
    if img.width() < min || img.height() < min {
        return Detection {
            warnings: vec![format!(
                "picture {} x {} px is too small to detect on: at least {min} px wide and high needed",
                img.width(),
                img.height()
            )],
            ..Detection::default()
        };
    }
    host.progress(0.0, "normalising");
    let work = raster::working(img);
    clock.lap("normalise");
    detect_working(&work, templates, opts, host, clock)
}

/// Whether the template anchors on wheels.
fn wheeled(t: &Template) -> bool {
    matches!(t.anchor, Anchor::Wheels { .. })
}

/// The stages every template shares.
struct Shared<'a> {
    work: &'a raster::Working,
    edges: Edges,
    pieces: Vec<Vec<Piece>>,
    cands: Vec<Circle>,
}

/// [`detect_any`] on the picture already scaled to the working size.
/// A dark picture with wheel-anchored templates goes to steep
/// log-brightness edges first, which lift steps in the shadows (tyres)
/// above the thresholds, and to plain edges if those show no wheel pair;
/// any other picture to plain edges alone (elsewhere log edges are noise,
/// and slow).
fn detect_working(
    work: &raster::Working,
    templates: &[Template],
    opts: &Options,
    host: &Host<'_>,
    clock: Clock,
) -> Detection {
    let brightness = mean_brightness(&work.rgb);
    if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
        eprintln!("mean brightness {brightness:.3} (dark below {DARK})");
    }
    let may_log = opts.edges.log_epsilon.is_none() && templates.iter().all(wheeled);
    let dark = may_log && brightness < DARK;
    let mut log = opts.clone();
    log.edges.log_epsilon = Some(LOG_EPSILON);
    if !dark {
        let mut d = detect_pass(work, templates, opts, host, clock);
        // Brightness is not what makes tyres in shadow hard to see: the
        // same dark photo brightened by a tone curve (gamma 0.6, tone
        // mapping) is no longer dark, and its plain edges still miss the
        // wheels. Log-brightness edges get a second try then.
        if may_log && d.wheels.is_empty() && !d.cancelled {
            let clock = Clock {
                last: Instant::now(),
                timings: std::mem::take(&mut d.timings),
            };
            let mut again = detect_pass(work, templates, &log, host, clock);
            if !again.curves.is_empty() {
                again.warnings.insert(
                    0,
                    "no wheel pair in plain edges: edges found on log brightness".into(),
                );
                return again;
            }
            d.timings = again.timings;
        }
        return d;
    }
    let mut d = detect_pass(work, templates, &log, host, clock);
    if d.wheels.is_empty() && !d.cancelled {
        let clock = Clock {
            last: Instant::now(),
            timings: std::mem::take(&mut d.timings),
        };
        let mut plain = detect_pass(work, templates, opts, host, clock);
        plain.warnings.insert(
            0,
            "dark picture without a wheel pair in log-brightness edges: plain edges used".into(),
        );
        return plain;
    }
    d.warnings.insert(
        0,
        "dark picture: edges found on log brightness (tyres in shadow)".into(),
    );
    d
}

/// Edge settings for a picture enlarged to the working width: an input
/// pixel spans `1 / scale` working pixels, so a sharp step of the input
/// is a ramp that wide; blurring less than that only measures the
/// interpolation's ramp (weak, so a small cut-out's lines fell under the
/// thresholds). The scales grow with the enlargement instead, which
/// keeps the scale-normalised magnitude of an input step what it is at
/// full size.
fn upscaled_edges(p: &EdgeParams, scale: f64) -> EdgeParams {
    let enlarge = (1.0 / scale) as f32;
    let k = crate::tuning::UPSCALE_BLUR;
    let mut out = p.clone();
    if enlarge > 1.0 {
        out.sigmas = [
            p.sigmas[0].max(k * enlarge),
            p.sigmas[1].max(2.0 * k * enlarge),
        ];
    }
    out
}

/// One pass of the pipeline with these edge settings.
fn detect_pass(
    work: &raster::Working,
    templates: &[Template],
    opts: &Options,
    host: &Host<'_>,
    mut clock: Clock,
) -> Detection {
    let dbg = Debug::new(opts.debug.as_deref());
    let w = work.rgb.width() as f64;
    host.progress(0.1, "edges");
    let edges = edges::detect(&work.rgb, &upscaled_edges(&opts.edges, work.scale));
    dbg.edges(&edges);
    clock.lap("edges");
    // The user may stop between stages (each well under a second).
    if host.is_cancelled() {
        return Detection::stopped();
    }
    let chains = chains::link(&edges, 8);
    dbg.chains(&work.rgb, &chains);
    clock.lap("chains");
    host.progress(0.3, "quadric pieces");
    let pieces: Vec<Vec<Piece>> = chains
        .iter()
        .map(|c: &Chain| {
            quadric::split(c, opts.split_tol, 6)
                .into_iter()
                .filter(|p| p.length() >= opts.min_piece)
                .collect()
        })
        .collect();
    clock.lap("quadrics");

    host.progress(0.4, "anchoring");
    let cands = if templates.iter().any(wheeled) {
        // A car's tyres are under 15 % of the picture's width; a template
        // with bigger wheels (a motorcycle's, up to 0.3 wheelbases on a
        // picture about 1.4 wheelbases wide) widens the search.
        let largest = templates
            .iter()
            .filter_map(|t| match t.anchor {
                Anchor::Wheels { radius_range, .. } => Some(0.75 * radius_range[1]),
                Anchor::Box => None,
            })
            .fold(0.15, f64::max);
        hough::circles(&edges, 0.02 * w, largest * w, 40)
    } else {
        Vec::new()
    };
    let shared = Shared {
        work,
        edges,
        pieces,
        cands,
    };
    let anchors: Vec<Option<AnchorFound>> =
        templates.iter().map(|t| anchor_of(&shared, t)).collect();
    clock.lap("wheels");
    if host.is_cancelled() {
        return Detection::stopped();
    }
    host.progress(0.6, "registering the template");
    // Each template on its own core, both facings of each; the debug
    // images are drawn for the winner alone, by running its
    // (deterministic) part once more.
    let quiet = Options {
        debug: None,
        ..opts.clone()
    };
    let prepared: Vec<Result<Prepared, Box<Detection>>> = templates
        .par_iter()
        .zip(anchors.into_par_iter())
        .map(|(t, a)| finish(&shared, t, a, &quiet, host, &Debug::new(None)))
        .collect();
    // Templates of one kind vote on the facing together; another kind's
    // placements (a motorcycle's on a car) are no evidence of it.
    let mut by_kind: BTreeMap<&str, Vec<Evidence>> = BTreeMap::new();
    for (t, p) in templates.iter().zip(&prepared) {
        let kin = by_kind.entry(t.kind.as_str()).or_default();
        kin.extend(p.as_ref().ok().map(Prepared::evidence));
    }
    let by_kind: BTreeMap<&str, Option<&'static str>> = by_kind
        .into_iter()
        .map(|(kind, kin)| (kind, facing(&kin)))
        .collect();
    let sides: Vec<Option<&'static str>> =
        templates.iter().map(|t| by_kind[t.kind.as_str()]).collect();
    let found: Vec<Detection> = templates
        .par_iter()
        .zip(prepared.into_par_iter())
        .zip(sides.par_iter())
        .map(|((t, p), &side)| result_of(&shared, t, p, side, &quiet, host, &Debug::new(None)))
        .collect();
    let mut ranking: Vec<(usize, f64)> =
        found.iter().enumerate().map(|(k, d)| (k, d.fit)).collect();
    // Best first; ties keep the order the templates were given in.
    ranking.sort_by(|a, b| b.1.total_cmp(&a.1));
    let win = ranking[0].0;
    if host.is_cancelled() {
        return Detection::stopped();
    }
    let agreement = agreement(&found, templates, win);
    let mut out = if opts.debug.is_some() {
        let t = &templates[win];
        let again = finish(&shared, t, anchor_of(&shared, t), opts, host, &dbg);
        result_of(&shared, t, again, sides[win], opts, host, &dbg)
    } else {
        found.into_iter().nth(win).expect("one result per template")
    };
    if templates.len() == 1 {
        clock.timings.append(&mut out.timings);
    } else {
        clock.lap("templates: register + select + fit");
    }
    out.ranking = ranking
        .iter()
        .map(|&(k, c)| (templates[k].id.clone(), c))
        .collect();
    out.margin = ranking.get(1).map(|&(_, c)| ranking[0].1 - c);
    if let Some(a) = agreement {
        out.evidence.push(("agreement", a));
    }
    out.timings = clock.timings;
    out.debug_images = dbg.take_images();
    out
}

/// How closely the best other template of the winner's kind puts the
/// key points both name: 1 / (1 + median distance / (0.03 wheelbases)).
/// Two templates that agree on where the roof, belt and rocker end found
/// the same lines; where they disagree, at least one is on other edges.
fn agreement(found: &[Detection], templates: &[Template], win: usize) -> Option<f64> {
    let w = &found[win];
    let [a, b] = w.wheels.get(..2)? else {
        return None;
    };
    let base = (a.cx - b.cx).hypot(a.cy - b.cy);
    let other = found
        .iter()
        .enumerate()
        .filter(|(k, d)| {
            *k != win && templates[*k].kind == templates[win].kind && d.wheels.len() >= 2
        })
        .max_by(|x, y| x.1.fit.total_cmp(&y.1.fit))?
        .1;
    let mut d: Vec<f64> = w
        .keypoints
        .iter()
        .filter_map(|(n, p)| {
            let q = other.keypoints.get(n)?;
            // The wheel centres are the anchor's, the same for both.
            let centre = w.wheels.iter().any(|c| *p == [c.cx, c.cy]);
            (!centre).then(|| (p[0] - q[0]).hypot(p[1] - q[1]) / base)
        })
        .collect();
    if d.is_empty() || base <= 0.0 {
        return None;
    }
    d.sort_by(f64::total_cmp);
    Some(1.0 / (1.0 + d[d.len() / 2] / 0.03))
}

/// Where a template anchors on this picture: its wheel pair among the
/// shared circle candidates, or the object's silhouette box.
fn anchor_of(shared: &Shared<'_>, template: &Template) -> Option<AnchorFound> {
    let (w, h) = (
        shared.work.rgb.width() as f64,
        shared.work.rgb.height() as f64,
    );
    match &template.anchor {
        Anchor::Wheels {
            radius_range,
            overhangs,
            tilt,
            ..
        } => {
            // The body runs on past both wheels ([`hough::overhangs`]);
            // where the template says its wheels are its ends, it does not
            // (a car's wheel pair is no motorcycle's).
            let body_beyond = |l: &Circle, r: &Circle| {
                let [a, b] = hough::overhangs(&shared.edges, l, r);
                let beyond = a.min(b) as f64 >= crate::tuning::OVERHANG_EDGES * l.r.min(r.r);
                beyond == *overhangs
            };
            let pair = hough::wheel_pair(&shared.cands, (w, h), *radius_range, *tilt, &body_beyond);
            pair.map(|p| {
                let p = hough::outer_axles(&shared.cands, p, *radius_range, &body_beyond);
                let (left, right) = tyres_of(&shared.edges, p.left, p.right);
                // A rim the edges could not grow, grown by its rubber.
                let (left, right) = crate::tyres::rubber_pair(&shared.work.rgb, left, right);
                // Middle axles keep the ends' tyre size (one lorry, one tyre).
                let grow = |c: Circle| Circle {
                    r: 0.5 * (left.r + right.r),
                    ..c
                };
                AnchorFound::Wheels(hough::WheelPair {
                    left,
                    right,
                    middle: p.middle.map(|m| m.map(grow)),
                    ..p
                })
            })
        }
        Anchor::Box => silhouette_box(&shared.work.rgb).map(AnchorFound::Box),
    }
}

/// Registration, selection and fitting of one template, from its anchor.
fn finish(
    shared: &Shared<'_>,
    template: &Template,
    anchor: Option<AnchorFound>,
    opts: &Options,
    host: &Host<'_>,
    dbg: &Debug,
) -> Result<Prepared, Box<Detection>> {
    let mut out = Detection {
        template: template.id.clone(),
        ..Detection::default()
    };
    let mut clock = Clock {
        last: Instant::now(),
        timings: Vec::new(),
    };
    let work = shared.work;
    let (w, h) = (work.rgb.width() as f64, work.rgb.height() as f64);
    if let Anchor::Wheels { .. } = template.anchor {
        let pair = match &anchor {
            Some(AnchorFound::Wheels(p)) => Some(p),
            _ => None,
        };
        dbg.wheels(&work.rgb, &shared.cands, pair);
    }
    let Some(anchor) = anchor else {
        out.warnings.push(match template.anchor {
            Anchor::Wheels { .. } => {
                "no pair of wheel circles found: is this a car in side view?".into()
            }
            Anchor::Box => "no object found apart from the background".into(),
        });
        return Err(Box::new(out));
    };
    // A vehicle is longer than tall; a lamp or a sign on two round feet
    // is not ([`MAX_RISE`]). Only a plain background shows where the
    // object ends.
    let rises = match &anchor {
        AnchorFound::Wheels(p) => rise_above(
            &work.rgb,
            [p.left.cx, p.left.cy],
            [p.right.cx, p.right.cy],
            crate::tuning::ROOF_SPAN,
        ),
        AnchorFound::Box(_) => None,
    };
    let (rise, roof_rise) = (rises.map(|r| r.object), rises.map(|r| r.roof));
    if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
        eprintln!("rise-trace {} {rise:?} roof {roof_rise:?}", template.id);
    }
    let max_rise = crate::tuning::MAX_RISE;
    if let Some(rise) = rise
        && rise > max_rise
    {
        out.warnings.push(format!(
            "the object rises {rise:.1} wheelbases above its wheels (a vehicle at most \
             {max_rise:.1}): not a {}",
            template.kind
        ));
        return Err(Box::new(out));
    }
    let mut pieces = shared.pieces.clone();
    // Edges inside the wheels are rims and spokes, not body lines.
    if let AnchorFound::Wheels(p) = &anchor {
        for c in [Some(p.left), Some(p.right), p.middle[0], p.middle[1]]
            .into_iter()
            .flatten()
        {
            for ps in pieces.iter_mut() {
                ps.retain(|piece| {
                    let inside = piece
                        .points
                        .iter()
                        .filter(|q| (q[0] - c.cx).hypot(q[1] - c.cy) < 0.92 * c.r)
                        .count();
                    inside * 2 < piece.points.len()
                });
            }
        }
    }
    let merged: Vec<Piece> = pieces
        .into_iter()
        .flat_map(|ps| quadric::merge(ps, opts.merge_tol))
        .collect();
    // Then across chains: an edge cut at junctions with texture is one
    // line again, and long enough to count as one.
    let mut merged = quadric::link(merged, opts.merge_tol, LINK_GAP, LINK_TURN);
    if opts.edges.log_epsilon.is_some() {
        drop_short(&mut merged, TEXTURE_PIECE * anchor.length());
    }
    dbg.quadrics(&work.rgb, &merged);
    clock.lap("merge");
    let mut points = Vec::new();
    // A tyre's outline belongs to the wheel the anchor already holds: to a
    // template that draws nothing on it (a car's arches stand clear of
    // their tyres) it is clutter, which pulled the arches down the
    // tyres' flanks and the rocker with them ([`TYRE_EDGE`]).
    let tyres: Vec<Circle> = match &anchor {
        AnchorFound::Wheels(p) if !draws_on_tyres(template) => {
            [Some(p.left), Some(p.right), p.middle[0], p.middle[1]]
                .into_iter()
                .flatten()
                .collect()
        }
        _ => Vec::new(),
    };
    let edge = tyre_edge();
    let on_tyre = |q: [f64; 2]| {
        tyres
            .iter()
            .any(|c| (q[0] - c.cx).hypot(q[1] - c.cy) < edge * c.r)
    };
    for piece in &merged {
        for (&pos, tangent) in piece.points.iter().zip(piece.tangents()) {
            if anchor.above_ground(pos) && !on_tyre(pos) {
                points.push(EdgePoint { pos, tangent });
            }
        }
    }
    let distances = DistanceMap::new(&points, w as usize, h as usize);
    let index = PointIndex::new(points, w, h);
    // Every 10th edge point (at most ~1500 of them) is plenty for
    // registration at 1500 px and keeps CPD's point pairs, its whole
    // cost, down.
    let step = (index.points.len() / 1500).max(10);
    let sparse: Vec<EdgePoint> = index.points.iter().step_by(step).copied().collect();

    host.progress(0.6, "registering the template");
    let frames: Vec<(Frame, &'static str)> = match &anchor {
        AnchorFound::Wheels(p) => {
            let (l, r) = ([p.left.cx, p.left.cy], [p.right.cx, p.right.cy]);
            let frame = |f: [f64; 2], b: [f64; 2]| {
                let u = [b[0] - f[0], b[1] - f[1]];
                let mut v = [-u[1], u[0]];
                if v[1] < 0.0 {
                    v = [-v[0], -v[1]];
                }
                Frame::affine(f, u, v)
            };
            vec![(frame(l, r), "left"), (frame(r, l), "right")]
        }
        AnchorFound::Box(b) => vec![(
            Frame::affine([b[0], b[1]], [b[2] - b[0], 0.0], [0.0, b[3] - b[1]]),
            "",
        )],
    };
    // The two placements are independent: one per core.
    let picture = Picture {
        index: &index,
        sparse: &sparse,
        distances: &distances,
        rise: roof_rise,
    };
    let fits: Vec<Fit> = frames
        .into_par_iter()
        .map(|(frame, side)| place(template, frame, side, &anchor, picture))
        .collect();
    clock.lap("register + select");
    let top_vote = top_vote(template, &fits, top_edges(&index, &anchor));
    // A red lamp says more than a pale one (which pale paint or a
    // highlight can fake); the pale one speaks only when the red is silent.
    let lamps = match &anchor {
        AnchorFound::Wheels(p) => lamp_vote(&work.rgb, p).or_else(|| headlamp_vote(&work.rgb, p)),
        _ => None,
    };
    Ok(Prepared {
        anchor,
        index,
        fits,
        top_vote,
        lamps,
        out,
        clock,
    })
}

/// A template placed both ways on the picture, before the facing is
/// chosen.
struct Prepared {
    anchor: AnchorFound,
    index: PointIndex,
    fits: Vec<Fit>,
    /// The facing by the highest edges ([`crate::facing::top_vote`]).
    top_vote: Option<&'static str>,
    /// The facing by a red lamp ([`crate::facing::lamp_vote`]), or else
    /// by a headlamp ([`crate::facing::headlamp_vote`]).
    lamps: Option<&'static str>,
    out: Detection,
    clock: Clock,
}

impl Prepared {
    /// What this template's placements say about the facing.
    fn evidence(&self) -> Evidence {
        if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
            // One line per placement, for weighing facing cues offline.
            for f in &self.fits {
                eprintln!(
                    "facing-trace {} {} chamfer {:.5} score {:.4} top {:?} lamps {:?}",
                    self.out.template, f.front_is, f.chamfer, f.score, self.top_vote, self.lamps
                );
            }
        }
        Evidence {
            costs: self
                .fits
                .iter()
                .filter(|f| !f.front_is.is_empty())
                .map(|f| (f.front_is, f.facing_cost()))
                .collect(),
            axles: match &self.anchor {
                AnchorFound::Wheels(w) => axle_vote(w),
                AnchorFound::Box(_) => None,
            },
            lamps: self.lamps,
            top: self.top_vote,
        }
    }
}

/// The result of a template: its early answer, or the placement facing
/// `side` (the only one when there is no choice) concluded.
fn result_of(
    shared: &Shared<'_>,
    template: &Template,
    prepared: Result<Prepared, Box<Detection>>,
    side: Option<&'static str>,
    opts: &Options,
    host: &Host<'_>,
    dbg: &Debug,
) -> Detection {
    let Prepared {
        anchor,
        index,
        fits,
        out,
        clock,
        ..
    } = match prepared {
        Ok(p) => p,
        Err(d) => return *d,
    };
    let k = fits
        .iter()
        .position(|f| Some(f.front_is) == side)
        .unwrap_or(0);
    let margin = match fits.as_slice() {
        [a, b] => {
            let (this, other) = if k == 0 { (a, b) } else { (b, a) };
            let (c, o) = (this.facing_cost(), other.facing_cost());
            Some((o - c) / (0.5 * (o + c)).max(1e-9))
        }
        _ => None,
    };
    let fit = fits.into_iter().nth(k).expect("at least one placement");
    let placed = Placed {
        shared,
        template,
        anchor: &anchor,
        index: &index,
        fit,
    };
    let mut d = conclude(placed, out, opts, host, dbg, clock);
    if let Some(m) = margin {
        d.evidence.push(("facing_margin", m));
    }
    d
}

/// One placement of a template with what it was placed on.
struct Placed<'a> {
    shared: &'a Shared<'a>,
    template: &'a Template,
    anchor: &'a AnchorFound,
    index: &'a PointIndex,
    fit: Fit,
}

/// The curves, key points and confidence of one placement.
fn conclude(
    placed: Placed<'_>,
    mut out: Detection,
    opts: &Options,
    host: &Host<'_>,
    dbg: &Debug,
    mut clock: Clock,
) -> Detection {
    let Placed {
        shared,
        template,
        anchor,
        index,
        fit: mut best,
    } = placed;
    let work = shared.work;
    let polys = crate::place::registered(template, &best.frame, &best.deformation);
    crate::place::to_corners(template, index, &mut best.traced, &polys, &best.frame);
    crate::place::to_sill(template, index, &mut best.traced, &best.frame);
    crate::glass::to_glass_ends(template, index, &work.rgb, &mut best.traced, &best.frame);
    crate::place::to_top(template, index, &mut best.traced, &best.frame);
    dbg.registration(&work.rgb, index, template, &best.frame, &best.deformation);

    host.progress(0.9, "fitting Béziers");
    let s = work.scale;
    let to_input = |p: [f64; 2]| [p[0] * s, p[1] * s];
    let mut ends: BTreeMap<&str, Vec<[f64; 2]>> = BTreeMap::new();
    let mut total_len = 0.0;
    let mut covered_len = 0.0;
    let mut missing: Vec<&str> = Vec::new();
    let mut fitted: BTreeMap<usize, Vec<[f64; 2]>> = BTreeMap::new();
    for (ci, tr) in &best.traced {
        let tc = &template.curves[*ci];
        let pts: Vec<[f64; 2]> = tr.points.iter().map(|&p| to_input(p)).collect();
        let chain = fit_chain(&pts, 1.5 * s, 4);
        fitted.insert(
            *ci,
            chain
                .sample_by_arc_step(0.5 * s)
                .iter()
                .map(|q| [q.point.x / s, q.point.y / s])
                .collect::<Vec<[f64; 2]>>(),
        );
        let len = tr.points.len() as f64;
        total_len += len;
        covered_len += len * tr.coverage;
        out.curve_confidence.push((tc.label.clone(), tr.coverage));
        if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
            eprintln!(
                "curve {} {} coverage {:.3} stations {} from {:?} to {:?} {}",
                template.id,
                tc.label,
                tr.coverage,
                tr.points.len(),
                pts.first().map(|p| p.map(|x| x.round())),
                pts.last().map(|p| p.map(|x| x.round())),
                best.front_is
            );
        }
        if tr.coverage < MIN_CURVE_COVERAGE {
            // Mostly guessed from the template: not a found line.
            missing.push(tc.label.as_str());
            continue;
        }
        ends.entry(tc.from.as_str()).or_default().push(pts[0]);
        ends.entry(tc.to.as_str())
            .or_default()
            .push(pts[pts.len() - 1]);
        let mut curve = Curve::new(tc.label.clone(), chain);
        curve.label = tc.label.clone();
        curve
            .extra
            .insert("confidence".into(), serde_json::json!(round3(tr.coverage)));
        out.curves.push(curve);
    }
    if !missing.is_empty() {
        out.warnings.push(format!(
            "not found (under {:.0} % of the line on image edges): {}",
            MIN_CURVE_COVERAGE * 100.0,
            missing.join(", ")
        ));
    }
    let coverage = if total_len > 0.0 {
        covered_len / total_len
    } else {
        0.0
    };
    let anchor_score = match &anchor {
        AnchorFound::Wheels(p) => p.score.clamp(0.0, 1.0),
        AnchorFound::Box(_) => 1.0,
    };
    // A template half of whose curves are not on the picture's edges has
    // not found the product, however well its other half fits; which
    // template fits best is a question of fit alone (counting curves
    // would favour the template with fewer of them).
    let n_curves = template.curves.len().max(1) as f64;
    let found = (n_curves - missing.len() as f64) / n_curves;
    out.fit = (anchor_score * coverage).sqrt();
    out.confidence = out.fit * found;
    out.evidence = vec![
        ("anchor", anchor_score),
        ("coverage", coverage),
        ("chamfer", best.chamfer),
        ("found", found),
    ];
    // Key points: where the found curves start and end; the wheel centres
    // where the wheels are; a point at a curve's extreme along the length
    // (a bumper tip) at the found curve's extreme; others where the
    // registered template puts them, snapped onto a found curve nearby.
    let found_curve = |ci: usize| {
        best.traced
            .iter()
            .find(|(c, t)| *c == ci && t.coverage >= MIN_CURVE_COVERAGE && !t.points.is_empty())
            .map(|(_, t)| t)
    };
    // The found wheels, front first.
    let front_rear = match &anchor {
        AnchorFound::Wheels(p) if best.front_is == "left" => Some((p.left, p.right)),
        AnchorFound::Wheels(p) => Some((p.right, p.left)),
        AnchorFound::Box(_) => None,
    };
    // The template's wheel key points with the wheels found for them.
    let wheels_of: Vec<(&str, Circle)> = match (front_rear, &template.anchor) {
        (Some((f, r)), Anchor::Wheels { front, rear, .. }) => {
            vec![(front.as_str(), f), (rear.as_str(), r)]
        }
        _ => Vec::new(),
    };
    let wheel_centres: Vec<(&str, [f64; 2])> =
        wheels_of.iter().map(|(n, c)| (*n, [c.cx, c.cy])).collect();
    // A key point on the template's tyre (a motorcycle's tips, which are
    // its tyres' ends) goes to the same place on the found tyre, whose
    // radius the template's fixed one only approximates.
    let found_tyres: Vec<([f64; 2], Circle)> = wheels_of
        .iter()
        .filter_map(|(n, c)| Some((*template.keypoints.get(*n)?, *c)))
        .collect();
    let onto_tyre = |p: [f64; 2]| {
        let Anchor::Wheels { radius, .. } = &template.anchor else {
            return None;
        };
        found_tyres.iter().find_map(|(c, found)| {
            ((dist(p, *c) / radius - 1.0).abs() <= ON_TYRE).then(|| {
                let (a, b) = (best.frame.apply(*c), best.frame.apply(p));
                let d = dist(a, b);
                (d > 0.0).then(|| {
                    [
                        found.cx + (b[0] - a[0]) / d * found.r,
                        found.cy + (b[1] - a[1]) / d * found.r,
                    ]
                })
            })?
        })
    };
    let outlines: Vec<Vec<[f64; 2]>> = template.curves.iter().map(outline).collect();
    for (name, p) in &template.keypoints {
        let extreme = outlines.iter().enumerate().find_map(|(ci, c)| {
            let d = extreme_direction(c, *p)?;
            found_curve(ci)?;
            let (u, v) = (best.frame.u, best.frame.v);
            // On the fitted Béziers, not the traced stations: a traced
            // arch's wiggles would move its top.
            let di = [d[0] * u[0] + d[1] * v[0], d[0] * u[1] + d[1] * v[1]];
            fitted
                .get(&ci)?
                .iter()
                .max_by(|a, b| {
                    (a[0] * di[0] + a[1] * di[1]).total_cmp(&(b[0] * di[0] + b[1] * di[1]))
                })
                .copied()
        });
        let centre = wheel_centres
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, c)| *c);
        let kp = match (ends.get(name.as_str()), centre, extreme, onto_tyre(*p)) {
            (_, Some(c), _, _) => to_input(c),
            (Some(v), _, _, _) => [
                v.iter().map(|p| p[0]).sum::<f64>() / v.len() as f64,
                v.iter().map(|p| p[1]).sum::<f64>() / v.len() as f64,
            ],
            (None, None, Some(e), _) => to_input(e),
            (None, None, None, Some(t)) => to_input(t),
            (None, None, None, None) => {
                let reg = best.deformation.apply(best.frame.apply(*p));
                let snap = best
                    .traced
                    .iter()
                    .filter(|(_, t)| t.coverage > 0.3)
                    .flat_map(|(_, t)| t.points.iter())
                    .min_by(|a, b| dist(**a, reg).total_cmp(&dist(**b, reg)))
                    .copied()
                    .filter(|q| dist(*q, reg) < 0.05 * best.frame.scale());
                to_input(snap.unwrap_or(reg))
            }
        };
        out.keypoints.insert(name.clone(), kp);
    }
    snap_joints(&mut out, template, &ends);
    if let (AnchorFound::Wheels(p), Some((f, r))) = (&anchor, front_rear) {
        let to_input = |c: &Circle| Circle {
            cx: c.cx * s,
            cy: c.cy * s,
            r: c.r * s,
            score: c.score,
        };
        out.wheels = [f, r].iter().map(to_input).collect();
        // Middle axles front to rear.
        let mut middle: Vec<Circle> = p.middle.iter().flatten().map(to_input).collect();
        if best.front_is == "right" {
            middle.reverse();
        }
        out.middle_wheels = middle;
        out.front_is = Some(best.front_is);
    }
    dbg.curves(&work.rgb, &out, s);
    if out.confidence < opts.min_confidence {
        out.warnings.push(format!(
            "confidence {:.2} is below {:.2}: no {} found, no curves returned",
            out.confidence, opts.min_confidence, template.kind
        ));
        out.curves.clear();
        out.curve_confidence.clear();
    }
    clock.lap("fit");
    out.timings = clock.timings;
    out
}

/// [`TYRE_EDGE`], or `RESTYLE_DETECT_TYRE_EDGE` where set (sensitivity
/// runs of `detect-eval`).
fn tyre_edge() -> f64 {
    std::env::var("RESTYLE_DETECT_TYRE_EDGE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(TYRE_EDGE)
}

/// Whether any of a wheeled template's curves comes within [`TYRE_EDGE`]
/// of its typical tyre (a motorcycle's fork and swingarm start at the
/// wheels; a car's arches stand clear of them).
fn draws_on_tyres(t: &Template) -> bool {
    let Anchor::Wheels {
        front,
        rear,
        radius,
        ..
    } = &t.anchor
    else {
        return false;
    };
    let centres: Vec<[f64; 2]> = [front, rear]
        .iter()
        .filter_map(|k| t.keypoint(k).map(|p| [p.x, p.y]))
        .collect();
    let edge = tyre_edge() * radius;
    t.curves.iter().any(|c| {
        c.chain().sample_by_arc_step(0.005).iter().any(|s| {
            centres
                .iter()
                .any(|o| (s.point.x - o[0]).hypot(s.point.y - o[1]) < edge)
        })
    })
}

/// Keep the pieces at least `min_length` long.
fn drop_short(pieces: &mut Vec<Piece>, min_length: f64) {
    pieces.retain(|p| p.length() >= min_length);
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::tuning::ARCH_TOP;
    use crate::tyres::tyre_radii;
    use restyle_sdk::{BezierChain, ColorLayout, Pixels, Point};

    #[test]
    fn found_curves_that_nearly_meet_at_a_key_point_are_joined() {
        let t = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let chain = |p: [[f64; 2]; 4]| BezierChain::new(p.map(Point::from).to_vec()).unwrap();
        let mut out = Detection::default();
        // Windshield ends 4 px from the roof's start (chord ~ 220 px): joined.
        // The rocker stops 60 px short of the front arch's start: not.
        let curves = [
            (
                "windshield_line",
                [
                    [300.0, 300.0],
                    [340.0, 250.0],
                    [400.0, 210.0],
                    [496.0, 200.0],
                ],
            ),
            (
                "roof_line",
                [
                    [500.0, 200.0],
                    [600.0, 180.0],
                    [800.0, 180.0],
                    [900.0, 200.0],
                ],
            ),
            (
                "rocker_line",
                [
                    [400.0, 420.0],
                    [500.0, 422.0],
                    [700.0, 422.0],
                    [800.0, 420.0],
                ],
            ),
            (
                "wheel_arch_front",
                [
                    [340.0, 420.0],
                    [340.0, 300.0],
                    [160.0, 300.0],
                    [160.0, 420.0],
                ],
            ),
        ];
        let mut ends: BTreeMap<&str, Vec<[f64; 2]>> = BTreeMap::new();
        for (label, p) in curves {
            let tc = t.curves.iter().find(|c| c.label == label).unwrap();
            ends.entry(tc.from.as_str()).or_default().push(p[0]);
            ends.entry(tc.to.as_str()).or_default().push(p[3]);
            let mut c = Curve::new(label, chain(p));
            c.label = label.into();
            out.curves.push(c);
        }
        for (name, v) in &ends {
            let n = v.len() as f64;
            out.keypoints.insert(
                name.to_string(),
                [
                    v.iter().map(|p| p[0]).sum::<f64>() / n,
                    v.iter().map(|p| p[1]).sum::<f64>() / n,
                ],
            );
        }
        let before = out.curves.clone();
        snap_joints(&mut out, &t, &ends);
        assert_eq!(out.curves[0].source.end(), Point::new(498.0, 200.0));
        assert_eq!(out.curves[1].source.start(), Point::new(498.0, 200.0));
        // The handle moved with its end: the tangent is kept.
        let h = |c: &Curve| c.source.points()[2] - c.source.end();
        assert_eq!(h(&out.curves[0]), h(&before[0]));
        // Far apart: left where they were fitted.
        assert_eq!(out.curves[2], before[2]);
        assert_eq!(out.curves[3], before[3]);
    }

    /// A red upright cylinder with a domed shoulder on white, the way a
    /// product shot of a gas cylinder looks, 300 × 800.
    /// A `w` × `h` picture, `colour` where `inside` (pixel centres), white
    /// elsewhere.
    fn filled(w: u32, h: u32, colour: [u8; 3], inside: impl Fn(f64, f64) -> bool) -> Image {
        let mut px = Vec::with_capacity((w * h * 3) as usize);
        for y in 0..h {
            for x in 0..w {
                let c = if inside(x as f64 + 0.5, y as f64 + 0.5) {
                    colour
                } else {
                    [255, 255, 255]
                };
                px.extend_from_slice(&c);
            }
        }
        Image::new(w, h, ColorLayout::Rgb, Pixels::U8(px)).unwrap()
    }

    fn cylinder() -> Image {
        let (w, h) = (300u32, 800u32);
        let inside = |x: f64, y: f64| {
            let (l, r, top, bottom) = (60.0, 240.0, 160.0, 740.0);
            if y > bottom || x < l || x > r {
                return false;
            }
            if y >= top {
                return true;
            }
            // Dome: an ellipse cap from the shoulder up to y = 100, then
            // a collar 110..190 wide up to y = 60.
            let (cx, a, b) = (150.0, 90.0, 60.0);
            let dome = ((x - cx) / a).powi(2) + ((y - top) / b).powi(2) <= 1.0;
            dome || ((110.0..=190.0).contains(&x) && y >= 60.0)
        };
        filled(w, h, [200, 40, 30], inside)
    }

    #[test]
    fn a_box_anchored_template_finds_a_cylinders_profiles() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../templates/gas-cylinder.json");
        let t = Template::from_path(&path).unwrap();
        let d = detect(&cylinder(), &t, &Options::default(), &Host::detached());
        assert!(
            d.confidence > 0.5,
            "confidence {} {:?}",
            d.confidence,
            d.warnings
        );
        for (label, x) in [("left_profile", 60.0), ("right_profile", 240.0)] {
            let c = d
                .curves
                .iter()
                .find(|c| c.label == label)
                .unwrap_or_else(|| panic!("{label}"));
            for k in 0..=20 {
                let p = c
                    .source
                    .eval(k as f64 / 20.0 * c.source.segment_count() as f64);
                assert!((p.x - x).abs() < 4.0, "{label} at {p:?}");
            }
        }
        assert!(d.wheels.is_empty() && d.front_is.is_none());
    }

    /// A line drawing of a wheel-anchored template: its curves stroked in
    /// black, its tyres filled dark with light rims, front wheel on the
    /// left, wheelbase 700 px.
    pub(crate) fn drawing_of(t: &Template) -> Image {
        drawing_lifted(t, |p| p)
    }

    /// Where [`drawing_lifted`] puts template point `p`, image pixels.
    const DRAWN: (f32, f32, f32) = (700.0, 330.0, 560.0);

    /// The template's curves drawn in ink, its control points moved by
    /// `lift` (template frame), and its wheels as discs with rims.
    fn drawing_lifted(t: &Template, lift: impl Fn([f64; 2]) -> [f64; 2]) -> Image {
        drawing_with_axles(t, lift, &[], &[])
    }

    /// [`drawing_lifted`] with more wheels at frame x `middle` (a lorry's
    /// axles between its front and rear ones) and `clutter`, strokes
    /// between pairs of points in pixels (what stands behind the car).
    fn drawing_with_axles(
        t: &Template,
        lift: impl Fn([f64; 2]) -> [f64; 2],
        middle: &[f32],
        clutter: &[[(f32, f32); 2]],
    ) -> Image {
        use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Stroke, Transform};
        let (l, x0, y0) = DRAWN;
        let (w, h) = (1400u32, 720u32);
        let at = |p: restyle_sdk::Point| {
            let [x, y] = lift([p.x, p.y]);
            (x0 + x as f32 * l, y0 + y as f32 * l)
        };
        let mut pix = Pixmap::new(w, h).unwrap();
        pix.fill(Color::WHITE);
        let mut ink = Paint::default();
        ink.set_color_rgba8(20, 20, 20, 255);
        ink.anti_alias = true;
        let stroke = Stroke {
            width: 3.0,
            ..Stroke::default()
        };
        let mut draw = |pb: PathBuilder| {
            let path = pb.finish().unwrap();
            pix.stroke_path(&path, &ink, &stroke, Transform::identity(), None);
        };
        for c in &t.curves {
            let pts: Vec<(f32, f32)> = c.chain().points().iter().map(|&p| at(p)).collect();
            let mut pb = PathBuilder::new();
            pb.move_to(pts[0].0, pts[0].1);
            for k in (1..pts.len()).step_by(3) {
                let (a, b, e) = (pts[k], pts[k + 1], pts[k + 2]);
                pb.cubic_to(a.0, a.1, b.0, b.1, e.0, e.1);
            }
            draw(pb);
        }
        for [a, b] in clutter {
            let mut pb = PathBuilder::new();
            pb.move_to(a.0, a.1);
            pb.line_to(b.0, b.1);
            draw(pb);
        }
        let Anchor::Wheels { radius, .. } = t.anchor else {
            panic!("a wheel-anchored template")
        };
        let axles: Vec<f32> = [0.0, 1.0].iter().chain(middle).copied().collect();
        with_wheels(pix, &axles, radius as f32)
    }

    /// `pix` with an inked wheel of tyre radius `radius` (wheelbases) and
    /// a grey rim at each axle (wheelbase units, placed as [`DRAWN`]), as
    /// an RGB image.
    fn with_wheels(mut pix: tiny_skia::Pixmap, axles: &[f32], radius: f32) -> Image {
        use tiny_skia::{FillRule, Paint, PathBuilder, Transform};
        let (l, x0, y0) = DRAWN;
        let mut ink = Paint::default();
        ink.set_color_rgba8(20, 20, 20, 255);
        ink.anti_alias = true;
        let mut rim = Paint::default();
        rim.set_color_rgba8(190, 190, 190, 255);
        for cx in axles.iter().map(|a| x0 + a * l) {
            for (r, paint) in [(radius * l, &ink), (0.6 * radius * l, &rim)] {
                let circle = PathBuilder::from_circle(cx, y0, r).unwrap();
                pix.fill_path(
                    &circle,
                    paint,
                    FillRule::Winding,
                    Transform::identity(),
                    None,
                );
            }
        }
        let (w, h) = (pix.width(), pix.height());
        let px: Vec<u8> = pix
            .pixels()
            .iter()
            .flat_map(|p| [p.red(), p.green(), p.blue()])
            .collect();
        Image::new(w, h, ColorLayout::Rgb, Pixels::U8(px)).unwrap()
    }

    #[test]
    fn of_several_templates_the_one_drawn_wins() {
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let pickup = Template::from_json(crate::BUILTIN_PICKUP, "pickup").unwrap();
        let both = [car.clone(), pickup.clone()];
        for drawn in [&car, &pickup] {
            let d = detect_any(
                &drawing_of(drawn),
                &both,
                &Options::default(),
                &Host::detached(),
            );
            assert_eq!(d.template, drawn.id, "ranking {:?}", d.ranking);
            assert_eq!(d.ranking.len(), 2);
            assert!(d.ranking[0].1 >= d.ranking[1].1);
            assert_eq!(d.front_is, Some("left"));
        }
    }

    #[test]
    fn a_stretched_frame_moves_the_cabin_and_keeps_the_arches() {
        let f = Frame {
            pivot: -0.15,
            height: 2.0,
            lean: 0.1,
            ..Frame::affine([100.0, 500.0], [400.0, 0.0], [0.0, 400.0])
        };
        // Below the pivot (an arch, the rocker): the affine frame alone.
        assert_eq!(f.apply([0.14, -0.1]), [156.0, 460.0]);
        assert_eq!(f.apply([0.5, 0.02]), [300.0, 508.0]);
        // Above: twice as far above the pivot, leaned by 0.1 of that.
        let roof = f.apply([0.5, -0.45]);
        assert!(dist(roof, [288.0, 200.0]) < 1e-9, "{roof:?}");
        // Directions follow: a vertical one above the pivot leans and
        // doubles; below it is unchanged.
        assert_eq!(f.direction([0.5, -0.3], [0.0, -1.0]), [-40.0, -800.0]);
        assert_eq!(f.direction([0.5, 0.0], [0.0, -1.0]), [0.0, -400.0]);
    }

    /// Mean distance (px) from a found curve to template curve `label`
    /// as [`drawing_lifted`] drew it with `lift`.
    fn px_from_drawn(
        t: &Template,
        label: &str,
        found: &restyle_sdk::BezierChain,
        lift: impl Fn([f64; 2]) -> [f64; 2],
    ) -> f64 {
        let (l, x0, y0) = DRAWN;
        let drawn: Vec<[f64; 2]> = t
            .curves
            .iter()
            .find(|c| c.label == label)
            .unwrap()
            .chain()
            .sample_by_arc_step(0.01)
            .iter()
            .map(|s| {
                let [x, y] = lift([s.point.x, s.point.y]);
                [x0 as f64 + x * l as f64, y0 as f64 + y * l as f64]
            })
            .collect();
        let pts = found.sample_by_arc_step(5.0);
        pts.iter()
            .map(|s| {
                let q = [s.point.x, s.point.y];
                drawn
                    .iter()
                    .map(|&p| dist(p, q))
                    .fold(f64::INFINITY, f64::min)
            })
            .sum::<f64>()
            / pts.len() as f64
    }

    #[test]
    fn a_glasshouse_stretches_above_its_waist_only() {
        let f = Frame {
            pivot: -0.15,
            height: 1.0,
            waist: -0.3,
            upper: 2.0,
            ..Frame::affine([100.0, 500.0], [400.0, 0.0], [0.0, 400.0])
        };
        // Between the pivot and the waist (a belt at -0.26): as it was.
        assert!(dist(f.apply([0.5, -0.26]), [300.0, 396.0]) < 1e-9);
        // Above the waist: twice as far above it (a roof at -0.45 is
        // 0.3 above the waist, not 0.15).
        assert!(dist(f.apply([0.5, -0.45]), [300.0, 260.0]) < 1e-9);
        assert_eq!(f.direction([0.5, -0.4], [0.0, -1.0]), [0.0, -800.0]);
        assert_eq!(f.direction([0.5, -0.2], [0.0, -1.0]), [0.0, -400.0]);
    }

    #[test]
    fn a_tall_cabin_over_round_arches_is_found_at_its_height() {
        // A sketch's proportions: everything above the arches 1.6 times
        // the template's height (the cartoon sedan's cabin is about that),
        // the arches and sills as they are. The roof must be found on the
        // drawn roof, not on a line below it.
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let Anchor::Wheels { radius, .. } = car.anchor else {
            panic!("a wheel-anchored template")
        };
        let stretched = Frame {
            pivot: -ARCH_TOP * radius,
            height: 1.6,
            ..Frame::affine([0.0; 2], [1.0, 0.0], [0.0, 1.0])
        };
        let tall = |p: [f64; 2]| stretched.lifted(p);
        let d = detect(
            &drawing_lifted(&car, tall),
            &car,
            &Options::default(),
            &Host::detached(),
        );
        let roof = d
            .curves
            .iter()
            .find(|c| c.id == "roof_line")
            .expect("a roof line");
        let mean = px_from_drawn(&car, "roof_line", &roof.source, tall);
        // The drawn roof is 137 px above where the unstretched template
        // puts it; within a few px means found at its height.
        assert!(mean < 6.0, "roof {mean:.1} px from the drawn one");
    }

    #[test]
    fn templates_that_put_the_key_points_alike_agree() {
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let pickup = Template::from_json(crate::BUILTIN_PICKUP, "pickup").unwrap();
        let wheel = |cx: f64| Circle {
            cx,
            cy: 500.0,
            r: 80.0,
            score: 1.0,
        };
        // Wheelbase 600 px; the roof's end `dy` px apart; the wheel
        // centres are the anchor's, the same for both, and left out (they
        // would make the median 0).
        let found = |dy: f64, fit: f64| Detection {
            wheels: vec![wheel(100.0), wheel(700.0)],
            keypoints: [
                ("wheel_center_front", [100.0, 500.0]),
                ("wheel_center_rear", [700.0, 500.0]),
                ("roof_front", [300.0, 200.0 + dy]),
            ]
            .into_iter()
            .map(|(n, p)| (n.to_owned(), p))
            .collect(),
            fit,
            ..Detection::default()
        };
        let templates = [car.clone(), pickup.clone()];
        let same = agreement(&[found(0.0, 0.9), found(0.0, 0.8)], &templates, 0).unwrap();
        assert!((same - 1.0).abs() < 1e-12, "{same}");
        // 18 px is 0.03 wheelbases: half.
        let off = agreement(&[found(0.0, 0.9), found(18.0, 0.8)], &templates, 0).unwrap();
        assert!((off - 0.5).abs() < 1e-9, "{off}");
        // A template of another kind is no second opinion.
        let mut bike = pickup.clone();
        bike.kind = "motorcycle".into();
        assert!(agreement(&[found(0.0, 0.9), found(0.0, 0.8)], &[car, bike], 0).is_none());
    }

    #[test]
    fn clutter_behind_the_car_does_not_draw_its_lines_away() {
        // Foliage behind the roof: 900 short strokes at every angle, from
        // the picture's top down to 16 px (0.02 wheelbases) above the
        // roof's top, several times the car's own lines in edge pixels.
        // Registration drew the template up into them (the roof 190 px
        // off) before it kept to the edges near it (`tuning::CPD_REACH`).
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let mut state = 7u64;
        let mut rand = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut clutter = Vec::new();
        for _ in 0..900 {
            let (x, y) = (100.0 + 1200.0 * rand(), 10.0 + 160.0 * rand());
            let (a, l) = (std::f32::consts::PI * rand(), 15.0 + 30.0 * rand());
            clutter.push([(x, y), (x + l * a.cos(), y + l * a.sin())]);
        }
        let d = detect(
            &drawing_with_axles(&car, |p| p, &[], &clutter),
            &car,
            &Options::default(),
            &Host::detached(),
        );
        for label in ["roof_line", "belt_line", "rocker_line"] {
            let found = d
                .curves
                .iter()
                .find(|c| c.id == label)
                .unwrap_or_else(|| panic!("a {label}: {:?}", d.warnings));
            let mean = px_from_drawn(&car, label, &found.source, |p| p);
            assert!(mean < 6.0, "{label} {mean:.1} px from the drawn one");
        }
    }

    #[test]
    fn a_vans_tall_glasshouse_is_found_with_its_roof_and_belt() {
        // A van's proportions: the body up to the waist as the car
        // template's, the glasshouse above it 2.2 times as tall. One
        // stretch for both put the roof on the window sill or the belt
        // on the roof; the glasshouse's own stretch finds both.
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let Anchor::Wheels {
            radius,
            waist: Some(waist),
            ..
        } = car.anchor
        else {
            panic!("a wheel-anchored template with a waist")
        };
        let van = Frame {
            pivot: -ARCH_TOP * radius,
            height: 1.0,
            waist,
            upper: 2.2,
            ..Frame::affine([0.0; 2], [1.0, 0.0], [0.0, 1.0])
        };
        let lift = |p: [f64; 2]| van.lifted(p);
        let d = detect(
            &drawing_lifted(&car, lift),
            &car,
            &Options::default(),
            &Host::detached(),
        );
        for label in ["roof_line", "belt_line"] {
            let found = d
                .curves
                .iter()
                .find(|c| c.id == label)
                .unwrap_or_else(|| panic!("a {label}"));
            let mean = px_from_drawn(&car, label, &found.source, lift);
            assert!(mean < 6.0, "{label} {mean:.1} px from the drawn one");
        }
    }

    #[test]
    fn a_roof_top_is_the_found_roofs_highest_point() {
        // The roof's crown drawn forward of the template's (its handles
        // moved), so the highest point is not where the template has it.
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let moved = [
            ([0.55, -0.48], [0.55, -0.54]),
            ([0.72, -0.48], [0.72, -0.45]),
        ];
        let lift = |p: [f64; 2]| {
            moved
                .iter()
                .find(|(from, _)| dist(*from, p) < 1e-9)
                .map_or(p, |(_, to)| *to)
        };
        let d = detect(
            &drawing_lifted(&car, lift),
            &car,
            &Options::default(),
            &Host::detached(),
        );
        // The drawn roof's highest point.
        let mut roof = car
            .curves
            .iter()
            .find(|c| c.label == "roof_line")
            .unwrap()
            .clone();
        roof.points = roof.points.iter().map(|p| lift(*p)).collect();
        let top = roof
            .chain()
            .sample_by_arc_step(0.001)
            .iter()
            .map(|s| [s.point.x, s.point.y])
            .min_by(|a, b| a[1].total_cmp(&b[1]))
            .unwrap();
        let (l, x0, y0) = DRAWN;
        let (l, x0, y0) = (l as f64, x0 as f64, y0 as f64);
        let drawn = [x0 + top[0] * l, y0 + top[1] * l];
        let found = d.keypoints["roof_top"];
        // The template's top lies 0.63 along; the drawn one near 0.5.
        assert!(top[0] < 0.57, "{top:?}");
        assert!(
            dist(found, drawn) < 0.02 * l,
            "roof top at {found:?}, the drawn roof's highest point at {drawn:?}"
        );
    }

    #[test]
    fn the_car_templates_draw_nothing_on_their_tyres_and_the_motorcycle_does() {
        for (json, on) in [
            (crate::BUILTIN_CAR, false),
            (crate::BUILTIN_PICKUP, false),
            (crate::BUILTIN_MOTORCYCLE, true),
        ] {
            let t = Template::from_json(json, "t.json").unwrap();
            assert_eq!(draws_on_tyres(&t), on, "{}", t.id);
        }
    }

    #[test]
    fn a_tyre_is_not_taken_for_its_arch() {
        // The car drawn without its wheel arches: the only edges where
        // the arches should be are the tyres'. Those belong to the
        // wheels; the arches are reported missing, not traced round
        // the tyres (as on a lamp's round feet, whose "arches" raised
        // the confidence of a decoy).
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let mut bare = car.clone();
        bare.curves.retain(|c| !c.label.starts_with("wheel_arch"));
        let d = detect(
            &drawing_of(&bare),
            &car,
            &Options::default(),
            &Host::detached(),
        );
        assert_eq!(d.wheels.len(), 2, "{:?}", d.warnings);
        for arch in ["wheel_arch_front", "wheel_arch_rear"] {
            assert!(
                !d.curves.iter().any(|c| c.id == arch),
                "{arch} found on the tyre"
            );
        }
        assert!(d.curves.iter().any(|c| c.id == "roof_line"));
    }

    #[test]
    fn bumper_tips_and_tops_are_their_curves_extremes() {
        let t = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let dir = |k: &str| {
            let p = t.keypoint(k).unwrap();
            t.curves
                .iter()
                .find_map(|c| extreme_direction(&outline(c), [p.x, p.y]))
        };
        assert_eq!(dir("front_tip"), Some([-1.0, 0.0]));
        assert_eq!(dir("rear_tip"), Some([1.0, 0.0]));
        // A roof's and an arch's tops are their highest points.
        for k in ["roof_top", "arch_top_front", "arch_top_rear"] {
            assert_eq!(dir(k), Some([0.0, -1.0]), "{k}");
        }
        // Curve ends are placed otherwise.
        for k in ["hood_front", "belt_front", "roof_front"] {
            assert_eq!(dir(k), None, "{k}");
        }
    }

    #[test]
    fn a_picture_too_small_for_two_wheels_is_refused_at_once() {
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let min = crate::tuning::MIN_SIDE;
        for (w, h) in [(1, 1), (8, 8), (min - 1, 200), (400, min - 1)] {
            let px = vec![128u8; (w * h * 3) as usize];
            let img = Image::new(w, h, ColorLayout::Rgb, Pixels::U8(px)).unwrap();
            let d = detect(&img, &car, &Options::default(), &Host::detached());
            assert!(d.curves.is_empty() && d.wheels.is_empty());
            let size = format!("{w} x {h} px is too small");
            assert!(
                d.warnings.iter().any(|m| m.contains(&size)),
                "{:?}",
                d.warnings
            );
        }
        // At the least size detection runs (and finds nothing on grey).
        let px = vec![128u8; (min * min * 3) as usize];
        let img = Image::new(min, min, ColorLayout::Rgb, Pixels::U8(px)).unwrap();
        let d = detect(&img, &car, &Options::default(), &Host::detached());
        assert!(!d.warnings.iter().any(|m| m.contains("too small")));
    }

    #[test]
    fn a_dark_picture_is_read_on_log_brightness() {
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        // White paper at a quarter of its brightness: mean under DARK.
        let mut dark = drawing_of(&car);
        let Pixels::U8(px) = dark.pixels_mut() else {
            panic!("8-bit drawing")
        };
        px.iter_mut().for_each(|v| *v /= 4);
        let d = detect(&dark, &car, &Options::default(), &Host::detached());
        assert!(
            d.warnings
                .iter()
                .any(|w| w.contains("edges found on log brightness")),
            "{:?}",
            d.warnings
        );
        assert_eq!(d.wheels.len(), 2);
        assert!(
            d.confidence > Options::default().min_confidence,
            "{}",
            d.confidence
        );
        assert!(d.curves.iter().any(|c| c.id == "roof_line"));
    }

    /// Edge pixels on the lower halves of rings of these radii around
    /// each centre, with radial gradients.
    fn rings(centres: &[([f64; 2], &[f64])]) -> Edges {
        let (w, h) = (400usize, 160usize);
        let mut e = Edges::blank(w, h);
        for (c, radii) in centres {
            for &r in *radii {
                for k in 0..720 {
                    let a = k as f64 * std::f64::consts::PI / 720.0;
                    let (x, y) = (c[0] + r * a.cos(), c[1] + r * a.sin());
                    let i = y as usize * w + x as usize;
                    e.edge[i] = true;
                    e.magnitude[i] = 1.0;
                    e.direction[i] = [a.cos() as f32, a.sin() as f32];
                }
            }
        }
        e
    }

    /// The lower half of a ring of radius `r` at `c`, one edge pixel every
    /// `step` 720ths of a half-turn: an outline seen only in part.
    fn sparse_ring(edges: &mut Edges, c: [f64; 2], r: f64, step: usize) {
        for k in (0..720).step_by(step) {
            let a = k as f64 * std::f64::consts::PI / 720.0;
            let (x, y) = (c[0] + r * a.cos(), c[1] + r * a.sin());
            let i = y as usize * edges.width + x as usize;
            edges.edge[i] = true;
            edges.direction[i] = [a.cos() as f32, a.sin() as f32];
        }
    }

    /// Both tyres grown to radius `r`, within 2.5 px.
    fn assert_both_near(a: Circle, b: Circle, r: f64) {
        assert!(
            (a.r - r).abs() < 2.5 && (b.r - r).abs() < 2.5,
            "{a:?} {b:?}"
        );
    }

    /// A wheel circle of radius `r` at `c`, as the Hough would give it.
    fn ring_circle(c: [f64; 2], r: f64) -> Circle {
        Circle {
            cx: c[0],
            cy: c[1],
            r,
            score: 1.0,
        }
    }

    #[test]
    fn tyres_are_grown_as_a_pair_of_one_size() {
        // Left: its tyre at 30 px and a ring at 40 (a mud flap, say);
        // right: its tyre at 31 alone. The left wheel alone would take 40.
        let (l, r) = ([100.0, 60.0], [300.0, 60.0]);
        let edges = rings(&[(l, &[30.0, 40.0]), (r, &[31.0])]);
        let circle = |c: [f64; 2]| ring_circle(c, 20.0);
        let alone = tyre_radii(&edges, circle(l))[0] as f64;
        assert!((alone - 40.0).abs() <= 2.5, "{alone}");
        let (a, b) = tyres_of(&edges, circle(l), circle(r));
        assert!((a.r - 30.0).abs() < 1.5, "{a:?}");
        assert!((b.r - 31.0).abs() < 1.5, "{b:?}");
    }

    #[test]
    fn one_tyre_seen_sets_the_size_of_the_other() {
        // Both wheels: a rim at 40 px, seen all round, and a tyre at 60.
        // The left tyre is seen all round too; the right one only in part
        // (a small picture enlarged: its lower edge on the shadow is faint),
        // under the bar a tyre on its own must clear. The rims made a pair
        // of one size, and both wheels came out at 40.
        let (l, r) = ([100.0, 50.0], [300.0, 50.0]);
        let mut edges = rings(&[(l, &[40.0, 60.0]), (r, &[40.0])]);
        sparse_ring(&mut edges, r, 60.0, 14);
        let rim = |c: [f64; 2]| ring_circle(c, 40.0);
        assert!(tyre_radii(&edges, rim(r)).iter().all(|&x| x < 50));
        let (a, b) = tyres_of(&edges, rim(l), rim(r));
        assert_both_near(a, b, 60.0);
    }

    #[test]
    fn the_tyre_is_found_inside_an_arch_the_hough_took() {
        // The Hough took each wheel's arch (70 px: it has no lower half,
        // a dark tyre on its shadow showed less outline); the tyre at 60
        // and its rim at 40 are inside it. Growing only outward kept 70.
        let (l, r) = ([100.0, 50.0], [300.0, 50.0]);
        let edges = rings(&[(l, &[40.0, 60.0]), (r, &[40.0, 60.0])]);
        let arch = |c: [f64; 2]| ring_circle(c, 70.0);
        let (a, b) = tyres_of(&edges, arch(l), arch(r));
        assert_both_near(a, b, 60.0);
    }

    #[test]
    fn a_broad_hump_around_a_tyre_is_not_the_tyre() {
        // Each wheel: its tyre at 60 px, sharp, and around it from 68 to
        // 110 px a blurred shadow's edges, densest at 88 and thinning out
        // slowly either side: a broad hump that peaks, larger than the
        // tyre, and the largest pair would take it.
        let (l, r) = ([150.0, 30.0], [400.0, 30.0]);
        let mut edges = Edges::blank(560, 160);
        for c in [l, r] {
            sparse_ring(&mut edges, c, 60.0, 1);
            for rr in 68..=110 {
                let d = (rr as f64 - 88.0) / 14.0;
                let step = (20.0 * (0.5 * d * d).exp()).round() as usize;
                sparse_ring(&mut edges, c, rr as f64, step);
            }
        }
        let circle = |c: [f64; 2]| ring_circle(c, 55.0);
        let found = tyre_radii(&edges, circle(l));
        assert!(found.iter().all(|&x| x < 66), "{found:?}");
        let (a, b) = tyres_of(&edges, circle(l), circle(r));
        assert_both_near(a, b, 60.0);
    }

    #[test]
    fn a_weak_ring_just_outside_a_tyre_is_not_the_tyre() {
        // Each wheel: its tyre at 80 px and, 12 % out, a sparse ring
        // (grass or a shadow rippling the profile). The
        // largest pair would take the ripples.
        let (l, r) = ([100.0, 50.0], [300.0, 50.0]);
        let mut edges = rings(&[(l, &[80.0]), (r, &[80.0])]);
        for c in [l, r] {
            sparse_ring(&mut edges, c, 90.0, 6);
        }
        let circle = |c: [f64; 2]| ring_circle(c, 45.0);
        let found = tyre_radii(&edges, circle(l));
        assert!(found.iter().all(|&x| x < 86), "{found:?}");
        let (a, b) = tyres_of(&edges, circle(l), circle(r));
        assert_both_near(a, b, 80.0);
    }

    #[test]
    fn short_pieces_are_dropped_long_ones_kept() {
        let piece = |len: f64| {
            let points: Vec<[f64; 2]> = (0..=10).map(|k| [k as f64 * len / 10.0, 5.0]).collect();
            Piece {
                ctrl: [points[0], points[5], points[10]],
                points,
                error: 0.0,
            }
        };
        let mut pieces = vec![piece(20.0), piece(80.0), piece(74.0), piece(75.0)];
        drop_short(&mut pieces, 75.0);
        let kept: Vec<f64> = pieces.iter().map(|p| p.length().round()).collect();
        assert_eq!(kept, vec![80.0, 75.0]);
    }

    #[test]
    fn no_wheels_no_curves() {
        let t = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let d = detect(&cylinder(), &t, &Options::default(), &Host::detached());
        assert!(d.curves.is_empty());
        assert!(d.confidence < Options::default().min_confidence);
        assert!(!d.warnings.is_empty());
    }

    /// A lamp on a plank with two round feet, on white: a wheel pair a car
    /// could have, under something five wheelbases tall.
    #[test]
    fn a_tall_thing_on_two_round_feet_is_not_a_vehicle() {
        let (l, r, cy, rw) = (200.0, 500.0, 1300.0, 45.0);
        let wheel = |x: f64, y: f64| (x - l).hypot(y - cy) <= rw || (x - r).hypot(y - cy) <= rw;
        let hub = |x: f64, y: f64| (x - l).hypot(y - cy) <= 20.0 || (x - r).hypot(y - cy) <= 20.0;
        let plank = |x: f64, y: f64| (100.0..600.0).contains(&x) && (1235.0..1275.0).contains(&y);
        let pole = |x: f64, y: f64| (330.0..370.0).contains(&x) && (250.0..1235.0).contains(&y);
        let shade = |x: f64, y: f64| {
            (60.0..250.0).contains(&y) && (x - 350.0).abs() < 120.0 + 0.6 * (y - 60.0)
        };
        let lamp = filled(700, 1400, [60, 60, 60], |x, y| {
            (wheel(x, y) && !hub(x, y)) || plank(x, y) || pole(x, y) || shade(x, y)
        });
        let t = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let d = detect(&lamp, &t, &Options::default(), &Host::detached());
        assert!(d.curves.is_empty(), "{:?}", d.warnings);
        assert!(
            d.warnings
                .iter()
                .any(|w| w.contains("wheelbases above its wheels")),
            "{:?}",
            d.warnings
        );
    }

    /// A capsule lying low in the picture (a rolled mat, a pill): its
    /// round ends are half circles of a radius and distance a car's tyres
    /// could have, and nothing lies beyond them.
    fn capsule() -> Image {
        let (w, h) = (1200u32, 700u32);
        let (l, r, cy, rc) = (150.0, 1050.0, 560.0, 90.0);
        let inside = |x: f64, y: f64| {
            let cx = x.clamp(l + rc, r - rc);
            (x - cx).hypot(y - cy) <= rc
        };
        filled(w, h, [170, 130, 80], inside)
    }

    #[test]
    fn a_filled_shapes_outline_is_one_edge() {
        // Enlarged to the working size, a hard-edged shape's outline drew
        // a second ridge 2 px outside the first (the capsule's ends came
        // out as two concentric arcs), when each pixel chose its scale on
        // its own.
        let img = capsule();
        let work = raster::working(&img);
        let e = edges::detect(&work.rgb, &EdgeParams::default());
        let k = work.scale.recip();
        let (l, r, cy, rc) = (150.0 * k, 1050.0 * k, 560.0 * k, 90.0 * k);
        let mut off = Vec::new();
        for y in 0..e.height {
            for x in 0..e.width {
                if e.edge[y * e.width + x] {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let cx = px.clamp(l + rc, r - rc);
                    let d = ((px - cx).hypot(py - cy) - rc).abs();
                    if d > 1.5 {
                        off.push((x, y, d));
                    }
                }
            }
        }
        assert!(
            off.is_empty(),
            "{} edge pixels off the outline: {:?}",
            off.len(),
            &off[..off.len().min(5)]
        );
    }

    #[test]
    fn round_ends_with_nothing_beyond_them_are_not_wheels() {
        let img = capsule();
        let work = raster::working(&img);
        let edges = edges::detect(&work.rgb, &EdgeParams::default());
        let w = work.rgb.width() as f64;
        // The ends, at working scale: half circles a car's tyres could be,
        // as far apart as a car's axles …
        let end = |cx: f64| Circle {
            cx: cx * work.scale.recip(),
            cy: 560.0 * work.scale.recip(),
            r: 90.0 * work.scale.recip(),
            score: 0.5,
        };
        let (l, r) = (end(240.0), end(960.0));
        assert!(r.cx - l.cx > 0.3 * w && l.r > 0.03 * w);
        // … but the body does not run on past them.
        assert_eq!(hough::overhangs(&edges, &l, &r), [0, 0]);
        let t = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let d = detect(&img, &t, &Options::default(), &Host::detached());
        assert!(d.wheels.is_empty() && d.curves.is_empty(), "{:?}", d.wheels);
        // A car drawing keeps its wheels: its bumpers lie beyond them.
        let car = drawing_of(&t);
        let found = detect(&car, &t, &Options::default(), &Host::detached());
        assert_eq!(found.wheels.len(), 2);
        let car_work = raster::working(&car);
        let at_work = |c: &Circle| Circle {
            cx: c.cx / car_work.scale,
            cy: c.cy / car_work.scale,
            r: c.r / car_work.scale,
            ..*c
        };
        let car_edges = edges::detect(&car_work.rgb, &EdgeParams::default());
        let mut ends: Vec<Circle> = found.wheels.iter().map(at_work).collect();
        ends.sort_by(|a, b| a.cx.total_cmp(&b.cx));
        let [a, b] = hough::overhangs(&car_edges, &ends[0], &ends[1]);
        assert!(
            a.min(b) > 0,
            "the car's body runs on past both wheels: {a}, {b}"
        );
    }

    /// The motorcycle template, as shipped.
    fn motorcycle() -> Template {
        Template::from_json(crate::BUILTIN_MOTORCYCLE, "motorcycle").unwrap()
    }

    #[test]
    fn a_car_is_no_motorcycle_its_body_runs_past_the_wheels() {
        // The motorcycle template's wheels are its ends; a car's body runs
        // on past both. Offered a car with the motorcycle template beside
        // the car's, the motorcycle's anchor refuses the car's wheels.
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let img = drawing_of(&car);
        let bike = detect(&img, &motorcycle(), &Options::default(), &Host::detached());
        let (l, x0, y0) = DRAWN;
        let both = [x0, x0 + l].iter().all(|&cx| {
            bike.wheels
                .iter()
                .any(|w| (w.cx - cx as f64).abs() < 20.0 && (w.cy - y0 as f64).abs() < 20.0)
        });
        assert!(!both, "{:?}", bike.wheels);
        let d = detect_any(
            &img,
            &[car.clone(), motorcycle()],
            &Options::default(),
            &Host::detached(),
        );
        assert_eq!(d.template, car.id, "ranking {:?}", d.ranking);
        assert_eq!(d.wheels.len(), 2);
    }

    #[test]
    fn a_motorcycles_tips_are_its_found_tyres_ends() {
        // Drawn with tyres larger than the template's (0.25 against 0.21
        // wheelbases): the tips, on the template's tyres, follow the found
        // ones, not the template's radius.
        let bike = motorcycle();
        let mut big = bike.clone();
        if let Anchor::Wheels { radius, .. } = &mut big.anchor {
            *radius = 0.25;
        }
        let d = detect(
            &drawing_of(&big),
            &bike,
            &Options::default(),
            &Host::detached(),
        );
        assert_eq!(d.wheels.len(), 2, "{:?}", d.warnings);
        let (l, x0, y0) = DRAWN;
        let (l, x0, y0) = (l as f64, x0 as f64, y0 as f64);
        for (name, x) in [("front_tip", x0 - 0.25 * l), ("rear_tip", x0 + 1.25 * l)] {
            let p = d.keypoints[name];
            assert!(
                dist(p, [x, y0]) < 0.012 * l,
                "{name} at {p:?}, its tyre's end at {:?}",
                [x, y0]
            );
        }
    }

    #[test]
    fn a_motorcycle_is_found_by_its_template_and_not_by_the_cars() {
        let bike = motorcycle();
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let pickup = Template::from_json(crate::BUILTIN_PICKUP, "pickup").unwrap();
        let img = drawing_of(&bike);
        // Its wheels are too big for a car's, so the car templates see its
        // rims at best (as a pair of wheels under no car).
        let cars = detect_any(
            &img,
            &[car.clone(), pickup.clone()],
            &Options::default(),
            &Host::detached(),
        );
        let all = [car, pickup, bike.clone()];
        let d = detect_any(&img, &all, &Options::default(), &Host::detached());
        assert_eq!(d.template, bike.id, "ranking {:?}", d.ranking);
        assert_eq!(d.front_is, Some("left"));
        let (l, x0, y0) = DRAWN;
        let r = 0.21 * l as f64;
        for (w, cx) in d.wheels.iter().zip([x0, x0 + l]) {
            assert!((w.cx - cx as f64).abs() < 0.02 * 1400.0, "{w:?}");
            assert!((w.cy - y0 as f64).abs() < 0.02 * 1400.0, "{w:?}");
            assert!((w.r / r - 1.0).abs() < 0.1, "{w:?} vs radius {r}");
        }
        let labels: Vec<&str> = d.curves.iter().map(|c| c.label.as_str()).collect();
        assert!(labels.len() >= 3, "{labels:?}, warnings {:?}", d.warnings);
        assert!(
            d.confidence > cars.confidence + 0.1,
            "motorcycle {} vs cars {}",
            d.confidence,
            cars.confidence
        );
        // Mirrored, the front is on the right.
        let Pixels::U8(px) = img.pixels() else {
            unreachable!()
        };
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut flipped = px.clone();
        for y in 0..h {
            for x in 0..w {
                let (a, b) = ((y * w + x) * 3, (y * w + (w - 1 - x)) * 3);
                flipped[a..a + 3].copy_from_slice(&px[b..b + 3]);
            }
        }
        let mirror = Image::new(
            img.width(),
            img.height(),
            ColorLayout::Rgb,
            Pixels::U8(flipped),
        )
        .unwrap();
        let m = detect_any(&mirror, &all, &Options::default(), &Host::detached());
        assert_eq!(m.template, bike.id);
        assert_eq!(m.front_is, Some("right"));
    }

    /// `img` (RGB, 8 bits) with every channel through `f` (0..1).
    fn retoned(img: &Image, f: impl Fn(f64) -> f64) -> Image {
        let Pixels::U8(px) = img.pixels() else {
            unreachable!()
        };
        let px = px
            .iter()
            .map(|&v| (f(v as f64 / 255.0).clamp(0.0, 1.0) * 255.0).round() as u8)
            .collect();
        Image::new(img.width(), img.height(), ColorLayout::Rgb, Pixels::U8(px)).unwrap()
    }

    /// The largest distance between the wheels of two detections, and
    /// the mean distance between their roof lines, px.
    fn apart(a: &Detection, b: &Detection) -> (f64, f64) {
        let wheels = a
            .wheels
            .iter()
            .zip(&b.wheels)
            .map(|(p, q)| (p.cx - q.cx).hypot(p.cy - q.cy))
            .fold(0.0, f64::max);
        let roof = |d: &Detection| {
            d.curves
                .iter()
                .find(|c| c.label == "roof_line")
                .map(|c| c.source.clone())
                .expect("a roof line")
        };
        let (ra, rb) = (roof(a), roof(b));
        let along = |c: &restyle_sdk::BezierChain, n: usize| -> Vec<restyle_sdk::Point> {
            let segments = c.segment_count() as f64;
            (0..=n)
                .map(|k| c.eval(segments * k as f64 / n as f64))
                .collect()
        };
        let (pa, pb) = (along(&ra, 60), along(&rb, 300));
        let mean = pa
            .iter()
            .map(|p| {
                pb.iter()
                    .map(|q| (p.x - q.x).hypot(p.y - q.y))
                    .fold(f64::INFINITY, f64::min)
            })
            .sum::<f64>()
            / pa.len() as f64;
        (wheels, mean)
    }

    #[test]
    fn a_retoned_copy_gives_the_same_wheels_and_roof() {
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let img = drawing_of(&car);
        let opts = Options::default();
        let base = detect(&img, &car, &opts, &Host::detached());
        assert_eq!(base.wheels.len(), 2);
        // The re-toning: gamma 0.6 and 1.6, a tone-mapping curve,
        // one stop down (about × 0.73 in sRGB).
        type ToneCurve = fn(f64) -> f64;
        let curves: [(&str, ToneCurve); 4] = [
            ("gamma 0.6", |x| x.powf(0.6)),
            ("gamma 1.6", |x| x.powf(1.6)),
            ("tone-mapped", |x| 2.0 * x / (1.0 + x)),
            ("−1 EV", |x| 0.73 * x),
        ];
        let length = 1.6 * DRAWN.0 as f64;
        for (name, f) in curves {
            let d = detect(&retoned(&img, f), &car, &opts, &Host::detached());
            assert_eq!(d.wheels.len(), 2, "{name}: {:?}", d.warnings);
            assert_eq!(d.front_is, base.front_is, "{name}");
            let (wheels, roof) = apart(&base, &d);
            assert!(
                wheels < 0.005 * 1400.0,
                "{name}: wheels {wheels:.1} px apart"
            );
            assert!(roof < 0.015 * length, "{name}: roof {roof:.1} px apart");
        }
    }

    #[test]
    fn a_tiny_cut_out_is_found_like_a_large_one() {
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let big = drawing_of(&car);
        let Pixels::U8(px) = big.pixels() else {
            unreachable!()
        };
        // 140 px wide, the car's ink (thickened to 15 px, so its lines
        // are 1.5 px wide once small) as alpha over transparent black: a
        // small cut-out whose every line is its alpha's outline.
        let (w, h) = (big.width() as usize, big.height() as usize);
        let ink: Vec<u8> = px.chunks(3).map(|p| 255 - p[0].min(p[1])).collect();
        // Grow by 7 px: the largest value within 7 px along rows, then
        // along columns.
        let grow = |v: &[u8], at: &dyn Fn(usize, usize) -> usize, lines: usize, len: usize| {
            let mut out = v.to_vec();
            for line in 0..lines {
                for k in 0..len {
                    out[at(line, k)] = (k.saturating_sub(7)..(k + 8).min(len))
                        .map(|j| v[at(line, j)])
                        .max()
                        .unwrap_or(0);
                }
            }
            out
        };
        let rows = grow(&ink, &|y, x| y * w + x, h, w);
        let ink = grow(&rows, &|x, y| y * w + x, w, h);
        let rgba = image::RgbaImage::from_fn(w as u32, h as u32, |x, y| {
            image::Rgba([0, 0, 0, ink[y as usize * w + x as usize]])
        });
        let rgba = image::imageops::resize(&rgba, 140, 72, image::imageops::FilterType::Triangle);
        let small = Image::new(140, 72, ColorLayout::Rgba, Pixels::U8(rgba.into_raw())).unwrap();
        let d = detect(&small, &car, &Options::default(), &Host::detached());
        assert_eq!(d.wheels.len(), 2, "{:?}", d.warnings);
        let (l, x0, y0) = DRAWN;
        let s = 140.0 / 1400.0;
        // The tyre as drawn, thickened by the 7 px of ink growth.
        let r = (0.115 * l as f64 + 7.0) * s;
        for (w, cx) in d.wheels.iter().zip([x0, x0 + l]) {
            assert!((w.cx - cx as f64 * s).abs() < 0.02 * 140.0, "{w:?}");
            assert!((w.cy - y0 as f64 * s).abs() < 0.02 * 140.0, "{w:?}");
            // The target is 10 %; at 8.75 px of radius this picture's
            // tyres come out about 17 % large (the edge blur that keeps a
            // small picture's lines, `tuning::UPSCALE_BLUR`, widens them).
            assert!((w.r / r - 1.0).abs() < 0.25, "{w:?} against {r}");
        }
        assert!(!d.curves.is_empty(), "{:?}", d.warnings);
    }

    #[test]
    fn an_alpha_only_silhouette_is_read_like_the_drawing() {
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let img = drawing_of(&car);
        let Pixels::U8(px) = img.pixels() else {
            unreachable!()
        };
        // Every pixel black; only alpha (the ink) says where the car is.
        let rgba: Vec<u8> = px
            .chunks(3)
            .flat_map(|p| [0, 0, 0, 255 - p[0].min(p[1]).min(p[2])])
            .collect();
        let alpha = Image::new(
            img.width(),
            img.height(),
            ColorLayout::Rgba,
            Pixels::U8(rgba),
        )
        .unwrap();
        let opts = Options::default();
        let base = detect(&img, &car, &opts, &Host::detached());
        let d = detect(&alpha, &car, &opts, &Host::detached());
        assert_eq!(d.wheels.len(), 2, "{:?}", d.warnings);
        let (wheels, roof) = apart(&base, &d);
        assert!(wheels < 0.005 * 1400.0, "wheels {wheels:.1} px apart");
        assert!(
            roof < 0.015 * 1.6 * DRAWN.0 as f64,
            "roof {roof:.1} px apart"
        );
    }

    /// A box body, the same seen from either side, on axles at these
    /// positions (wheelbase units, front wheel 0, rear 1), as drawn at
    /// [`DRAWN`].
    fn box_on_axles(axles: &[f32]) -> Image {
        use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};
        let (l, x0, y0) = DRAWN;
        let mut pix = Pixmap::new(1400, 720).unwrap();
        pix.fill(Color::WHITE);
        let mut ink = Paint::default();
        ink.set_color_rgba8(20, 20, 20, 255);
        ink.anti_alias = true;
        let body = Rect::from_ltrb(x0 - 0.25 * l, y0 - 0.55 * l, x0 + 1.25 * l, y0 - 0.02 * l);
        let stroke = Stroke {
            width: 3.0,
            ..Stroke::default()
        };
        let path = PathBuilder::from_rect(body.unwrap());
        pix.stroke_path(&path, &ink, &stroke, Transform::identity(), None);
        with_wheels(pix, axles, 0.11)
    }

    #[test]
    fn a_lorry_faces_the_end_whose_axle_stands_alone() {
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        // The same box both times: only the axles tell the front.
        for (axles, front) in [([0.0, 0.72, 1.0], "left"), ([0.0, 0.28, 1.0], "right")] {
            let d = detect(
                &box_on_axles(&axles),
                &car,
                &Options::default(),
                &Host::detached(),
            );
            assert_eq!(d.middle_wheels.len(), 1, "{axles:?}: {:?}", d.warnings);
            assert_eq!(d.front_is, Some(front), "{axles:?}");
        }
    }

    #[test]
    fn a_rocker_is_traced_between_its_arches_not_on_the_shadow_below() {
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let (l, x0, y0) = DRAWN;
        let mut img = drawing_of(&car);
        let w = img.width() as usize;
        // A shadow's edge under the body, darker and longer than the
        // rocker (drawn faint), 0.06 wheelbases below it, within the
        // tyres' reach.
        let shadow = y0 + 0.08 * l;
        let Pixels::U8(px) = img.pixels_mut() else {
            panic!("8-bit drawing")
        };
        let drawn_at = y0 + 0.02 * l;
        for y in (drawn_at as usize - 4)..=(drawn_at as usize + 4) {
            for x in ((x0 + 0.2 * l) as usize)..((x0 + 0.8 * l) as usize) {
                let p = &mut px[(y * w + x) * 3..(y * w + x) * 3 + 3];
                if p[0] < 128 {
                    p.copy_from_slice(&[170, 170, 170]);
                }
            }
        }
        for y in (shadow as usize - 1)..=(shadow as usize + 1) {
            for x in ((x0 + 0.12 * l) as usize)..((x0 + 0.88 * l) as usize) {
                px[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&[20, 20, 20]);
            }
        }
        let d = detect(&img, &car, &Options::default(), &Host::detached());
        let rocker = d
            .curves
            .iter()
            .find(|c| c.label == "rocker_line")
            .expect("a rocker");
        let n = rocker.source.segment_count() as f64;
        let mean_y = (0..=20)
            .map(|k| rocker.source.eval(n * k as f64 / 20.0).y)
            .sum::<f64>()
            / 21.0;
        let drawn = f64::from(drawn_at);
        assert!(
            (mean_y - drawn).abs() < 8.0,
            "rocker at y {mean_y:.1}, drawn at {drawn}, shadow at {shadow}"
        );
    }

    #[test]
    fn a_three_axle_vehicle_is_anchored_on_its_outer_axles() {
        let car = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let img = drawing_with_axles(&car, |p| p, &[0.72], &[]);
        let d = detect(&img, &car, &Options::default(), &Host::detached());
        let (l, x0, _) = DRAWN;
        assert_eq!(d.wheels.len(), 2, "{:?}", d.warnings);
        let xs: Vec<f64> = d.wheels.iter().map(|w| w.cx).collect();
        assert!(
            (xs[0] - x0 as f64).abs() < 10.0 && (xs[1] - (x0 + l) as f64).abs() < 10.0,
            "{xs:?}"
        );
        assert_eq!(d.middle_wheels.len(), 1, "{:?}", d.middle_wheels);
        assert!((d.middle_wheels[0].cx - (x0 + 0.72 * l) as f64).abs() < 10.0);
    }
}
