//! Wheels: a gradient-directed Hough transform for circles (no crate does
//! it), then the pair of circles a car's side view allows.
//!
//! Each edge pixel votes, for every radius in range, for the two centres
//! one radius away along its gradient (either side: a tyre may be darker
//! or lighter than what surrounds it). Votes are counted per radius in a
//! 2-px centre grid and normalised by the circumference, so a score is the
//! fraction of the circle that has edges: 1 for a complete outline.

use rayon::prelude::*;

use crate::edges::Edges;
use crate::tuning::AXLE_GROUP_EVEN;

/// A circle found, working-scale pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre x.
    pub cx: f64,
    /// Centre y.
    pub cy: f64,
    /// Radius.
    pub r: f64,
    /// Fraction of the circumference with edge support (0..~1).
    pub score: f64,
}

const CELL: f64 = 2.0;

/// The best circles with radius in `[r_min, r_max]`, strongest first, at
/// most `keep`, no two with centres closer than half the smaller radius
/// unless their radii differ by 15 % (a rim inside its tyre).
pub fn circles(edges: &Edges, r_min: f64, r_max: f64, keep: usize) -> Vec<Circle> {
    let grid = |cell: f64| {
        (
            (edges.width as f64 / cell).ceil() as usize + 1,
            (edges.height as f64 / cell).ceil() as usize + 1,
        )
    };
    let (gw, gh) = grid(CELL);
    let pixels: Vec<(f64, f64, f64, f64)> = (0..edges.edge.len())
        .filter(|&i| edges.edge[i])
        .map(|i| {
            let [c, s] = edges.direction[i].map(f64::from);
            (
                (i % edges.width) as f64 + 0.5,
                (i / edges.width) as f64 + 0.5,
                c,
                s,
            )
        })
        .collect();
    let mut radii = Vec::new();
    let mut r = r_min.max(3.0);
    while r <= r_max {
        radii.push(r);
        r += (r * 0.03).max(1.0);
    }
    // Radii are independent: spread over the cores, each worker reusing
    // one accumulator; results come back in radius order (deterministic).
    let per_radius: Vec<Vec<Circle>> = radii
        .par_iter()
        .map_init(
            || vec![0u32; gw * gh],
            |acc, &r| {
                // A vote lands r × (direction error) from the centre: the
                // cell grows with the radius, so a large wheel's votes
                // (or an enlarged small picture's, whose directions are
                // rougher) still meet.
                let cell = CELL.max(crate::tuning::HOUGH_CELL_ANGLE * r);
                votes_at(&pixels, acc, grid(cell), cell, r)
            },
        )
        .collect();
    let mut found: Vec<Circle> = per_radius.into_iter().flatten().collect();
    found.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut out: Vec<Circle> = Vec::new();
    for c in found {
        let clash = out.iter().any(|o| {
            let d = (o.cx - c.cx).hypot(o.cy - c.cy);
            d < 0.5 * o.r.min(c.r) && (o.r - c.r).abs() < 0.15 * o.r.max(c.r)
        });
        if !clash {
            out.push(c);
            if out.len() >= keep {
                break;
            }
        }
    }
    out
}

/// Circles of radius `r` with at least a quarter of their outline voted
/// for, from edge pixels `(x, y, cos, sin)`.
fn votes_at(
    pixels: &[(f64, f64, f64, f64)],
    acc: &mut [u32],
    (gw, gh): (usize, usize),
    cell: f64,
    r: f64,
) -> Vec<Circle> {
    let acc = &mut acc[..gw * gh];
    acc.iter_mut().for_each(|v| *v = 0);
    for &(x, y, c, s) in pixels {
        for sign in [-1.0, 1.0] {
            let (cx, cy) = (x + sign * r * c, y + sign * r * s);
            if cx < 0.0 || cy < 0.0 {
                continue;
            }
            let (i, j) = ((cx / cell) as usize, (cy / cell) as usize);
            if i < gw && j < gh {
                acc[j * gw + i] += 1;
            }
        }
    }
    // 3×3 sums absorb the quantisation of centres into cells.
    let circumference = 2.0 * std::f64::consts::PI * r;
    let mut found = Vec::new();
    for j in 1..gh - 1 {
        for i in 1..gw - 1 {
            if acc[j * gw + i] == 0 {
                continue;
            }
            let mut sum = 0u32;
            for dj in 0..3 {
                for di in 0..3 {
                    sum += acc[(j + dj - 1) * gw + i + di - 1];
                }
            }
            let score = sum as f64 / circumference;
            if score < crate::tuning::CIRCLE_SUPPORT {
                continue;
            }
            found.push(Circle {
                cx: (i as f64 + 0.5) * cell,
                cy: (j as f64 + 0.5) * cell,
                r,
                score,
            });
        }
    }
    found
}

