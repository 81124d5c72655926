//! The detection pipeline, stage by stage (paper §2.1); each stage is its
//! own module and this one only strings them together.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use rayon::prelude::*;

use restyle_sdk::template::{Anchor, Orientation, Template};
use restyle_sdk::{Curve, Host, Image};

use crate::chains::{self, Chain};
use crate::debug::Debug;
use crate::edges::{self, EdgeParams, Edges};
use crate::fit::{dist, fit_chain};
use crate::hough::{self, Circle};
use crate::quadric::{self, Piece};
use crate::raster;
use crate::register::{self, CpdParams, Deformation};
use crate::select::{self, DistanceMap, EdgePoint, PointIndex};

/// ε of the log-brightness edges used first on a dark picture.
pub const LOG_EPSILON: f32 = 0.1;

/// Mean brightness (0..1) below which a picture counts as dark.
pub const DARK: f32 = 0.3;

/// On log-brightness edges, merged pieces shorter than this fraction of
/// the anchor's length (the wheelbase) are left out of registration and
/// selection. Those edges amplify texture — foliage, grass — into short
/// pieces everywhere, which pulled the template into the trees of the
/// orchard photo; body lines run for a good part of the wheelbase.
/// Chosen on that one photo, and the line means over the evaluation set
/// swing with it (docs/benchmarks.md: with linking, 0.06–0.20 gave roof
/// means of 1.05–1.76 % of length); plain edges keep every piece, since a
/// sketch's strokes are short.
pub const TEXTURE_PIECE: f64 = 0.1;

/// Pieces of different chains whose ends are at most this far apart (px at
/// the working width) may be linked into one ([`quadric::link`]).
pub const LINK_GAP: f64 = 6.0;
/// … if they continue each other's direction within this angle (radians,
/// about 30°). On the evaluation set (docs/benchmarks.md) gaps of 4–10 px
/// and angles of 0.5–0.7 rad gave about the same lines; 0.3 rad linked too
/// little to mend the orchard photo's roof.
pub const LINK_TURN: f64 = 0.5;

fn mean_brightness(rgb: &raster::Rgbf) -> f32 {
    let n = (rgb.width() as usize * rgb.height() as usize).max(1) as f32;
    rgb.pixels()
        .map(|p| 0.299 * p.0[0] + 0.587 * p.0[1] + 0.114 * p.0[2])
        .sum::<f32>()
        / n
}

/// A template curve with less of its length on image edges than this is
/// reported as not found instead of returned.
pub const MIN_CURVE_COVERAGE: f64 = 0.2;

/// How far (× the curve's chord) a found curve's end may move onto the key
/// point it shares with other found curves ([`snap_joints`]), so ends
/// fitted a few per cent of a line apart meet while a curve that ends
/// somewhere else (a rocker stopping short of its arch) is not dragged.
/// Chosen over the six car images of ../shared/data (`detect-eval`, a
/// temporary switch): at 0 / 0.05 / 0.1 / 0.2, 6 / 22 / 29 / 35 pairs of
/// curve ends meet, roof mean 1.19 / 1.14 / 1.28 / 1.32 % of length,
/// rocker 1.00 / 1.04 / 1.04 / 1.04 %, belt 0.89 % throughout; key points
/// unchanged (they are the ends' mean already).
pub const JOINT_SNAP: f64 = 0.05;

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
            min_confidence: 0.35,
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
    /// Wheels, front first (wheel-anchored templates).
    pub wheels: Vec<Circle>,
    /// Overall confidence (0..1).
    pub confidence: f64,
    /// Which side the product's front is on, for wheel anchors.
    pub front_is: Option<&'static str>,
    /// Milliseconds per stage.
    pub timings: Vec<(&'static str, f64)>,
    /// Things a user should know.
    pub warnings: Vec<String>,
    /// Id of the template that was used.
    pub template: String,
    /// Every template tried with its confidence, best first.
    pub ranking: Vec<(String, f64)>,
    /// How far the chosen template's confidence is ahead of the next
    /// one's (None with one template).
    pub margin: Option<f64>,
    /// The host asked to stop: the rest is incomplete.
    pub cancelled: bool,
}

impl Detection {
    fn stopped() -> Self {
        Self {
            cancelled: true,
            ..Self::default()
        }
    }
}

