//! Which way the product faces: the votes of the placements of every
//! template of one kind, weighed in order — the axles when there are more
//! than two ([`axle_vote`]), a red lamp at one end ([`lamp_vote`]), the
//! shape's fit ([`crate::place::Fit::facing_cost`]), and, on a near-tie of
//! the fit, the roof top's side ([`top_vote`]).

use restyle_sdk::template::Template;

use crate::hough::{Circle, WheelPair};
use crate::place::Fit;
use crate::raster::Rgbf;
use crate::tuning::{
    AXLE_GAP_RATIO, FACING_TIE, LAMP_FLOOR, LAMP_MIN, LAMP_PAINT, LAMP_RATIO, LAMP_RED,
};

/// What one template's two placements say about the facing.
#[derive(Clone, Debug, Default)]
pub struct Evidence {
    /// Each placement's facing and what it cost (wheel anchors only).
    pub costs: Vec<(&'static str, f64)>,
    /// The facing told by the axles between the wheel pair ([`axle_vote`]).
    pub axles: Option<&'static str>,
    /// The facing told by a red lamp at one end ([`lamp_vote`]).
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
    // lamps red); it outranks the shape, which a car's mirror image
    // nearly matches.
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
    let (w, h) = (rgb.width() as f64, rgb.height() as f64);
    let clip = |v: f64, m: f64| v.clamp(0.0, m) as u32;
    let (x0, x1) = (clip(x[0].min(x[1]), w), clip(x[0].max(x[1]), w));
    let (y0, y1) = (clip(y[0].min(y[1]), h), clip(y[0].max(y[1]), h));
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
    let (l, r) = (l as f64 / (wb * wb), r as f64 / (wb * wb));
    if l.max(r) < LAMP_MIN {
        None
    } else if r >= LAMP_RATIO * l {
        Some("left")
    } else if l >= LAMP_RATIO * r {
        Some("right")
    } else {
        None
    }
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