/// The pair widened to the outermost axles: a lorry's best-scoring pair
/// is often two neighbouring axles. Beyond either wheel, the nearest
/// candidate in line with the pair (centre within 6 % of the wheelbase of
/// the line through them), of the same size (within 1.3× of the pair's
/// wheels, or of a rim or tyre ringed around one of them: a rim may
/// stand for its wheel on one axle and the tyre on the next), with a
/// third of its outline on edges, and no farther from that wheel than
/// 0.6 of the pair's wheelbase (a tandem axle, not the next car's wheel)
/// becomes the new end, the old one a middle axle (at most two), as long
/// as the widened pair still passes `accept`. Wheels in line between the
/// ends are middle axles too.
///
/// Three or more axles evenly spaced ([`AXLE_GROUP_EVEN`]) are a lorry's
/// rear group with its cab's front axle still to find, farther off: the
/// nearest wheel beyond either end, however far, becomes the new end as
/// long as the widened pair's tyres are still not too small for its
/// wheelbase (`radius_range`, as [`wheel_pair`] asks of a pair).
pub fn outer_axles(
    cands: &[Circle],
    pair: WheelPair,
    radius_range: [f64; 2],
    accept: &dyn Fn(&Circle, &Circle) -> bool,
) -> WheelPair {
    let mut p = pair;
    let (l0, r0) = (pair.left, pair.right);
    let wb = (r0.cx - l0.cx).hypot(r0.cy - l0.cy);
    let mean_r = 0.5 * (l0.r + r0.r);
    let slope = (r0.cy - l0.cy) / (r0.cx - l0.cx).max(1e-9);
    let ringed = |c: &Circle, end: &Circle| {
        (c.cx - end.cx).hypot(c.cy - end.cy) <= 0.25 * end.r && c.score >= 0.3
    };
    let sizes: Vec<f64> = std::iter::once(mean_r)
        .chain(
            cands
                .iter()
                .filter(|c| ringed(c, &l0) || ringed(c, &r0))
                .map(|c| c.r),
        )
        .collect();
    let in_line = |c: &Circle| {
        let same_size = sizes.iter().any(|&s| c.r.max(s) / c.r.min(s) <= 1.3);
        let cy = l0.cy + slope * (c.cx - l0.cx);
        same_size && (c.cy - cy).abs() <= 0.06 * wb && c.score >= 0.3
    };
    for _ in 0..2 {
        if p.middle[1].is_some() {
            break;
        }
        let beyond = |end: &Circle, side: f64| {
            cands
                .iter()
                .filter(|c| in_line(c))
                .filter(|c| {
                    let d = (c.cx - end.cx) * side;
                    d >= 2.0 * mean_r && d <= 0.6 * wb
                })
                .min_by(|a, b| ((a.cx - end.cx) * side).total_cmp(&((b.cx - end.cx) * side)))
                .copied()
        };
        let widened = if let Some(c) = beyond(&p.right, 1.0).filter(|c| accept(&p.left, c)) {
            let old = p.right;
            p.right = c;
            old
        } else if let Some(c) = beyond(&p.left, -1.0).filter(|c| accept(c, &p.right)) {
            let old = p.left;
            p.left = c;
            old
        } else {
            break;
        };
        let slot = usize::from(p.middle[0].is_some());
        p.middle[slot] = Some(widened);
    }
    // The best pair may be the outermost axles already (or widening may
    // have stopped): in-line wheels between the ends, clear of both and
    // of each other, are middle axles too — best outlines first.
    let mut between: Vec<Circle> = cands
        .iter()
        .filter(|c| in_line(c))
        .filter(|c| c.cx - p.left.cx >= 2.0 * mean_r && p.right.cx - c.cx >= 2.0 * mean_r)
        .copied()
        .collect();
    between.sort_by(|a, b| b.score.total_cmp(&a.score));
    for c in between {
        let clear = p
            .middle
            .iter()
            .flatten()
            .all(|m| (m.cx - c.cx).abs() >= 2.0 * mean_r);
        match p.middle {
            [None, _] => p.middle[0] = Some(c),
            [Some(_), None] if clear => p.middle[1] = Some(c),
            _ => {}
        }
    }
    // Left first.
    if let [Some(a), Some(b)] = p.middle {
        if b.cx < a.cx {
            p.middle = [Some(b), Some(a)];
        }
    }
    if let ([Some(m), None], true) = (p.middle, evenly_spaced(&p)) {
        let far = |end: &Circle, side: f64| {
            cands
                .iter()
                .filter(|c| in_line(c) && (c.cx - end.cx) * side > 0.6 * wb)
                .min_by(|a, b| ((a.cx - end.cx) * side).total_cmp(&((b.cx - end.cx) * side)))
                .copied()
        };
        let big_enough = |l: &Circle, r: &Circle| {
            0.5 * (l.r + r.r) / (r.cx - l.cx).hypot(r.cy - l.cy) >= 0.6 * radius_range[0]
        };
        let fits = |l: &Circle, r: &Circle| big_enough(l, r) && accept(l, r);
        if let Some(c) = far(&p.left, -1.0).filter(|c| fits(c, &p.right)) {
            p.middle = [Some(p.left), Some(m)];
            p.left = c;
        } else if let Some(c) = far(&p.right, 1.0).filter(|c| fits(&p.left, c)) {
            p.middle = [Some(m), Some(p.right)];
            p.right = c;
        }
    }
    p
}