/// Maps the template frame into working pixels: an affine map, after the
/// part of the template above `pivot` (frame y grows downwards, so above
/// is `y < pivot`) has been stretched in height by `height` and leaned by
/// `lean` ([`stretch`]).
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    origin: [f64; 2],
    u: [f64; 2],
    v: [f64; 2],
    pivot: f64,
    height: f64,
    lean: f64,
}

impl Frame {
    /// The affine frame with origin and axes, nothing stretched.
    fn affine(origin: [f64; 2], u: [f64; 2], v: [f64; 2]) -> Self {
        Self {
            origin,
            u,
            v,
            pivot: 0.0,
            height: 1.0,
            lean: 0.0,
        }
    }

    /// Frame point after the stretch, still in frame units.
    fn lifted(&self, p: [f64; 2]) -> [f64; 2] {
        let up = p[1] - self.pivot;
        if up < 0.0 {
            [p[0] + self.lean * up, self.pivot + self.height * up]
        } else {
            p
        }
    }

    /// Frame point → working pixels.
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let [x, y] = self.lifted(p);
        [
            self.origin[0] + x * self.u[0] + y * self.v[0],
            self.origin[1] + x * self.u[1] + y * self.v[1],
        ]
    }

    /// A direction `d` at frame point `p` → working pixels (not unit).
    fn direction(&self, p: [f64; 2], d: [f64; 2]) -> [f64; 2] {
        let [dx, dy] = if p[1] < self.pivot {
            [d[0] + self.lean * d[1], self.height * d[1]]
        } else {
            d
        };
        [
            dx * self.u[0] + dy * self.v[0],
            dx * self.u[1] + dy * self.v[1],
        ]
    }

    fn scale(&self) -> f64 {
        (self.u[0].hypot(self.u[1]) * self.v[0].hypot(self.v[1])).sqrt()
    }

    fn axis(&self, o: Orientation) -> Option<[f64; 2]> {
        let unit = |a: [f64; 2]| {
            let n = a[0].hypot(a[1]).max(1e-12);
            [a[0] / n, a[1] / n]
        };
        match o {
            Orientation::Any => None,
            Orientation::Horizontal => Some(unit(self.u)),
            Orientation::Vertical => Some(unit(self.v)),
        }
    }
}

/// One placement of the template and what it found.
struct Fit {
    frame: Frame,
    deformation: Deformation,
    traced: Vec<(usize, select::Traced)>,
    score: f64,
    front_is: &'static str,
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
    let dark =
        opts.edges.log_epsilon.is_none() && templates.iter().all(wheeled) && brightness < DARK;
    if !dark {
        return detect_pass(work, templates, opts, host, clock);
    }
    let mut log = opts.clone();
    log.edges.log_epsilon = Some(LOG_EPSILON);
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
    let edges = edges::detect(&work.rgb, &opts.edges);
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
        hough::circles(&edges, 0.02 * w, 0.15 * w, 40)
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
    let mut out = if templates.len() == 1 {
        let anchor = anchors.into_iter().next().flatten();
        let mut d = finish(&shared, &templates[0], anchor, opts, host, &dbg);
        let mut timings = std::mem::take(&mut clock.timings);
        timings.append(&mut d.timings);
        clock.timings = timings;
        d.ranking = vec![(templates[0].id.clone(), d.confidence)];
        d
    } else {
        // Each template on its own core; the debug images are drawn for the
        // winner alone, by running its (deterministic) part once more.
        let quiet = Options {
            debug: None,
            ..opts.clone()
        };
        let found: Vec<Detection> = templates
            .par_iter()
            .zip(anchors.into_par_iter())
            .map(|(t, a)| finish(&shared, t, a, &quiet, host, &Debug::new(None)))
            .collect();
        let mut ranking: Vec<(usize, f64)> = found
            .iter()
            .enumerate()
            .map(|(k, d)| (k, d.confidence))
            .collect();
        // Best first; ties keep the order the templates were given in.
        ranking.sort_by(|a, b| b.1.total_cmp(&a.1));
        let win = ranking[0].0;
        if host.is_cancelled() {
            return Detection::stopped();
        }
        let mut d = if opts.debug.is_some() {
            finish(
                &shared,
                &templates[win],
                anchor_of(&shared, &templates[win]),
                opts,
                host,
                &dbg,
            )
        } else {
            found.into_iter().nth(win).expect("one result per template")
        };
        clock.lap("templates: register + select + fit");
        d.ranking = ranking
            .iter()
            .map(|&(k, c)| (templates[k].id.clone(), c))
            .collect();
        d.margin = ranking.get(1).map(|&(_, c)| ranking[0].1 - c);
        d
    };
    out.timings = clock.timings;
    out.warnings.extend(dbg.errors());
    out
}

