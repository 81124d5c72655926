//! What the rules need to know about the car in a document: where its
//! wheels are, which way is the back, its length and height, and where its
//! body's centre is — read from `meta.wheels`, `meta.keypoints` (as
//! `detect` writes them) and the curves themselves.

use restyle_sdk::{BezierChain, Curve, Document, Point};
use serde_json::Value;

/// A wheel: centre and tyre radius, px.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wheel {
    /// Centre.
    pub centre: Point,
    /// Tyre radius.
    pub r: f64,
}

impl Wheel {
    /// Where the tyre meets the ground (its lowest point).
    pub fn contact(&self) -> Point {
        Point::new(self.centre.x, self.centre.y + self.r)
    }
}

/// The car as the rules see it.
#[derive(Clone, Debug)]
pub struct Car {
    /// Front and rear wheels (the front one first), when known.
    pub wheels: Option<(Wheel, Wheel)>,
    /// Every wheel in `meta.wheels`, for the "never cut into a tyre" check.
    pub all_wheels: Vec<Wheel>,
    /// Unit vector from the front of the car to its back, when known.
    pub back: Option<Point>,
    /// Length of the car along `back` (px): the curves' extent, or the
    /// key points' where those reach further.
    pub length: f64,
    /// Height from the ground (tyre bottoms, else the lowest curve point)
    /// to the highest curve point (px).
    pub height: f64,
    /// y of the ground.
    pub ground_y: f64,
    /// Centre of the body: the mean of all curve points.
    pub centre: Point,
}

fn wheel(v: &Value) -> Option<Wheel> {
    let f = |k: &str| v.get(k).and_then(Value::as_f64).filter(|x| x.is_finite());
    let (r, cx, cy) = (f("r")?, f("cx")?, f("cy")?);
    (r > 0.0).then(|| Wheel {
        centre: Point::new(cx, cy),
        r,
    })
}

fn keypoint(doc: &Document, name: &str) -> Option<Point> {
    let p = doc.meta.get("keypoints")?.get(name)?.as_array()?;
    let x = p.first()?.as_f64()?;
    let y = p.get(1)?.as_f64()?;
    (x.is_finite() && y.is_finite()).then(|| Point::new(x, y))
}

/// Points along a chain, about every 4 px (at least 16).
pub fn samples(c: &BezierChain) -> Vec<Point> {
    let n = ((c.arc_length() / 4.0).ceil() as usize).clamp(16, 400);
    let segs = c.segment_count() as f64;
    (0..=n)
        .map(|i| c.eval(segs * i as f64 / n as f64))
        .collect()
}

impl Car {
    /// Read the car from a document; `shapes` are the curves' current
    /// shapes (targets where set), in the document's curve order.
    pub fn read(doc: &Document, shapes: &[BezierChain]) -> Car {
        let all_wheels: Vec<Wheel> = doc
            .meta
            .get("wheels")
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(wheel).collect())
            .unwrap_or_default();
        // Front first; the rear axle is the wheel farthest from it.
        let wheels = all_wheels.first().and_then(|f| {
            all_wheels
                .iter()
                .skip(1)
                .max_by(|a, b| {
                    a.centre
                        .distance(f.centre)
                        .total_cmp(&b.centre.distance(f.centre))
                })
                .map(|r| (*f, *r))
        });
        let tips = (keypoint(doc, "front_tip"), keypoint(doc, "rear_tip"));
        let back = match (wheels, tips) {
            (Some((f, r)), _) if f.centre.distance(r.centre) > 1e-6 => {
                Some((r.centre - f.centre) * (1.0 / f.centre.distance(r.centre)))
            }
            (_, (Some(f), Some(r))) if f.distance(r) > 1e-6 => {
                Some(Point::new((r.x - f.x).signum(), 0.0))
            }
            _ => match doc.meta.get("front_is").and_then(Value::as_str) {
                Some("left") => Some(Point::new(1.0, 0.0)),
                Some("right") => Some(Point::new(-1.0, 0.0)),
                _ => None,
            },
        };
        let pts: Vec<Point> = shapes.iter().flat_map(samples).collect();
        let (mut lo, mut hi) = (
            Point::new(f64::INFINITY, f64::INFINITY),
            Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for p in &pts {
            lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        let centre = if pts.is_empty() {
            Point::default()
        } else {
            pts.iter().fold(Point::default(), |a, p| a + *p) * (1.0 / pts.len() as f64)
        };
        let tip_len = match tips {
            (Some(f), Some(r)) => (r.x - f.x).abs(),
            _ => 0.0,
        };
        let length = (hi.x - lo.x).max(tip_len).max(1.0);
        let ground_y = match wheels {
            Some((f, r)) => 0.5 * (f.centre.y + f.r + r.centre.y + r.r),
            None => hi.y,
        };
        let height = (ground_y - lo.y).max(1.0);
        Car {
            wheels,
            all_wheels,
            back,
            length,
            height,
            ground_y,
            centre,
        }
    }

    /// The wheel nearest to a point.
    pub fn nearest_wheel(&self, p: Point) -> Option<Wheel> {
        self.all_wheels
            .iter()
            .min_by(|a, b| a.centre.distance(p).total_cmp(&b.centre.distance(p)))
            .copied()
    }

    /// The wheelbase (px), when both wheels are known.
    pub fn wheelbase(&self) -> Option<f64> {
        self.wheels.map(|(f, r)| f.centre.distance(r.centre))
    }
}

/// The current shape of each curve: its target where it has one.
pub fn shapes(curves: &[Curve]) -> Vec<BezierChain> {
    curves
        .iter()
        .map(|c| c.target_or_source().clone())
        .collect()
}
