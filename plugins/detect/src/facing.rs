//! Which way the product faces: the votes of the placements of every
//! template of one kind, weighed in order — the axles when there are more
//! than two ([`axle_vote`]), a red lamp at one end ([`lamp_vote`]) or
//! else a headlamp at the other ([`headlamp_vote`]), the
//! shape's fit ([`crate::place::Fit::facing_cost`]), and, on a near-tie of
//! the fit, the roof top's side ([`top_vote`]).

use restyle_sdk::template::Template;

use crate::hough::{Circle, WheelPair};
use crate::place::Fit;
use crate::raster::Rgbf;
use crate::tuning::{
    AXLE_GAP_RATIO, FACING_TIE, HEADLAMP_BRIGHTER, HEADLAMP_DARK, HEADLAMP_GREY, HEADLAMP_MARGIN,
    HEADLAMP_NEAR, HEADLAMP_SET, HEADLAMP_STEP, HEADLAMP_TYRE, LAMP_FLOOR, LAMP_MIN, LAMP_PAINT,
    LAMP_RATIO, LAMP_RED,
};

/// What one template's two placements say about the facing.
#[derive(Clone, Debug, Default)]
pub struct Evidence {
    /// Each placement's facing and what it cost (wheel anchors only).
    pub costs: Vec<(&'static str, f64)>,
    /// The facing told by the axles between the wheel pair ([`axle_vote`]).
    pub axles: Option<&'static str>,
    /// The facing told by a red lamp at one end ([`lamp_vote`]), or else
    /// by a headlamp at the other ([`headlamp_vote`]).
    pub lamps: Option<&'static str>,
    /// The facing told by the highest edges ([`top_vote`]).
    pub top: Option<&'static str>,
}

/// Which way the product faces, from the evidence of every wheeled
/// template of one kind: the side whose placements cost less in sum.
/// Coverage alone hardly tells a car from its mirror image; the rigid fit
/// before the non-rigid step does better, since bending a mirrored
/// template onto the picture is what the chamfer distance measures — and
/// templates of a kind that disagree on the shape (car and pickup) still
/// vote on the facing. None when no template placed both ways.
pub fn facing(evidence: &[Evidence]) -> Option<&'static str> {
    let mut sum = [(0.0, 0usize); 2];
    for &(side, cost) in evidence.iter().flat_map(|e| &e.costs) {
        let k = usize::from(side == "right");
        sum[k].0 += cost;
        sum[k].1 += 1;
    }
    let [(l, nl), (r, nr)] = sum;
    if nl == 0 || nr == 0 {
        return None;
    }
    if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
        let votes: Vec<_> = evidence.iter().map(|e| e.top).collect();
        eprintln!(
            "facing: cost left {l:.5} right {r:.5} (relative margin {:.3}), roof-top votes {votes:?}",
            (l - r).abs() / (0.5 * (l + r))
        );
    }
    // More than two axles: the front one stands alone under the cab,
    // the others are bunched at the rear (a lorry's tandem, a coach's tag
    // axle). That outranks the shape, which no template of a lorry holds.
    let axles: Vec<&'static str> = evidence.iter().filter_map(|e| e.axles).collect();
    if let Some(&first) = axles.first()
        && axles.iter().all(|&v| v == first)
    {
        return Some(first);
    }
    // A red lamp at one end only is the rear's (lighting rules make rear
    // lamps red), a pale one the front's; they outrank the shape, which a
    // car's mirror image nearly matches.
    let lamps: Vec<&'static str> = evidence.iter().filter_map(|e| e.lamps).collect();
    if let Some(&first) = lamps.first()
        && lamps.iter().all(|&v| v == first)
    {
        return Some(first);
    }
    // A near-tie (a symmetric cartoon, a bus) goes to the templates'
    // roof-top cue, which is steadier there than the tie's sign.
    if (l - r).abs() < FACING_TIE * 0.5 * (l + r) {
        let votes = evidence.iter().filter_map(|e| e.top);
        let left = votes.clone().filter(|&v| v == "left").count();
        let right = votes.filter(|&v| v == "right").count();
        if left != right {
            return Some(if left > right { "left" } else { "right" });
        }
    }
    Some(if l <= r { "left" } else { "right" })
}

