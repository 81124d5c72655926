//! The belt's ends at the glass: a line held below another
//! ([`Constraints::below`], the belt below the roof) is the windows' lower
//! edge, and it runs as far as the glass above it does. The template's
//! belt ends where a hatchback's does; an estate's, a van's or a bus's
//! windows run on towards the tail, and the registered belt stops short
//! of them.
//!
//! Each end of the traced belt is continued along its end chord and the
//! continuation traced in a narrow band. The line goes on station by
//! station while an edge backs it and the picture just above it still
//! looks like the glass above the belt's middle (and just below it like
//! the paint below), and ends at the last such station: where the
//! window's edge turns up into a pillar, the picture above turns to
//! paint, whatever edge runs on. A break of up to [`CORNER_GAP`] (a
//! bus's pillars between its windows) is crossed.
//!
//! Before that, an end traced on past the glass, under paint, is cut back
//! to where the glass ends (`Sides::trim`).
//!
//! [`Constraints::below`]: restyle_sdk::template::Constraints::below

use restyle_sdk::template::{Orientation, Template};

use crate::frame::Frame;
use crate::raster::Rgbf;
use crate::select::{self, PointIndex};
use crate::tuning::{
    CORNER_ARM, CORNER_GAP, GLASS_BAND, GLASS_CONTRAST, GLASS_HIGH, GLASS_MATCH, GLASS_REACH,
    GLASS_SIDE,
};

/// Continues each traced line held below another to where the glass
/// above it ends (see the module's doc). Coverage is left as the first
/// trace measured it, so the choice of template does not change.
pub(crate) fn to_glass_ends(
    template: &Template,
    index: &PointIndex,
    rgb: &Rgbf,
    traced: &mut [(usize, select::Traced)],
    frame: &Frame,
) {
    let Some(down) = frame.axis(Orientation::Vertical) else {
        return;
    };
    let scale = frame.scale();
    let side = (GLASS_SIDE * scale).max(2.0);
    for (ci, t) in traced.iter_mut() {
        let c = &template.curves[*ci];
        if c.constraints.below.is_none()
            || t.coverage < crate::tuning::MIN_CURVE_COVERAGE
            || t.points.len() < 8
        {
            continue;
        }
        let Some(sides) = Sides::of(
            rgb,
            &t.points,
            down,
            side,
            (GLASS_HIGH * scale).max(2.0 * side),
        ) else {
            continue;
        };
        let arm =
            ((CORNER_ARM * scale / select::STEP).round() as usize).clamp(2, t.points.len() / 3);
        let gap = ((CORNER_GAP * scale / select::STEP).round() as usize).max(1);
        let reach = GLASS_REACH * scale;
        let band = (GLASS_BAND * scale).max(2.0);
        let axis = frame.axis(c.constraints.orientation);
        sides.trim(rgb, t, down, side, gap);
        // The rear end (the curve's last point) first, then the front.
        for at_end in [true, false] {
            let pts = &t.points;
            let (end, back) = if at_end {
                (pts[pts.len() - 1], pts[pts.len() - 1 - arm])
            } else {
                (pts[0], pts[arm])
            };
            let d = [end[0] - back[0], end[1] - back[1]];
            let n = d[0].hypot(d[1]);
            if n < 1e-9 {
                continue;
            }
            let dir = [d[0] / n, d[1] / n];
            let line = [end, [end[0] + dir[0] * reach, end[1] + dir[1] * reach]];
            let e = select::trace(index, &line, band, axis);
            let more = sides.run(rgb, &e, end, down, side, gap);
            if more.is_empty() {
                continue;
            }
            if at_end {
                t.points.extend(&more);
                t.backed.extend(std::iter::repeat_n(true, more.len()));
            } else {
                let k = more.len();
                t.points.splice(0..0, more.into_iter().rev());
                t.backed.splice(0..0, std::iter::repeat_n(true, k));
            }
        }
    }
}

/// The colours just above and just below a traced line's middle half:
/// glass and paint.
struct Sides {
    above: [f32; 3],
    below: [f32; 3],
}

impl Sides {
    /// The per-channel medians over the middle half of `pts`, `side` px
    /// either way along `down`; None where the two sides do not differ
    /// by [`GLASS_CONTRAST`] (nothing to tell glass from paint by).
    fn of(rgb: &Rgbf, pts: &[[f64; 2]], down: [f64; 2], side: f64, high: f64) -> Option<Self> {
        let mid = &pts[pts.len() / 4..(3 * pts.len() / 4).max(pts.len() / 4 + 1)];
        let median = |off: f64| {
            let mut ch: [Vec<f32>; 3] = Default::default();
            for p in mid {
                if let Some(c) = sample(rgb, [p[0] + off * down[0], p[1] + off * down[1]]) {
                    for k in 0..3 {
                        ch[k].push(c[k]);
                    }
                }
            }
            if ch[0].is_empty() {
                return None;
            }
            Some(ch.map(|mut v| {
                v.sort_by(f32::total_cmp);
                v[v.len() / 2]
            }))
        };
        let (above, below) = (median(-side)?, median(side)?);
        // A line under a band of another colour (a reflection along the
        // doors below the glass) is not the glass's edge: higher up, the
        // picture must still look like just above it.
        let high = median(-high)?;
        let contrast = dist(above, below);
        (contrast >= GLASS_CONTRAST && dist(high, above) <= GLASS_MATCH * contrast)
            .then_some(Self { above, below })
    }