/// Where a template anchors on this picture: its wheel pair among the
/// shared circle candidates, or the object's silhouette box.
fn anchor_of(shared: &Shared<'_>, template: &Template) -> Option<AnchorFound> {
    let (w, h) = (
        shared.work.rgb.width() as f64,
        shared.work.rgb.height() as f64,
    );
    match &template.anchor {
        Anchor::Wheels { radius_range, .. } => {
            hough::wheel_pair(&shared.cands, (w, h), *radius_range).map(|p| {
                let (left, right) = tyres_of(&shared.edges, p.left, p.right);
                AnchorFound::Wheels(hough::WheelPair { left, right, ..p })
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
) -> Detection {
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
        return out;
    };
    let mut pieces = shared.pieces.clone();
    // Edges inside the wheels are rims and spokes, not body lines.
    if let AnchorFound::Wheels(p) = &anchor {
        for c in [p.left, p.right] {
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
    for piece in &merged {
        for (&pos, tangent) in piece.points.iter().zip(piece.tangents()) {
            points.push(EdgePoint { pos, tangent });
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
    // Which way the product faces. Coverage alone hardly tells a car from
    // its mirror image; the template's highest key point does: a car's
    // roof top lies behind the middle of the wheelbase (frame x 0.63 in
    // the car template), so the placement that puts the image's highest
    // edges on the same side of the middle wins. Coverage decides only
    // when the highest edges sit at the middle.
    let top_cue = top_edges(&index, &anchor);
    let template_top = template
        .keypoints
        .values()
        .min_by(|a, b| a[1].total_cmp(&b[1]))
        .map(|p| p[0]);
    // The two placements are independent: one per core.
    let fits: Vec<(Fit, Option<f64>)> = frames
        .into_par_iter()
        .map(|(frame, side)| {
            let fit = place(template, frame, side, &anchor, &index, &sparse, &distances);
            let fx = top_cue.map(|x| {
                let u2 = frame.u[0] * frame.u[0] + frame.u[1] * frame.u[1];
                ((x[0] - frame.origin[0]) * frame.u[0] + (x[1] - frame.origin[1]) * frame.u[1]) / u2
            });
            (fit, fx)
        })
        .collect();
    clock.lap("register + select");
    let facing = |fx: Option<f64>| match (fx, template_top) {
        (Some(fx), Some(t)) if (fx - 0.5).abs() > 0.02 && (t - 0.5).abs() > 0.02 => {
            Some((fx > 0.5) == (t > 0.5))
        }
        _ => None,
    };
    let best = fits
        .into_iter()
        .max_by(|a, b| {
            let (fa, fb) = (facing(a.1), facing(b.1));
            match (fa, fb) {
                (Some(x), Some(y)) if x != y => x.cmp(&y),
                _ => a.0.score.total_cmp(&b.0.score),
            }
        })
        .map(|(f, _)| f)
        .expect("at least one placement");
    dbg.registration(&work.rgb, &index, template, &best.frame, &best.deformation);

    host.progress(0.9, "fitting Béziers");
    let s = work.scale;
    let to_input = |p: [f64; 2]| [p[0] * s, p[1] * s];
    let mut ends: BTreeMap<&str, Vec<[f64; 2]>> = BTreeMap::new();
    let mut total_len = 0.0;
    let mut covered_len = 0.0;
    let mut missing: Vec<&str> = Vec::new();
    for (ci, tr) in &best.traced {
        let tc = &template.curves[*ci];
        let pts: Vec<[f64; 2]> = tr.points.iter().map(|&p| to_input(p)).collect();
        let chain = fit_chain(&pts, 1.5 * s, 4);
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
    out.confidence = (anchor_score * coverage).sqrt();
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
    let wheel_centres: Vec<(&str, [f64; 2])> = match (&anchor, &template.anchor) {
        (AnchorFound::Wheels(p), Anchor::Wheels { front, rear, .. }) => {
            let (f, r) = if best.front_is == "left" {
                (p.left, p.right)
            } else {
                (p.right, p.left)
            };
            vec![
                (front.as_str(), [f.cx, f.cy]),
                (rear.as_str(), [r.cx, r.cy]),
            ]
        }
        _ => Vec::new(),
    };
    let outlines: Vec<Vec<[f64; 2]>> = template.curves.iter().map(outline).collect();
    for (name, p) in &template.keypoints {
        let extreme = outlines.iter().enumerate().find_map(|(ci, c)| {
            let d = extreme_direction(c, *p)?;
            let t = found_curve(ci)?;
            let (u, v) = (best.frame.u, best.frame.v);
            let di = [d[0] * u[0] + d[1] * v[0], d[0] * u[1] + d[1] * v[1]];
            t.points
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
        let kp = match (ends.get(name.as_str()), centre, extreme) {
            (_, Some(c), _) => to_input(c),
            (Some(v), _, _) => [
                v.iter().map(|p| p[0]).sum::<f64>() / v.len() as f64,
                v.iter().map(|p| p[1]).sum::<f64>() / v.len() as f64,
            ],
            (None, None, Some(e)) => to_input(e),
            (None, None, None) => {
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
    if let AnchorFound::Wheels(p) = &anchor {
        let (f, r) = if best.front_is == "left" {
            (p.left, p.right)
        } else {
            (p.right, p.left)
        };
        out.wheels = [f, r]
            .iter()
            .map(|c| Circle {
                cx: c.cx * s,
                cy: c.cy * s,
                r: c.r * s,
                score: c.score,
            })
            .collect();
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

/// Curves of the template that meet at a key point are fitted one by one,
/// so their ends land a few pixels apart. Where two or more found curves
/// end at a key point, each end within [`JOINT_SNAP`] × its curve's chord
/// of that key point (the mean of those ends) moves onto it, its handle
/// along, so the tangent is kept and the lines meet: editors keep lines
/// that meet, met (`restyle_sdk::joints`).
fn snap_joints(out: &mut Detection, template: &Template, ends: &BTreeMap<&str, Vec<[f64; 2]>>) {
    for curve in &mut out.curves {
        let Some(tc) = template.curves.iter().find(|t| t.label == curve.label) else {
            continue;
        };
        let chord = curve.source.start().distance(curve.source.end());
        let n = curve.source.points().len();
        for (name, pi, hi) in [(&tc.from, 0, 1), (&tc.to, n - 1, n - 2)] {
            if ends.get(name.as_str()).is_none_or(|v| v.len() < 2) {
                continue;
            }
            let Some(kp) = out.keypoints.get(name) else {
                continue;
            };
            let kp = restyle_sdk::Point::new(kp[0], kp[1]);
            let pts = curve.source.points_mut();
            let d = kp - pts[pi];
            if d.norm() <= JOINT_SNAP * chord {
                pts[pi] = kp;
                pts[hi] = pts[hi] + d;
            }
        }
    }
}

/// The frame's length axis (±u) when key point `p` is the extreme of
/// template curve `c` along it, at a bulge rather than an end: a bumper tip
/// is the frontmost point of the front profile. Snapping to the nearest
/// found point corrects a registered key point across its curve but not
/// along it; at such a tip the error is along. (Extremes across the length
/// — a roof top, an arch top — were tried too and measured worse than
/// snapping: flat roofs and wiggly traced arches move their extreme.)
/// `pts` is the curve's [`outline`].
fn extreme_direction(pts: &[[f64; 2]], p: [f64; 2]) -> Option<[f64; 2]> {
    let (first, last) = (*pts.first()?, *pts.last()?);
    if pts
        .iter()
        .map(|&q| dist(q, p))
        .fold(f64::INFINITY, f64::min)
        > 0.01
    {
        return None;
    }
    [[1.0, 0.0], [-1.0, 0.0]].into_iter().find(|d: &[f64; 2]| {
        let along = |q: [f64; 2]| q[0] * d[0] + q[1] * d[1];
        let top = pts
            .iter()
            .map(|&q| along(q))
            .fold(f64::NEG_INFINITY, f64::max);
        // At the extreme, and the extreme a bulge, not an end.
        along(p) >= top - 0.005 && along(first) < top - 0.01 && along(last) < top - 0.01
    })
}

/// A template curve as points 0.002 (of the wheelbase) apart, template
/// frame.
fn outline(c: &restyle_sdk::template::TemplateCurve) -> Vec<[f64; 2]> {
    c.chain()
        .sample_by_arc_step(0.002)
        .iter()
        .map(|s| [s.point.x, s.point.y])
        .collect()
}

enum AnchorFound {
    Wheels(hough::WheelPair),
    /// x0, y0, x1, y1.
    Box([f64; 4]),
}

impl AnchorFound {
    /// The product's yardstick: the wheelbase, or the box's width.
    fn length(&self) -> f64 {
        match self {
            Self::Wheels(p) => (p.right.cx - p.left.cx).hypot(p.right.cy - p.left.cy),
            Self::Box(b) => b[2] - b[0],
        }
    }
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// Both wheels grown to their tyres ([`tyre_radii`]). A car's two tyres
/// are one size (perspective changes that by a few per cent), so the pair
/// is the largest candidate of each within [`TYRE_RATIO`] of the other;
/// where no such pair exists, each wheel's own largest.
fn tyres_of(edges: &Edges, a: Circle, b: Circle) -> (Circle, Circle) {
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

/// Largest over smallest tyre radius of one car: a side view shows both at
/// one size, a view 15° off (the orchard photo) about 10 % apart.
const TYRE_RATIO: f64 = 1.1;

/// A rim and its tyre are concentric circles, and the arch above them
/// another; the template means the tyre. The tyre's lower half is always
/// seen against the ground or background, the arch never has one: the
/// candidates are the radii around the centre whose lower-half edge
/// support is a peak over ±3 px and at least a third of the best there,
/// largest first (the Hough radius where none is).
fn tyre_radii(edges: &Edges, c: Circle) -> Vec<usize> {
    let r_max = 2.1 * c.r;
    let bins = r_max.ceil() as usize + 2;
    let mut count = vec![0.0f64; bins];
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
            if d < 0.8 * c.r || d >= r_max || dy < 0.3 * d {
                continue;
            }
            let [cs, sn] = edges.direction[i].map(f64::from);
            if ((dx * cs + dy * sn) / d).abs() > 0.8 {
                count[d as usize] += 1.0;
            }
        }
    }
    // Lower sector: |angle from straight down| < acos(0.3) ≈ 72.5°.
    let arc = 2.0 * 0.3f64.acos();
    let support = |rho: usize| -> f64 {
        // ±2 px: drawn tyres are often slightly elliptical.
        let s: f64 = count[rho.saturating_sub(2)..(rho + 3).min(bins)]
            .iter()
            .sum();
        s / (arc * rho.max(1) as f64)
    };
    let lo = (0.95 * c.r) as usize;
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
        })
        .collect();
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

/// Keep the pieces at least `min_length` long.
fn drop_short(pieces: &mut Vec<Piece>, min_length: f64) {
    pieces.retain(|p| p.length() >= min_length);
}

/// Mean position of the highest edge points above and around the wheels
/// (wheel anchors only).
fn top_edges(index: &PointIndex, anchor: &AnchorFound) -> Option<[f64; 2]> {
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

/// Bounding box of what differs from the background (the median colour
/// of the image border), ignoring rows and columns with only specks.
fn silhouette_box(rgb: &raster::Rgbf) -> Option<[f64; 4]> {
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let mut border: Vec<[f32; 3]> = Vec::new();
    for x in 0..w {
        border.push(rgb.get_pixel(x as u32, 0).0);
        border.push(rgb.get_pixel(x as u32, h as u32 - 1).0);
    }
    for y in 0..h {
        border.push(rgb.get_pixel(0, y as u32).0);
        border.push(rgb.get_pixel(w as u32 - 1, y as u32).0);
    }
    let mut bg = [0.0f32; 3];
    for (c, v) in bg.iter_mut().enumerate() {
        let mut ch: Vec<f32> = border.iter().map(|p| p[c]).collect();
        ch.sort_by(f32::total_cmp);
        *v = ch[ch.len() / 2];
    }
    let mut rows = vec![0usize; h];
    let mut cols = vec![0usize; w];
    for (x, y, p) in rgb.enumerate_pixels() {
        let d: f32 = (0..3).map(|c| (p.0[c] - bg[c]).abs()).sum();
        if d > 0.15 {
            rows[y as usize] += 1;
            cols[x as usize] += 1;
        }
    }
    let span = |v: &[usize], other: usize| {
        let min = (other / 100).max(2);
        let first = v.iter().position(|&n| n >= min)?;
        let last = v.iter().rposition(|&n| n >= min)?;
        (last > first + 4).then_some((first as f64, last as f64 + 1.0))
    };
    let (x0, x1) = span(&cols, h)?;
    let (y0, y1) = span(&rows, w)?;
    Some([x0, y0, x1, y1])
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
fn stretch(frame: Frame, pivot: f64, samples: &[[f64; 2]], distances: &DistanceMap) -> Frame {
    let far = (0.05 * frame.scale()) as f32;
    let with = |height: f64, lean: f64| Frame {
        pivot,
        height,
        lean,
        ..frame
    };
    let cost = |f: &Frame| -> f32 {
        samples
            .iter()
            .map(|&p| {
                let d = distances.at(f.apply(p), far);
                d * d
            })
            .sum()
    };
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

/// Height of a wheel arch's top above the wheel centre, in tyre radii:
/// the template below it is not stretched ([`stretch`]).
const ARCH_TOP: f64 = 1.25;

/// Place the template by `frame`, register it, and trace every curve.
fn place(
    template: &Template,
    frame: Frame,
    side: &'static str,
    anchor: &AnchorFound,
    index: &PointIndex,
    sparse: &[EdgePoint],
    distances: &DistanceMap,
) -> Fit {
    let mut frame = frame;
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
    if let (AnchorFound::Wheels(_), Anchor::Wheels { radius, .. }) = (anchor, &template.anchor) {
        // The wheels fix position, size and tilt; products still differ
        // in height and lean above their arches (a sketch's tall cabin, a
        // low sports car). Search those two by chamfer distance before the
        // non-rigid step.
        let pivot = -ARCH_TOP * radius;
        frame = stretch(frame, pivot, &samples, distances);
    }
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
        // Chosen on the evaluation set (docs/benchmarks.md): after the
        // height/lean search the shape is close, so the motion is kept
        // stiff (λ) and local (σ₀); with the tangent weighting below, a
        // line is not pulled onto a strong edge that crosses it.
        beta: 0.3 * scale,
        lambda: 20.0,
        outliers: 0.6,
        sigma0: 0.03 * scale,
        iterations: 30,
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
    let xs: Vec<[f64; 2]> = sparse.iter().map(|e| e.pos).collect();
    let tx: Vec<[f64; 2]> = sparse.iter().map(|e| e.tangent).collect();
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
    let (mut total, mut covered) = (0.0, 0.0);
    for (ci, c) in template.curves.iter().enumerate() {
        let chain = c.chain();
        let poly: Vec<[f64; 2]> = chain
            .sample_by_arc_step(0.004)
            .iter()
            .map(|s| deformation.apply(frame.apply([s.point.x, s.point.y])))
            .collect();
        let band = c.constraints.search * scale;
        let t = select::trace(index, &poly, band, frame.axis(c.constraints.orientation));
        total += t.points.len() as f64;
        covered += t.points.len() as f64 * t.coverage;
        traced.push((ci, t));
    }
    Fit {
        frame,
        deformation,
        traced,
        score: if total > 0.0 { covered / total } else { 0.0 },
        front_is: side,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        let mut px = Vec::with_capacity((w * h * 3) as usize);
        for y in 0..h {
            for x in 0..w {
                let c = if inside(x as f64 + 0.5, y as f64 + 0.5) {
                    [200, 40, 30]
                } else {
                    [255, 255, 255]
                };
                px.extend_from_slice(&c);
            }
        }
        Image::new(w, h, ColorLayout::Rgb, Pixels::U8(px)).unwrap()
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
    fn drawing_of(t: &Template) -> Image {
        drawing_lifted(t, |p| p)
    }

    /// Where [`drawing_lifted`] puts template point `p`, image pixels.
    const DRAWN: (f32, f32, f32) = (700.0, 330.0, 560.0);

    /// The template's curves drawn in ink, its control points moved by
    /// `lift` (template frame), and its wheels as discs with rims.
    fn drawing_lifted(t: &Template, lift: impl Fn([f64; 2]) -> [f64; 2]) -> Image {
        use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};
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
        for c in &t.curves {
            let pts: Vec<(f32, f32)> = c.chain().points().iter().map(|&p| at(p)).collect();
            let mut pb = PathBuilder::new();
            pb.move_to(pts[0].0, pts[0].1);
            for k in (1..pts.len()).step_by(3) {
                let (a, b, e) = (pts[k], pts[k + 1], pts[k + 2]);
                pb.cubic_to(a.0, a.1, b.0, b.1, e.0, e.1);
            }
            let stroke = Stroke {
                width: 3.0,
                ..Stroke::default()
            };
            pix.stroke_path(
                &pb.finish().unwrap(),
                &ink,
                &stroke,
                Transform::identity(),
                None,
            );
        }
        let Anchor::Wheels { radius, .. } = t.anchor else {
            panic!("a wheel-anchored template")
        };
        let mut rim = Paint::default();
        rim.set_color_rgba8(190, 190, 190, 255);
        for cx in [x0, x0 + l] {
            for (r, paint) in [(radius as f32 * l, &ink), (0.6 * radius as f32 * l, &rim)] {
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
        let (l, x0, y0) = DRAWN;
        let drawn: Vec<[f64; 2]> = car
            .curves
            .iter()
            .find(|c| c.label == "roof_line")
            .unwrap()
            .chain()
            .sample_by_arc_step(0.01)
            .iter()
            .map(|s| {
                let [x, y] = tall([s.point.x, s.point.y]);
                [x0 as f64 + x * l as f64, y0 as f64 + y * l as f64]
            })
            .collect();
        let found = roof.source.sample_by_arc_step(5.0);
        let mean = found
            .iter()
            .map(|s| {
                let q = [s.point.x, s.point.y];
                drawn
                    .iter()
                    .map(|&p| dist(p, q))
                    .fold(f64::INFINITY, f64::min)
            })
            .sum::<f64>()
            / found.len() as f64;
        // The drawn roof is 137 px above where the unstretched template
        // puts it; within a few px means found at its height.
        assert!(mean < 6.0, "roof {mean:.1} px from the drawn one");
    }

    #[test]
    fn bumper_tips_are_the_profiles_extremes_along_the_length() {
        let t = Template::from_json(crate::BUILTIN_CAR, "car").unwrap();
        let dir = |k: &str| {
            let p = t.keypoint(k).unwrap();
            t.curves
                .iter()
                .find_map(|c| extreme_direction(&outline(c), [p.x, p.y]))
        };
        assert_eq!(dir("front_tip"), Some([-1.0, 0.0]));
        assert_eq!(dir("rear_tip"), Some([1.0, 0.0]));
        // Curve ends, and extremes across the length, are placed otherwise.
        for k in ["hood_front", "roof_top", "arch_top_front", "belt_front"] {
            assert_eq!(dir(k), None, "{k}");
        }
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
        let mut e = Edges {
            width: w,
            height: h,
            magnitude: vec![0.0; w * h],
            direction: vec![[1.0, 0.0]; w * h],
            edge: vec![false; w * h],
        };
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

    #[test]
    fn tyres_are_grown_as_a_pair_of_one_size() {
        // Left: its tyre at 30 px and a ring at 40 (a mud flap, say);
        // right: its tyre at 31 alone. The left wheel alone would take 40.
        let (l, r) = ([100.0, 60.0], [300.0, 60.0]);
        let edges = rings(&[(l, &[30.0, 40.0]), (r, &[31.0])]);
        let circle = |c: [f64; 2]| Circle {
            cx: c[0],
            cy: c[1],
            r: 20.0,
            score: 1.0,
        };
        let alone = tyre_radii(&edges, circle(l))[0] as f64;
        assert!((alone - 40.0).abs() <= 2.5, "{alone}");
        let (a, b) = tyres_of(&edges, circle(l), circle(r));
        assert!((a.r - 30.0).abs() < 1.5, "{a:?}");
        assert!((b.r - 31.0).abs() < 1.5, "{b:?}");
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
}