/// The facing told by the axles between a pair's wheels: the end whose
/// wheel is farther from its neighbour by more than [`AXLE_GAP_RATIO`] is
/// the front. None with two axles or even gaps.
pub fn axle_vote(p: &WheelPair) -> Option<&'static str> {
    let xs: Vec<f64> = p.middle.iter().flatten().map(|c| c.cx).collect();
    let (first, last) = (xs.first()?, xs.last()?);
    let (left, right) = (first - p.left.cx, p.right.cx - last);
    if left > AXLE_GAP_RATIO * right {
        Some("left")
    } else if right > AXLE_GAP_RATIO * left {
        Some("right")
    } else {
        None
    }
}

/// Red pixels (of all, in the box `x0..x1` × `y0..y1`, clipped): red is a
/// red channel at least [`LAMP_FLOOR`] and [`LAMP_RED`] of it above the
/// other two.
fn red_in(rgb: &Rgbf, x: [f64; 2], y: [f64; 2]) -> (usize, usize) {
    let [x0, x1, y0, y1] = clip_box(rgb, x, y);
    let mut red = 0;
    for yy in y0..y1 {
        for xx in x0..x1 {
            let [r, g, b] = rgb.get_pixel(xx, yy).0;
            if r >= LAMP_FLOOR && r - g.max(b) >= LAMP_RED * r {
                red += 1;
            }
        }
    }
    (red, ((x1 - x0) * (y1 - y0)) as usize)
}

/// The facing told by a red lamp: the end of the body beyond one wheel
/// (1.2 radii to 0.6 wheelbases out, 0.05 to 0.4 wheelbases above the
/// axle: where tail lamps sit) with at least [`LAMP_MIN`] wheelbases² of
/// red, [`LAMP_RATIO`] times the other end's, is the rear. None when the
/// body between the wheels at that height is red too (at least
/// [`LAMP_PAINT`] of the redder end's density: red paint, a fire engine),
/// or neither end is red enough (a drawing, a bus without lamps drawn).
pub fn lamp_vote(rgb: &Rgbf, p: &WheelPair) -> Option<&'static str> {
    let wb = (p.right.cx - p.left.cx).hypot(p.right.cy - p.left.cy);
    if wb <= 0.0 {
        return None;
    }
    let band = |c: &Circle| [c.cy - 0.4 * wb, c.cy - 0.05 * wb];
    let (l, la) = red_in(
        rgb,
        [p.left.cx - 0.6 * wb, p.left.cx - 1.2 * p.left.r],
        band(&p.left),
    );
    let (r, ra) = red_in(
        rgb,
        [p.right.cx + 1.2 * p.right.r, p.right.cx + 0.6 * wb],
        band(&p.right),
    );
    let mid_y = Circle {
        cy: 0.5 * (p.left.cy + p.right.cy),
        ..p.left
    };
    let (m, ma) = red_in(
        rgb,
        [p.left.cx + 1.2 * p.left.r, p.right.cx - 1.2 * p.right.r],
        band(&mid_y),
    );
    let density = |n: usize, a: usize| if a == 0 { 0.0 } else { n as f64 / a as f64 };
    let redder = density(l, la).max(density(r, ra));
    if density(m, ma) >= LAMP_PAINT * redder {
        return None;
    }
    // The red end is the rear: the front is the other.
    lit_end(l as f64 / (wb * wb), r as f64 / (wb * wb))
        .map(|end| if end == "left" { "right" } else { "left" })
}

/// The end ("left" or "right") whose lamps, `l` and `r` in wheelbases²,
/// are at least [`LAMP_MIN`] and [`LAMP_RATIO`] times the other end's.
fn lit_end(l: f64, r: f64) -> Option<&'static str> {
    if l.max(r) < LAMP_MIN {
        None
    } else if l >= LAMP_RATIO * r {
        Some("left")
    } else if r >= LAMP_RATIO * l {
        Some("right")
    } else {
        None
    }
}