/// Whether a pair and its middle axle stand at even gaps (the larger
/// within [`AXLE_GROUP_EVEN`] × the smaller): a bunched group of axles,
/// no one of them alone.
fn evenly_spaced(p: &WheelPair) -> bool {
    let Some(m) = p.middle[0] else {
        return false;
    };
    let (a, b) = (m.cx - p.left.cx, p.right.cx - m.cx);
    a.max(b) <= AXLE_GROUP_EVEN * a.min(b)
}

/// Edge pixels beyond each wheel of a pair, away from the other: in the
/// box from 1.3 radii outside the wheel's centre to 0.45 wheelbases out,
/// from 3 radii above the centre to 1 below (left wheel first). A vehicle's
/// body runs on past its wheels (bumpers, overhangs); the rounded corners
/// of a box, a sign or a case, which pass every circle test, are the
/// object's outermost points.
pub fn overhangs(edges: &Edges, l: &Circle, r: &Circle) -> [usize; 2] {
    let wb = (r.cx - l.cx).hypot(r.cy - l.cy);
    let count = |c: &Circle, out: f64| -> usize {
        let (xa, xb) = (c.cx + out * 1.3 * c.r, c.cx + out * 0.45 * wb);
        let (x0, x1) = (
            xa.min(xb).max(0.0) as usize,
            (xa.max(xb).max(0.0) as usize).min(edges.width),
        );
        let (y0, y1) = (
            (c.cy - 3.0 * c.r).max(0.0) as usize,
            ((c.cy + c.r).max(0.0) as usize).min(edges.height),
        );
        (y0..y1)
            .map(|y| {
                (x0..x1)
                    .filter(|&x| edges.edge[y * edges.width + x])
                    .count()
            })
            .sum()
    };
    [count(l, -1.0), count(r, 1.0)]
}

