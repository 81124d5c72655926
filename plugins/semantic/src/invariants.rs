//! What no rule may break, checked after every rule: lines that met still
//! meet (and smooth joints stay smooth), no curve cuts into a tyre it was
//! clear of, no two curves cross that did not, the ground line keeps its
//! height, and no control point moves further than the rule's limit.

use std::collections::HashSet;

use restyle_sdk::joints::{self, End, JOINT_TOLERANCE, Joint};
use restyle_sdk::{BezierChain, Point};

use crate::car::{Car, samples};

/// The state a semantic step started from, against which every rule's
/// result is checked.
pub struct Baseline {
    joints: Vec<Joint>,
    /// Each curve at the start, and as a polyline (for curves a rule leaves).
    start: Vec<BezierChain>,
    polys: Vec<Poly>,
    smooth: Vec<(End, End)>,
    /// Pairs of curves that crossed or touched (within 1 px) at the start.
    touching: HashSet<(usize, usize)>,
    /// Per curve: how far it kept from the tyres (px; negative inside one).
    clearance: Vec<f64>,
    /// Curve names, for messages.
    names: Vec<String>,
}

/// Why a candidate was refused.
pub type Broken = String;

fn clearance(pts: &[Point], car: &Car) -> f64 {
    car.all_wheels
        .iter()
        .flat_map(|w| pts.iter().map(move |p| p.distance(w.centre) - w.r))
        .fold(f64::INFINITY, f64::min)
}

/// How far a curve moves: the largest distance between the points of the
/// two shapes at the same chain parameter (64 per span).
pub fn moved(from: &BezierChain, to: &BezierChain) -> f64 {
    if from.segment_count() != to.segment_count() {
        return f64::INFINITY;
    }
    let n = 64 * from.segment_count();
    let segs = from.segment_count() as f64;
    (0..=n)
        .map(|i| {
            let u = segs * i as f64 / n as f64;
            from.eval(u).distance(to.eval(u))
        })
        .fold(0.0, f64::max)
}

/// The share of a tyre's radius that surely is tyre: detected radii are
/// off by up to 6.4 % on the real set (docs/benchmarks.md), and a wheel
/// arch hugs the tyre's edge, so the outer tenth is left to the arch.
/// Derived from that error, not fitted. Sensitivity, measured with a
/// temporary switch over `detect → semantic` (sportiness and friendliness
/// at 1) on the six car images of ../shared/data: arch rules held back by
/// this check 0 / 6 / 14 of 36 and reaching ≥ 90 % 30 / 24 / 17 of 36 at
/// 0.8 / 0.9 / 1.0 (the synthetic car's arches clear their tyres: no effect).
const TYRE_CORE: f64 = 0.9;

/// How far the part of a curve that lies inside a tyre moves, when it
/// moves more than half a pixel: the warp would drag the wheel's pixels
/// along (a detected line may cross a tyre; it may reshape elsewhere).
fn moved_inside_tyre(from: &BezierChain, to: &BezierChain, car: &Car) -> Option<f64> {
    if car.all_wheels.is_empty() || from.segment_count() != to.segment_count() {
        return None;
    }
    let n = 64 * from.segment_count();
    let segs = from.segment_count() as f64;
    let far = (0..=n)
        .filter_map(|i| {
            let u = segs * i as f64 / n as f64;
            let p = from.eval(u);
            car.all_wheels
                .iter()
                .any(|w| p.distance(w.centre) < TYRE_CORE * w.r)
                .then(|| p.distance(to.eval(u)))
        })
        .fold(0.0, f64::max);
    (far > 0.5).then_some(far)
}

/// Polyline with chunk boxes, for fast pair tests.
struct Poly {
    pts: Vec<Point>,
    boxes: Vec<(Point, Point)>,
    /// The whole polyline's box.
    bbox: (Point, Point),
}

fn apart(a: &(Point, Point), b: &(Point, Point), tol: f64) -> bool {
    a.0.x > b.1.x + tol || b.0.x > a.1.x + tol || a.0.y > b.1.y + tol || b.0.y > a.1.y + tol
}

const CHUNK: usize = 8;

impl Poly {
    fn new(pts: Vec<Point>) -> Self {
        let boxes = pts
            .windows(2)
            .collect::<Vec<_>>()
            .chunks(CHUNK)
            .map(|ch| {
                let mut lo = ch[0][0];
                let mut hi = ch[0][0];
                for w in ch {
                    for p in *w {
                        lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
                        hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
                    }
                }
                (lo, hi)
            })
            .collect::<Vec<(Point, Point)>>();
        let bbox = boxes.iter().fold(boxes[0], |acc, b| {
            (
                Point::new(acc.0.x.min(b.0.x), acc.0.y.min(b.0.y)),
                Point::new(acc.1.x.max(b.1.x), acc.1.y.max(b.1.y)),
            )
        });
        Poly { pts, boxes, bbox }
    }
}