/// The facing told by a headlamp: pale patches (every channel at least
/// [`HEADLAMP_GREY`] of the brightest, and [`HEADLAMP_BRIGHTER`] times as
/// bright as the body's paint between the wheels) set in the paint at one
/// end — from the wheel's centre out to 0.6 wheelbases, at
/// [`lamp_vote`]'s heights, the wheel masked out — with at least
/// [`LAMP_MIN`] wheelbases² of them and [`LAMP_RATIO`] times the other
/// end's, mark the front (headlamps are clear or white by the same
/// lighting rules that make rear lamps red). A patch that touches its
/// box's edge is not a lamp but the background beyond the body, the sky
/// above it or a highlight running along it; one whose surroundings are
/// not the paint's colour is sky between leaves. None on pale paint (no
/// patch is brighter than it), on a drawing, or when both ends show
/// patches.
pub fn headlamp_vote(rgb: &Rgbf, p: &WheelPair) -> Option<&'static str> {
    let wb = (p.right.cx - p.left.cx).hypot(p.right.cy - p.left.cy);
    if wb <= 0.0 {
        return None;
    }
    let band = |c: &Circle| [c.cy - 0.4 * wb, c.cy - 0.05 * wb];
    let mid_y = Circle {
        cy: 0.5 * (p.left.cy + p.right.cy),
        ..p.left
    };
    let paint = median_colour(
        rgb,
        [p.left.cx + 1.2 * p.left.r, p.right.cx - 1.2 * p.right.r],
        band(&mid_y),
    )?;
    let margin = (HEADLAMP_MARGIN * wb).max(2.0) as usize;
    let l = pale_enclosed(
        rgb,
        [p.left.cx - 0.6 * wb, p.left.cx],
        band(&p.left),
        &p.left,
        paint,
        margin,
    );
    let r = pale_enclosed(
        rgb,
        [p.right.cx, p.right.cx + 0.6 * wb],
        band(&p.right),
        &p.right,
        paint,
        margin,
    );
    let (l, r) = (l as f64 / (wb * wb), r as f64 / (wb * wb));
    if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
        eprintln!("headlamp: paint {paint:?} left {l:.5} right {r:.5} wb {wb:.1}");
    }
    lit_end(l, r)
}

fn luma(p: [f32; 3]) -> f32 {
    0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]
}

/// A box clipped to the picture: x0, x1, y0, y1 in pixels.
fn clip_box(rgb: &Rgbf, x: [f64; 2], y: [f64; 2]) -> [u32; 4] {
    let (w, h) = (rgb.width() as f64, rgb.height() as f64);
    let clip = |v: f64, m: f64| v.clamp(0.0, m) as u32;
    [
        clip(x[0].min(x[1]), w),
        clip(x[0].max(x[1]), w),
        clip(y[0].min(y[1]), h),
        clip(y[0].max(y[1]), h),
    ]
}

/// The median colour in a box, channel by channel; None when the box is
/// empty.
fn median_colour(rgb: &Rgbf, x: [f64; 2], y: [f64; 2]) -> Option<[f32; 3]> {
    let [x0, x1, y0, y1] = clip_box(rgb, x, y);
    let px: Vec<[f32; 3]> = (y0..y1)
        .flat_map(|yy| (x0..x1).map(move |xx| (xx, yy)))
        .map(|(xx, yy)| rgb.get_pixel(xx, yy).0)
        .collect();
    if px.is_empty() {
        return None;
    }
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let mut v: Vec<f32> = px.iter().map(|p| p[c]).collect();
        let mid = v.len() / 2;
        *o = *v.select_nth_unstable_by(mid, f32::total_cmp).1;
    }
    Some(out)
}