/// Sharpen a circle: least-squares refit of centre and radius to the edge
/// pixels within 3 px of it whose gradient points at the centre.
pub fn refine(edges: &Edges, c: Circle) -> Circle {
    let mut pts = Vec::new();
    let (x0, x1) = (
        (c.cx - c.r - 4.0).max(0.0) as usize,
        (c.cx + c.r + 4.0) as usize,
    );
    let (y0, y1) = (
        (c.cy - c.r - 4.0).max(0.0) as usize,
        (c.cy + c.r + 4.0) as usize,
    );
    for y in y0..y1.min(edges.height) {
        for x in x0..x1.min(edges.width) {
            let i = y * edges.width + x;
            if !edges.edge[i] {
                continue;
            }
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let (dx, dy) = (px - c.cx, py - c.cy);
            let d = dx.hypot(dy);
            if (d - c.r).abs() > 3.0 || d < 1.0 {
                continue;
            }
            let [co, s] = edges.direction[i].map(f64::from);
            if ((dx * co + dy * s) / d).abs() > 0.8 {
                pts.push((px, py));
            }
        }
    }
    if pts.len() < 20 {
        return c;
    }
    // Kåsa fit: x² + y² + D x + E y + F = 0, linear least squares.
    let mut m = [[0.0f64; 3]; 3];
    let mut v = [0.0f64; 3];
    for &(x, y) in &pts {
        let row = [x - c.cx, y - c.cy, 1.0];
        let rhs = -((x - c.cx).powi(2) + (y - c.cy).powi(2));
        for a in 0..3 {
            for b in 0..3 {
                m[a][b] += row[a] * row[b];
            }
            v[a] += row[a] * rhs;
        }
    }
    let Some([d, e, f]) = solve3(m, v) else {
        return c;
    };
    let (cx, cy) = (c.cx - d / 2.0, c.cy - e / 2.0);
    let r2 = d * d / 4.0 + e * e / 4.0 - f;
    if r2 <= 0.0 {
        return c;
    }
    let r = r2.sqrt();
    if (r - c.r).abs() > 0.2 * c.r || (cx - c.cx).hypot(cy - c.cy) > 0.2 * c.r {
        return c;
    }
    Circle { cx, cy, r, ..c }
}

fn solve3(m: [[f64; 3]; 3], v: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    if d.abs() < 1e-12 {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut mk = m;
        for r in 0..3 {
            mk[r][k] = v[r];
        }
        *o = det(&mk) / d;
    }
    Some(out)
}

/// A wheel pair: left and right circle in the image, and how well they
/// fit a car.
#[derive(Clone, Copy, Debug)]
pub struct WheelPair {
    /// The circle with the smaller x.
    pub left: Circle,
    /// The circle with the larger x.
    pub right: Circle,
    /// Combined score (0..~1).
    pub score: f64,
    /// Axles between them (lorries, buses), left first.
    pub middle: [Option<Circle>; 2],
}