    /// Whether the picture at `p` looks like the line's own two sides:
    /// above nearer the glass than the paint, below nearer the paint, and
    /// each within [`GLASS_MATCH`] of the two sides' difference of its own.
    fn holds(&self, rgb: &Rgbf, p: [f64; 2], down: [f64; 2], side: f64) -> bool {
        let at = |off: f64| sample(rgb, [p[0] + off * down[0], p[1] + off * down[1]]);
        match (at(-side), at(side)) {
            (Some(a), Some(b)) => {
                let near = GLASS_MATCH * dist(self.above, self.below);
                dist(a, self.above) < dist(a, self.below).min(near)
                    && dist(b, self.below) < dist(b, self.above).min(near)
            }
            _ => false,
        }
    }

    /// Cuts each end of `t` back to its last station that
    /// [`holds`](Self::holds) where more than `gap` stations beyond it do
    /// not and at least half of those have paint above them (the colour
    /// below the line, not the glass's): a sports car's or a sedan's belt
    /// traced on along its rear deck ends where the glass above it does.
    /// Glass of another tint (a rear door's privacy glass) is not paint,
    /// and a pillar inside the line has glass beyond it: both are kept. At
    /// most half of the line is cut.
    fn trim(&self, rgb: &Rgbf, t: &mut select::Traced, down: [f64; 2], side: f64, gap: usize) {
        // The run of stations from one end that do not hold, and how many
        // to cut there.
        let cut = |stations: &mut dyn Iterator<Item = &[f64; 2]>| {
            let run: Vec<&[f64; 2]> = stations
                .take_while(|p| !self.holds(rgb, **p, down, side))
                .collect();
            let painted = run
                .iter()
                .filter(|p| self.painted_over(rgb, ***p, down, side))
                .count();
            if run.len() > gap && 2 * painted >= run.len() {
                run.len()
            } else {
                0
            }
        };
        let n = t.points.len();
        let tail = cut(&mut t.points.iter().rev());
        let head = cut(&mut t.points.iter());
        if tail + head == 0 || 2 * (tail + head) > n {
            return;
        }
        t.points.truncate(n - tail);
        t.backed.truncate(n - tail);
        t.points.drain(..head);
        t.backed.drain(..head);
    }

    /// Whether the picture just above `p` looks like the paint below the
    /// line: nearer it than the glass, and within [`GLASS_MATCH`] of the
    /// two sides' difference.
    fn painted_over(&self, rgb: &Rgbf, p: [f64; 2], down: [f64; 2], side: f64) -> bool {
        sample(rgb, [p[0] - side * down[0], p[1] - side * down[1]]).is_some_and(|a| {
            let near = GLASS_MATCH * dist(self.above, self.below);
            dist(a, self.below) < dist(a, self.above).min(near)
        })
    }

    /// The stations of `e` (a trace of the line's continuation from
    /// `start`) that continue the line: from the start, each backed one
    /// that [`holds`](Self::holds), up to a break of more than `gap`
    /// stations; empty where `e` does not start at `start`.
    fn run(
        &self,
        rgb: &Rgbf,
        e: &select::Traced,
        start: [f64; 2],
        down: [f64; 2],
        side: f64,
        gap: usize,
    ) -> Vec<[f64; 2]> {
        let Some(first) = e.points.first() else {
            return Vec::new();
        };
        // A trace whose first edge lies farther out than a gap has no
        // edge joining it to the line.
        if crate::fit::dist(*first, start) > (gap + 1) as f64 * select::STEP {
            return Vec::new();
        }
        let (mut last, mut miss) = (None, 0);
        for (i, (p, b)) in e.points.iter().zip(&e.backed).enumerate() {
            if *b && self.holds(rgb, *p, down, side) {
                (last, miss) = (Some(i), 0);
            } else {
                miss += 1;
                if miss > gap {
                    break;
                }
            }
        }
        // Not the line's own end again.
        match last {
            Some(l) => e.points[..=l]
                .iter()
                .filter(|p| crate::fit::dist(**p, start) >= 1.0)
                .copied()
                .collect(),
            None => Vec::new(),
        }
    }
}

/// The pixel nearest `p`, None outside the raster.
fn sample(rgb: &Rgbf, p: [f64; 2]) -> Option<[f32; 3]> {
    let (x, y) = (p[0].round(), p[1].round());
    (x >= 0.0 && y >= 0.0 && x < rgb.width() as f64 && y < rgb.height() as f64)
        .then(|| rgb.get_pixel(x as u32, y as u32).0)
}