/// Pixels of pale patches set in the paint in a box (see
/// [`headlamp_vote`]): 4-connected patches that do not touch the box's
/// edge and whose rim is mostly the paint's colour.
fn pale_enclosed(
    rgb: &Rgbf,
    x: [f64; 2],
    y: [f64; 2],
    wheel: &Circle,
    paint: [f32; 3],
    margin: usize,
) -> usize {
    let [x0, x1, y0, y1] = clip_box(rgb, x, y);
    let (bw, bh) = ((x1 - x0) as usize, (y1 - y0) as usize);
    if bw < 3 || bh < 3 {
        return 0;
    }
    let paint_luma = luma(paint);
    let colour = |k: usize| rgb.get_pixel(x0 + (k % bw) as u32, y0 + (k / bw) as u32).0;
    // The wheel (its light rim) is masked out; a patch may touch the
    // mask, but not the box's edge.
    let tyre = HEADLAMP_TYRE * wheel.r;
    let in_wheel = |k: usize| {
        let px = f64::from(x0) + (k % bw) as f64 + 0.5;
        let py = f64::from(y0) + (k / bw) as f64 + 0.5;
        (px - wheel.cx).hypot(py - wheel.cy) < tyre
    };
    let pale: Vec<bool> = (0..bw * bh)
        .map(|k| {
            if in_wheel(k) {
                return false;
            }
            let c = colour(k);
            let (lo, hi) = (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]));
            let l = luma(c);
            hi > 0.0
                && lo >= HEADLAMP_GREY * hi
                && l >= HEADLAMP_BRIGHTER * paint_luma
                && l >= paint_luma + HEADLAMP_STEP
        })
        .collect();
    // Dark paint is near every shadow by an absolute measure: the
    // tolerance shrinks with the paint's brightness below mid-grey.
    let near = HEADLAMP_NEAR * (paint_luma / 0.5).clamp(HEADLAMP_DARK, 1.0);
    let near_paint = |k: usize| {
        let c = colour(k);
        (0..3).map(|i| (c[i] - paint[i]).abs()).sum::<f32>() <= near
    };
    let mut seen = vec![false; bw * bh];
    let mut total = 0;
    let mut stack = Vec::new();
    for start in 0..bw * bh {
        if !pale[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let (mut n, mut touches) = (0, false);
        let mut bb = [usize::MAX, usize::MAX, 0, 0];
        while let Some(k) = stack.pop() {
            n += 1;
            let (i, j) = (k % bw, k / bw);
            touches |= i == 0 || j == 0 || i == bw - 1 || j == bh - 1;
            bb = [bb[0].min(i), bb[1].min(j), bb[2].max(i), bb[3].max(j)];
            let mut visit = |q: usize| {
                if pale[q] && !seen[q] {
                    seen[q] = true;
                    stack.push(q);
                }
            };
            if i > 0 {
                visit(k - 1);
            }
            if i + 1 < bw {
                visit(k + 1);
            }
            if j > 0 {
                visit(k - bw);
            }
            if j + 1 < bh {
                visit(k + bw);
            }
        }
        // The ring around the patch's box, a margin out (past the
        // antialiased edge), outside the box and the wheel.
        let m = margin;
        let (ri0, rj0) = (bb[0].saturating_sub(m), bb[1].saturating_sub(m));
        let (ri1, rj1) = ((bb[2] + m).min(bw - 1), (bb[3] + m).min(bh - 1));
        let (mut ring, mut near) = (0usize, 0usize);
        for j in rj0..=rj1 {
            for i in ri0..=ri1 {
                let inner = i + m / 2 >= bb[0]
                    && i <= bb[2] + m / 2
                    && j + m / 2 >= bb[1]
                    && j <= bb[3] + m / 2;
                let q = j * bw + i;
                if inner || in_wheel(q) {
                    continue;
                }
                ring += 1;
                near += usize::from(near_paint(q));
            }
        }
        let set_in_paint = near as f64 >= f64::from(HEADLAMP_SET) * ring.max(1) as f64;
        if !touches && set_in_paint {
            total += n;
        }
    }
    total
}