fn seg_dist(p: Point, a: Point, b: Point) -> f64 {
    let d = b - a;
    let l2 = d.x * d.x + d.y * d.y;
    let t = if l2 > 0.0 {
        (((p.x - a.x) * d.x + (p.y - a.y) * d.y) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + d * t)
}

fn crosses(a: Point, b: Point, c: Point, d: Point) -> bool {
    let o = |p: Point, q: Point, r: Point| (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
    let (d1, d2) = (o(a, b, c), o(a, b, d));
    let (d3, d4) = (o(c, d, a), o(c, d, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// Whether two polylines cross, or come within `tol` px of each other.
fn meet(p: &Poly, q: &Poly, tol: f64) -> bool {
    if apart(&p.bbox, &q.bbox, tol) {
        return false;
    }
    for (i, bp) in p.boxes.iter().enumerate() {
        for (j, bq) in q.boxes.iter().enumerate() {
            if apart(bp, bq, tol) {
                continue;
            }
            let si = i * CHUNK..((i + 1) * CHUNK).min(p.pts.len() - 1);
            for s in si {
                let (a, b) = (p.pts[s], p.pts[s + 1]);
                let sj = j * CHUNK..((j + 1) * CHUNK).min(q.pts.len() - 1);
                for t in sj {
                    let (c, d) = (q.pts[t], q.pts[t + 1]);
                    if crosses(a, b, c, d) {
                        return true;
                    }
                    if tol > 0.0
                        && (seg_dist(a, c, d) < tol
                            || seg_dist(b, c, d) < tol
                            || seg_dist(c, a, b) < tol
                            || seg_dist(d, a, b) < tol)
                    {
                        return true;
                    }
                }
            }
        }
    }
    false
}

impl Baseline {
    /// Record the step's starting shapes.
    pub fn new(shapes: &[BezierChain], names: Vec<String>, car: &Car) -> Self {
        let joints = joints::find_joints(shapes, JOINT_TOLERANCE);
        let smooth = joints.iter().flat_map(|j| j.smooth_pairs(shapes)).collect();
        let polys: Vec<Poly> = shapes.iter().map(|s| Poly::new(samples(s))).collect();
        let mut touching = HashSet::new();
        for i in 0..polys.len() {
            for j in i + 1..polys.len() {
                if meet(&polys[i], &polys[j], 1.0) {
                    touching.insert((i, j));
                }
            }
        }
        let clearance = polys.iter().map(|p| clearance(&p.pts, car)).collect();
        Baseline {
            joints,
            start: shapes.to_vec(),
            polys,
            smooth,
            touching,
            clearance,
            names,
        }
    }

    /// The joints at the start.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Check a rule's result. `changed` marks the curves it moved;
    /// `ground` is the ground line's index unless the rule names it;
    /// `before` is the state before this rule (for the move limit).
    pub fn check(
        &self,
        car: &Car,
        cand: &[BezierChain],
        before: &[BezierChain],
        changed: &[bool],
        ground: Option<usize>,
        max_move_px: f64,
    ) -> Result<(), Broken> {
        let name = |i: usize| self.names[i].as_str();
        for (i, (c, b)) in cand.iter().zip(before).enumerate() {
            if !changed[i] {
                continue;
            }
            let far = moved(b, c);
            if far > max_move_px + 1e-9 {
                return Err(format!(
                    "`{}` would move {far:.1} px (limit {max_move_px:.1} px)",
                    name(i)
                ));
            }
        }
        if let Some(g) = ground
            && cand[g]
                .points()
                .iter()
                .zip(before[g].points())
                .any(|(p, q)| (p.y - q.y).abs() > 1e-6)
        {
            return Err(format!(
                "the ground line `{}` would change its height",
                name(g)
            ));
        }
        for j in &self.joints {
            let p = j.ends[0].point(&cand[j.ends[0].curve]);
            for e in &j.ends[1..] {
                if e.point(&cand[e.curve]).distance(p) > JOINT_TOLERANCE {
                    return Err(format!(
                        "`{}` and `{}` would no longer meet",
                        name(j.ends[0].curve),
                        name(e.curve)
                    ));
                }
            }
        }
        for (a, b) in &self.smooth {
            if !joints::is_g1(*a, *b, cand) {
                return Err(format!(
                    "the smooth joint of `{}` and `{}` would get a corner",
                    name(a.curve),
                    name(b.curve)
                ));
            }
        }
        let polys: Vec<Option<Poly>> = cand
            .iter()
            .zip(changed)
            .map(|(c, ch)| ch.then(|| Poly::new(samples(c))))
            .collect();
        for (i, p) in polys.iter().enumerate() {
            let Some(p) = p else { continue };
            if let Some(far) = moved_inside_tyre(&before[i], &cand[i], car) {
                return Err(format!(
                    "`{}` runs inside a tyre there, and would move {far:.1} px (tyres keep their pixels)",
                    name(i)
                ));
            }
            if !car.all_wheels.is_empty() {
                let c = clearance(&p.pts, car);
                if c < self.clearance[i].min(0.0) - 0.5 {
                    return Err(format!("`{}` would cut into a tyre", name(i)));
                }
            }
            for (j, other) in cand.iter().enumerate() {
                if i == j || self.touching.contains(&(i.min(j), i.max(j))) {
                    continue;
                }
                // A pair of two changed curves is tested once.
                if changed[j] && j < i {
                    continue;
                }
                let q = match &polys[j] {
                    Some(q) => meet(p, q, 0.0),
                    None if *other == self.start[j] => meet(p, &self.polys[j], 0.0),
                    None => meet(p, &Poly::new(samples(other)), 0.0),
                };
                if q {
                    return Err(format!("`{}` would cross `{}`", name(i), name(j)));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn chain(p: &[[f64; 2]]) -> BezierChain {
        BezierChain::new(p.iter().map(|&q| q.into()).collect()).unwrap()
    }

    fn car_with_wheel() -> Car {
        let mut doc = restyle_sdk::Document::new(restyle_sdk::Image::blank(
            400,
            300,
            restyle_sdk::ColorLayout::Rgb,
            8,
        ));
        doc.meta.insert(
            "wheels".into(),
            json!([{"cx": 100.0, "cy": 200.0, "r": 40.0}, {"cx": 300.0, "cy": 200.0, "r": 40.0}]),
        );
        Car::read(&doc, &[])
    }

    #[test]
    fn crossing_cutting_and_parting_are_caught() {
        let car = car_with_wheel();
        let shapes = vec![
            chain(&[[40.0, 200.0], [40.0, 120.0], [160.0, 120.0], [160.0, 200.0]]), // arch
            chain(&[[0.0, 100.0], [100.0, 100.0], [200.0, 100.0], [400.0, 100.0]]), // line above
            chain(&[
                [160.0, 200.0],
                [200.0, 200.0],
                [240.0, 200.0],
                [260.0, 200.0],
            ]), // rocker
        ];
        let names = vec!["arch".into(), "above".into(), "rocker".into()];
        let base = Baseline::new(&shapes, names, &car);
        assert_eq!(base.joints().len(), 1);
        let ok = base.check(&car, &shapes, &shapes, &[true, true, true], Some(2), 50.0);
        assert_eq!(ok, Ok(()));
        // The arch pushed up through the line above.
        let mut up = shapes.clone();
        up[0] = chain(&[[40.0, 200.0], [40.0, 60.0], [160.0, 60.0], [160.0, 200.0]]);
        let e = base
            .check(&car, &up, &shapes, &[true, false, false], Some(2), 100.0)
            .unwrap_err();
        assert!(e.contains("cross"), "{e}");
        // The arch pulled down into the tyre.
        let mut down = shapes.clone();
        down[0] = chain(&[[40.0, 200.0], [40.0, 180.0], [160.0, 180.0], [160.0, 200.0]]);
        let e = base
            .check(&car, &down, &shapes, &[true, false, false], Some(2), 100.0)
            .unwrap_err();
        assert!(e.contains("tyre"), "{e}");
        // The arch's end moved off the rocker's.
        let mut apart = shapes.clone();
        apart[0] = chain(&[[40.0, 200.0], [40.0, 120.0], [150.0, 120.0], [150.0, 200.0]]);
        let e = base
            .check(&car, &apart, &shapes, &[true, false, false], Some(2), 100.0)
            .unwrap_err();
        assert!(e.contains("no longer meet"), "{e}");
        // The move limit and the ground line.
        let e = base
            .check(&car, &up, &shapes, &[true, false, false], Some(2), 10.0)
            .unwrap_err();
        assert!(e.contains("limit"), "{e}");
        let mut lifted = shapes.clone();
        lifted[2] = chain(&[
            [160.0, 200.0],
            [200.0, 195.0],
            [240.0, 195.0],
            [260.0, 200.0],
        ]);
        let e = base
            .check(
                &car,
                &lifted,
                &shapes,
                &[false, false, true],
                Some(2),
                100.0,
            )
            .unwrap_err();
        assert!(e.contains("ground"), "{e}");
    }
}