/// The car priors: two circles of similar radius, centres at similar
/// height in the lower part of the picture, a wheelbase of at least 30 %
/// and a radius of at least 3 % of the picture's width, at least 30 % of
/// each outline on edges, a plausible tyre radius in wheelbases
/// (`radius_range` is the template's), and whatever else `accept` asks of
/// the two (the detector: a body beyond them, [`overhangs`]).
pub fn wheel_pair(
    cands: &[Circle],
    (width, height): (f64, f64),
    radius_range: [f64; 2],
    tilt: f64,
    accept: &dyn Fn(&Circle, &Circle) -> bool,
) -> Option<WheelPair> {
    let mut best: Option<WheelPair> = None;
    for (i, a) in cands.iter().enumerate() {
        for b in &cands[i + 1..] {
            let (l, r) = if a.cx <= b.cx { (*a, *b) } else { (*b, *a) };
            let ratio = l.r.max(r.r) / l.r.min(r.r);
            let dx = r.cx - l.cx;
            let dy = (r.cy - l.cy).abs();
            let mean_r = 0.5 * (l.r + r.r);
            let wheelbase = dx.hypot(dy);
            let rel = mean_r / wheelbase;
            if ratio > 1.3
                || dy > tilt * dx
                // A rim (≈ 0.7 of its tyre) may stand for its wheel here;
                // the tyre around it is found afterwards.
                || rel < 0.6 * radius_range[0]
                || rel > radius_range[1]
                || l.cy.min(r.cy) < 0.35 * height
                // A side view is framed around the product: smaller
                // pairs are details (lamps, holes, handles); see
                // [`crate::tuning::MIN_WHEELBASE`].
                || dx < crate::tuning::MIN_WHEELBASE * width
                || mean_r < crate::tuning::MIN_WHEEL_RADIUS * width
                // A wheel shows most of its outline; where the share
                // needed comes from: [`crate::tuning::CIRCLE_SUPPORT`].
                || l.score.min(r.score) < crate::tuning::WHEEL_SUPPORT
                || !accept(&l, &r)
            {
                continue;
            }
            let score =
                l.score.min(1.0).min(r.score.min(1.0)) * (1.0 - (ratio - 1.0)) * (1.0 - dy / dx);
            if best.is_none_or(|b| score > b.score) {
                best = Some(WheelPair {
                    left: l,
                    right: r,
                    middle: [None, None],
                    score,
                });
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::edges::{EdgeParams, detect};
    use crate::raster::Rgbf;

    #[test]
    fn a_drawn_disc_is_found_at_its_centre_and_radius() {
        let (cx, cy, r) = (97.3, 81.6, 41.0);
        let img = Rgbf::from_fn(200, 160, |x, y| {
            let d = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
            let v = (d - r).clamp(-0.5, 0.5) as f32 + 0.5;
            image::Rgb([0.1 + 0.8 * v; 3])
        });
        let e = detect(&img, &EdgeParams::default());
        let c = circles(&e, 20.0, 70.0, 5);
        let best = refine(&e, c[0]);
        assert!((best.cx - cx).hypot(best.cy - cy) < 1.0, "{best:?}");
        assert!((best.r - r).abs() < 1.0, "{best:?}");
        assert!(best.score > 0.8, "{best:?}");
    }

    /// A large circle whose edge directions are a few degrees off (an
    /// enlarged small picture's, a rough drawing's): its votes miss a
    /// 2-px cell by r × the error, a cell that grows with r still holds
    /// them.
    #[test]
    fn a_large_circle_with_rough_directions_is_found() {
        let (cx, cy, r) = (400.0, 380.0, 300.0);
        let (w, h) = (800, 760);
        let mut e = Edges::blank(w, h);
        for k in 0..4000 {
            let t = k as f64 / 4000.0 * std::f64::consts::TAU;
            let (x, y) = (cx + r * t.cos(), cy + r * t.sin());
            let i = y as usize * w + x as usize;
            // ±3° of error, deterministic.
            let err = ((k * 7919) % 61) as f64 / 60.0 * 6.0 - 3.0;
            let a = t + err.to_radians();
            e.edge[i] = true;
            e.magnitude[i] = 1.0;
            e.direction[i] = [a.cos() as f32, a.sin() as f32];
        }
        let found = circles(&e, 200.0, 350.0, 5);
        let best = found.first().expect("the circle is found");
        assert!((best.cx - cx).hypot(best.cy - cy) < 0.03 * r, "{best:?}");
        assert!((best.r - r).abs() < 0.05 * r, "{best:?}");
    }

    #[test]
    fn the_pair_obeys_the_car_priors() {
        let c = |cx, cy, r, score| Circle { cx, cy, r, score };
        let cands = [
            c(300.0, 400.0, 60.0, 0.9),
            c(900.0, 405.0, 62.0, 0.8),
            c(600.0, 100.0, 60.0, 1.0),  // too high up
            c(1000.0, 420.0, 20.0, 1.0), // too small for its partner
        ];
        let p = wheel_pair(&cands, (1200.0, 600.0), [0.07, 0.16], 0.12, &|_, _| true).unwrap();
        assert_eq!((p.left.cx, p.right.cx), (300.0, 900.0));
    }

    #[test]
    fn wheel_centres_at_different_heights_need_the_templates_tilt() {
        let c = |cx, cy| Circle {
            cx,
            cy,
            r: 60.0,
            score: 0.9,
        };
        // The front wheel 90 px higher over 600 px: 0.15 of the distance.
        let cands = [c(300.0, 400.0), c(900.0, 490.0)];
        let size = (1200.0, 600.0);
        assert!(wheel_pair(&cands, size, [0.07, 0.16], 0.12, &|_, _| true).is_none());
        assert!(wheel_pair(&cands, size, [0.07, 0.16], 0.2, &|_, _| true).is_some());
    }

    #[test]
    fn a_pair_of_neighbouring_axles_is_widened_to_the_outermost() {
        let c = |cx: f64, r: f64| Circle {
            cx,
            cy: 500.0,
            r,
            score: 0.8,
        };
        // A lorry: front axle at 200, tandem at 800 and 1050; the pair
        // found is front + first tandem.
        let cands = [
            c(200.0, 60.0),
            c(800.0, 60.0),
            c(1050.0, 62.0),
            c(1700.0, 60.0),
        ];
        let pair = WheelPair {
            left: cands[0],
            right: cands[1],
            score: 0.8,
            middle: [None, None],
        };
        let all = outer_axles(&cands, pair, [0.07, 0.16], &|_, _| true);
        assert_eq!((all.left.cx, all.right.cx), (200.0, 1050.0));
        assert_eq!(all.middle, [Some(cands[1]), None]);
        // The wheel 650 px on (beyond 0.6 wheelbases) is the next
        // vehicle's, and one the caller refuses is not taken either.
        assert!(all.right.cx < 1700.0);
        let refused = outer_axles(&cands, pair, [0.07, 0.16], &|_, r| r.cx < 1000.0);
        assert_eq!(refused.right.cx, 800.0);
        assert_eq!(refused.middle, [None, None]);
        // Too small to be the same lorry's tyre.
        let small = [c(200.0, 60.0), c(800.0, 60.0), c(1050.0, 30.0)];
        let p2 = WheelPair {
            left: small[0],
            right: small[1],
            ..pair
        };
        assert_eq!(
            outer_axles(&small, p2, [0.07, 0.16], &|_, _| true).right.cx,
            800.0
        );
    }

    #[test]
    fn a_rear_axle_group_is_widened_to_the_cab_axle_far_ahead() {
        let c = |cx: f64, r: f64| Circle {
            cx,
            cy: 600.0,
            r,
            score: 0.8,
        };
        // A lorry's rear tridem at 780, 1030 and 1330, found by its rims
        // (r 63), and its cab's front axle 500 px ahead, found by its
        // tyre (r 90), the size of the rims' tyres.
        let cands = [
            c(280.0, 90.0),
            c(780.0, 63.0),
            c(780.0, 90.0),
            c(1030.0, 65.0),
            c(1330.0, 66.0),
        ];
        let pair = WheelPair {
            left: cands[1],
            right: cands[4],
            score: 0.8,
            middle: [None, None],
        };
        let p = outer_axles(&cands, pair, [0.08, 0.16], &|_, _| true);
        assert_eq!((p.left.cx, p.right.cx), (280.0, 1330.0));
        assert_eq!(
            p.middle.map(|m| m.map(|m| m.cx)),
            [Some(780.0), Some(1030.0)]
        );
        // A lone axle ahead of two bunched ones is no group: the wheel far
        // behind them is the next vehicle's, though its tyre would pass
        // the size bar of a template with small wheels.
        let uneven = [
            c(280.0, 63.0),
            c(1030.0, 63.0),
            c(1330.0, 63.0),
            c(2100.0, 63.0),
        ];
        let p = outer_axles(
            &uneven,
            WheelPair {
                left: uneven[0],
                right: uneven[2],
                ..pair
            },
            [0.05, 0.16],
            &|_, _| true,
        );
        assert_eq!((p.left.cx, p.right.cx), (280.0, 1330.0));
        // Nor is a wheel so far off that the tyres would be too small for
        // the widened wheelbase.
        let tiny = [
            c(0.0, 63.0),
            c(780.0, 63.0),
            c(1030.0, 63.0),
            c(1330.0, 63.0),
        ];
        let p = outer_axles(
            &tiny,
            WheelPair {
                left: tiny[1],
                right: tiny[3],
                ..pair
            },
            [0.1, 0.16],
            &|_, _| true,
        );
        assert_eq!(p.left.cx, 780.0);
    }
}