/// The facing the template's highest key point calls for: a car's roof
/// top lies behind the middle of the wheelbase (frame x 0.63 in the car
/// template), so the placement that puts the picture's highest edges
/// (`top`) on the same side of the middle is the one. None when either
/// sits within 0.02 of the middle. Only near-ties of the fit use it
/// ([`facing`]).
pub(crate) fn top_vote(
    template: &Template,
    fits: &[Fit],
    top: Option<[f64; 2]>,
) -> Option<&'static str> {
    let template_top = template
        .keypoints
        .values()
        .min_by(|a, b| a[1].total_cmp(&b[1]))
        .map(|p| p[0])?;
    let top = top?;
    let agrees = |f: &Fit| {
        let u = f.frame.u;
        let o = f.frame.origin;
        let fx = ((top[0] - o[0]) * u[0] + (top[1] - o[1]) * u[1]) / (u[0] * u[0] + u[1] * u[1]);
        ((fx - 0.5).abs() > 0.02 && (template_top - 0.5).abs() > 0.02)
            .then_some((fx > 0.5) == (template_top > 0.5))
    };
    match fits {
        [a, b] => match (agrees(a)?, agrees(b)?) {
            (true, false) => Some(a.front_is),
            (false, true) => Some(b.front_is),
            _ => None,
        },
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hough::Circle;

    fn at(cx: f64) -> Circle {
        Circle {
            cx,
            cy: 0.0,
            r: 1.0,
            score: 1.0,
        }
    }

    fn pair(middle: [Option<Circle>; 2]) -> WheelPair {
        WheelPair {
            left: at(0.0),
            right: at(10.0),
            score: 1.0,
            middle,
        }
    }

    #[test]
    fn the_axle_standing_alone_is_the_front_and_even_gaps_tell_nothing() {
        assert_eq!(axle_vote(&pair([Some(at(4.8)), None])), None);
        assert_eq!(axle_vote(&pair([None, None])), None);
        assert_eq!(axle_vote(&pair([Some(at(7.0)), None])), Some("left"));
        assert_eq!(axle_vote(&pair([Some(at(3.0)), None])), Some("right"));
        // A tandem at the rear with a steering axle alone in front.
        assert_eq!(
            axle_vote(&pair([Some(at(7.0)), Some(at(8.5))])),
            Some("left")
        );
    }

    /// A grey body on two wheels (wheelbase 400 px), `paint` between
    /// them, `lamp` in a 40 × 30 px box at the right end.
    fn body(paint: [f32; 3], lamp: [f32; 3]) -> Rgbf {
        Rgbf::from_fn(1000, 400, |x, y| {
            let lamp_box = (900..940).contains(&x) && (200..230).contains(&y);
            if lamp_box {
                image::Rgb(lamp)
            } else if (100..950).contains(&x) && (150..300).contains(&y) {
                image::Rgb(paint)
            } else {
                image::Rgb([0.9; 3])
            }
        })
    }

    fn wheels_under_body() -> WheelPair {
        let w = |cx| Circle {
            cx,
            cy: 300.0,
            r: 40.0,
            score: 1.0,
        };
        WheelPair {
            left: w(300.0),
            right: w(700.0),
            score: 1.0,
            middle: [None, None],
        }
    }

    #[test]
    fn a_red_lamp_at_one_end_is_the_rear() {
        let (grey, red) = ([0.5; 3], [0.7, 0.08, 0.08]);
        let p = wheels_under_body();
        assert_eq!(lamp_vote(&body(grey, red), &p), Some("left"));
        // Lamp-less, or a lamp in red paint (a fire engine): no vote.
        assert_eq!(lamp_vote(&body(grey, grey), &p), None);
        assert_eq!(lamp_vote(&body(red, red), &p), None);
        // Dark red in low light still reads as red; a white lamp does not.
        assert_eq!(lamp_vote(&body(grey, [0.2, 0.02, 0.02]), &p), Some("left"));
        assert_eq!(lamp_vote(&body(grey, [0.95, 0.95, 0.9]), &p), None);
    }

    /// A body of `paint` from x 100 to `end` over the wheels of
    /// [`wheels_under_body`], on `ground` (also the sky), with a pale lamp
    /// in a 30 × 20 px box at `lamp` when given.
    fn headlamp_scene(paint: [f32; 3], end: u32, ground: [f32; 3], lamp: Option<[u32; 2]>) -> Rgbf {
        Rgbf::from_fn(1000, 400, |x, y| {
            let lit = lamp
                .is_some_and(|[lx, ly]| (lx..lx + 30).contains(&x) && (ly..ly + 20).contains(&y));
            if lit {
                image::Rgb([0.95, 0.95, 0.88])
            } else if (100..end).contains(&x) && (150..300).contains(&y) {
                image::Rgb(paint)
            } else {
                image::Rgb(ground)
            }
        })
    }

    #[test]
    fn a_pale_lamp_set_in_the_paint_at_one_end_is_the_front() {
        let p = wheels_under_body();
        let (grey, dark) = ([0.45, 0.3, 0.3], [0.1; 3]);
        let lamp = Some([880, 200]);
        assert_eq!(
            headlamp_vote(&headlamp_scene(grey, 950, dark, lamp), &p),
            Some("right")
        );
        let left = Some([120, 200]);
        assert_eq!(
            headlamp_vote(&headlamp_scene(grey, 950, dark, left), &p),
            Some("left")
        );
        // No lamp; a lamp no paler than white paint.
        assert_eq!(
            headlamp_vote(&headlamp_scene(grey, 950, dark, None), &p),
            None
        );
        assert_eq!(
            headlamp_vote(&headlamp_scene([0.97; 3], 950, dark, lamp), &p),
            None
        );
        // A pale background beyond a short body's end reaches the box's
        // edge: it is not a lamp.
        assert_eq!(
            headlamp_vote(&headlamp_scene(grey, 900, [0.95; 3], None), &p),
            None
        );
        // A pale patch in what is not the paint (sky between leaves).
        let sky = Rgbf::from_fn(1000, 400, |x, y| {
            let patch = (880..910).contains(&x) && (200..220).contains(&y);
            if patch {
                image::Rgb([0.9, 0.92, 0.95])
            } else if (100..850).contains(&x) && (150..300).contains(&y) {
                image::Rgb(grey)
            } else {
                image::Rgb([0.1, 0.4, 0.1])
            }
        });
        assert_eq!(headlamp_vote(&sky, &p), None);
        // Dark paint: a lamp set in it votes, but a grey patch in a
        // neutral shadow past the body's end (grass under a pickup's bed)
        // is not set in the paint, near as both are to black.
        let navy = [0.02, 0.05, 0.09];
        assert_eq!(
            headlamp_vote(&headlamp_scene(navy, 950, dark, lamp), &p),
            Some("right")
        );
        let shadow = Rgbf::from_fn(1000, 400, |x, y| {
            if (880..910).contains(&x) && (200..220).contains(&y) {
                image::Rgb([0.3; 3])
            } else if (100..850).contains(&x) && (150..300).contains(&y) {
                image::Rgb(navy)
            } else {
                image::Rgb([0.03; 3])
            }
        });
        assert_eq!(headlamp_vote(&shadow, &p), None);
    }

    fn evidence(left: f64, right: f64) -> Evidence {
        Evidence {
            costs: vec![("left", left), ("right", right)],
            ..Evidence::default()
        }
    }

    #[test]
    fn the_cheaper_fit_wins_unless_the_axles_or_a_tie_say_otherwise() {
        assert_eq!(facing(&[]), None);
        assert_eq!(facing(&[evidence(1.0, 2.0)]), Some("left"));
        assert_eq!(facing(&[evidence(2.0, 1.0)]), Some("right"));
        // Summed over a kind's templates.
        assert_eq!(
            facing(&[evidence(1.0, 1.5), evidence(3.0, 2.0)]),
            Some("right")
        );
        // The axles outrank a clear fit...
        let lorry = Evidence {
            axles: Some("right"),
            ..evidence(1.0, 2.0)
        };
        assert_eq!(facing(std::slice::from_ref(&lorry)), Some("right"));
        // ...unless the kind's templates disagree on them.
        let other = Evidence {
            axles: Some("left"),
            ..evidence(1.0, 2.0)
        };
        assert_eq!(facing(&[lorry, other]), Some("left"));
        // A lamp outranks a clear fit, the axles outrank the lamp.
        let lamp = Evidence {
            lamps: Some("right"),
            ..evidence(1.0, 2.0)
        };
        assert_eq!(facing(std::slice::from_ref(&lamp)), Some("right"));
        let both = Evidence {
            axles: Some("left"),
            ..lamp
        };
        assert_eq!(facing(&[both]), Some("left"));
        // A near-tie goes to the roof top; a clear fit does not.
        let tie = Evidence {
            top: Some("right"),
            ..evidence(1.0, 1.001)
        };
        assert_eq!(facing(&[tie]), Some("right"));
        let clear = Evidence {
            top: Some("right"),
            ..evidence(1.0, 1.5)
        };
        assert_eq!(facing(&[clear]), Some("left"));
    }
}