fn dist(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::select::EdgePoint;
    use image::Rgb;

    fn belt_template() -> Template {
        let curve = |label: &str, extra: &str| {
            format!(
                r#"{{"label": "{label}", "from": "a{label}", "to": "b{label}",
                    "points": [[0, 0], [0.3, 0], [0.6, 0], [1, 0]],
                    "constraints": {{"orientation": "horizontal"{extra}}}}}"#
            )
        };
        let json = format!(
            r#"{{"format": 1, "id": "com.acme.estate", "version": "1", "kind": "car",
                "anchor": {{"type": "box"}},
                "keypoints": {{"aroof": [0, 0], "broof": [1, 0], "abelt": [0, 0], "bbelt": [1, 0]}},
                "curves": [{}, {}]}}"#,
            curve("roof", ""),
            curve("belt", r#", "below": {"curve": "roof", "gap": 0.08}"#)
        );
        Template::from_json(&json, "estate.json").unwrap()
    }

    /// Pink paint with grey glass over x 60–520 above y 150, a dark pillar
    /// at x 300–306, and a crease along y 150 over the whole side, so the
    /// edge runs on past the glass at both ends.
    fn estate(glass: [f32; 3]) -> (Rgbf, PointIndex) {
        let rgb = Rgbf::from_fn(600, 300, |x, y| {
            if (80..150).contains(&y) && (300..306).contains(&x) {
                Rgb([0.15, 0.15, 0.15])
            } else if (80..150).contains(&y) && (60..520).contains(&x) {
                Rgb(glass)
            } else {
                Rgb([0.95, 0.6, 0.8])
            }
        });
        let points = (20..580)
            .map(|x| EdgePoint {
                pos: [x as f64 + 0.5, 150.0],
                tangent: [1.0, 0.0],
            })
            .collect();
        (rgb, PointIndex::new(points, 600.0, 300.0))
    }

    /// The belt's two ends after `to_glass_ends`, from a first trace over
    /// x 150–400.
    fn ends(glass: [f32; 3]) -> ([f64; 2], [f64; 2]) {
        ends_of(estate(glass), 150.0, 400.0)
    }

    /// The belt's two ends after `to_glass_ends`, from a first trace over
    /// x `x0`–`x1` on the picture and edges given.
    fn ends_of((rgb, index): (Rgbf, PointIndex), x0: f64, x1: f64) -> ([f64; 2], [f64; 2]) {
        let frame = Frame::affine([0.0, 0.0], [400.0, 0.0], [0.0, 400.0]);
        let line = |y: f64, x0: f64, x1: f64| select::Traced {
            points: (0..=50)
                .map(|k| [x0 + (x1 - x0) * k as f64 / 50.0, y])
                .collect(),
            backed: vec![true; 51],
            coverage: 1.0,
        };
        let mut traced = vec![(0, line(60.0, 40.0, 540.0)), (1, line(150.0, x0, x1))];
        to_glass_ends(&belt_template(), &index, &rgb, &mut traced, &frame);
        let p = &traced[1].1.points;
        assert_eq!(p.len(), traced[1].1.backed.len());
        assert_eq!(
            traced[1].1.coverage, 1.0,
            "the first trace's coverage is kept"
        );
        (p[0], p[p.len() - 1])
    }

    #[test]
    fn a_belt_runs_on_to_where_the_glass_above_it_ends() {
        let (front, rear) = ends([0.6, 0.62, 0.65]);
        // Across the pillar, to the glass's ends, not on along the crease.
        assert!((front[0] - 60.0).abs() <= 4.0, "{front:?}");
        assert!((rear[0] - 520.0).abs() <= 4.0, "{rear:?}");
        assert!((front[1] - 150.0).abs() < 1.0 && (rear[1] - 150.0).abs() < 1.0);
        // Glass the colour of the paint: nothing tells where it ends.
        let (front, rear) = ends([0.95, 0.6, 0.8]);
        assert_eq!((front[0], rear[0]), (150.0, 400.0));
    }

    #[test]
    fn a_belt_traced_on_under_paint_ends_where_the_glass_does() {
        let glass = [0.6, 0.62, 0.65];
        // Traced along the crease past both ends of the glass (x 60–520):
        // cut back to them.
        let (front, rear) = ends_of(estate(glass), 25.0, 575.0);
        assert!((front[0] - 60.0).abs() <= 4.0, "{front:?}");
        assert!((rear[0] - 520.0).abs() <= 4.0, "{rear:?}");
        // Darker glass over x 400–520 (a rear door's privacy glass) is
        // neither this glass nor paint: the belt runs on under it.
        let (rgb, index) = estate(glass);
        let tinted = Rgbf::from_fn(600, 300, |x, y| {
            if (80..150).contains(&y) && (400..520).contains(&x) {
                Rgb([0.2, 0.22, 0.3])
            } else {
                *rgb.get_pixel(x, y)
            }
        });
        let (_, rear) = ends_of((tinted, index), 150.0, 515.0);
        assert!((rear[0] - 515.0).abs() <= 4.0, "{rear:?}");
    }
}
