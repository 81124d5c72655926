//! Applying rules: each rule's edit is turned until its measure reaches
//! `before + amount × strength` (in the rule's direction), then held back
//! as far as the invariants ask, and the result is reported.
//!
//! The knob of every edit is one number, 0 meaning "as it was". The solver
//! scans the knob's range for where the measure crosses the wanted value,
//! narrows that down by bisection, and then, if the result breaks an
//! invariant, bisects between 0 and there for the largest knob that keeps
//! them all. So a rule always does as much of what it was asked as it can
//! without breaking the car, and says how much that was.

use restyle_sdk::joints;
use restyle_sdk::{BezierChain, Curve, Point};
use serde_json::{Value, json};

use crate::car::Car;
use crate::invariants::Baseline;
use crate::measure;
use crate::rules::{Measure, Outward, Roles, Rule};
use crate::shape;

/// One rule's effect on one curve (or joint set, or the whole car).
#[derive(Clone, Debug, PartialEq)]
pub struct Applied {
    /// The character (or proportion parameter) it came from.
    pub source: String,
    /// The row of Table 2.
    pub row: String,
    /// The curve label, or the labels for joints and proportions.
    pub label: String,
    /// What was measured.
    pub measure: Measure,
    /// The measure before.
    pub before: f64,
    /// The value asked for.
    pub wanted: f64,
    /// The measure after.
    pub after: f64,
    /// What stopped it short, if anything.
    pub limited_by: Option<String>,
}

impl Applied {
    /// The share of the asked change that was made (1 = all of it).
    pub fn reached(&self) -> f64 {
        let asked = self.wanted - self.before;
        if asked.abs() < 1e-12 {
            1.0
        } else {
            (self.after - self.before) / asked
        }
    }

    /// As JSON for `meta.semantic`.
    pub fn to_json(&self) -> Value {
        let r = |v: f64| (v * 1e4).round() / 1e4;
        let mut v = json!({
            "source": self.source,
            "row": self.row,
            "label": self.label,
            "measure": self.measure.name(),
            "unit": self.measure.unit(),
            "before": r(self.before),
            "wanted": r(self.wanted),
            "after": r(self.after),
            "reached": r(self.reached()),
        });
        if let Some(l) = &self.limited_by {
            v["limited_by"] = json!(l);
        }
        v
    }
}

/// A rule that could not act, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Skipped {
    /// The character (or parameter).
    pub source: String,
    /// The row.
    pub row: String,
    /// The label it wanted.
    pub label: String,
    /// Why it did nothing.
    pub why: String,
}

impl Skipped {
    /// As JSON for `meta.semantic.skipped`.
    pub fn to_json(&self) -> Value {
        json!({"source": self.source, "row": self.row, "label": self.label, "why": self.why})
    }
}

/// The curves being edited in one semantic step.
pub struct Editor<'a> {
    /// Current shapes (targets), in document order.
    pub shapes: Vec<BezierChain>,
    labels: Vec<String>,
    fixed: Vec<bool>,
    car: Car,
    base: Baseline,
    roles: &'a Roles,
    /// What was done.
    pub applied: Vec<Applied>,
    /// What was not.
    pub skipped: Vec<Skipped>,
}

/// The share of its length the body beyond a wheel arch may lose to a
/// shorter overhang: the stretch is linear along the band, so the map stays
/// one-to-one (a squeeze by the whole band would fold it), and the warp's
/// resampling blurs what is squeezed much further.
const MAX_SQUEEZE: f64 = 0.5;

/// Scan points of the knob's range before bisecting.
const SCAN: usize = 24;

impl<'a> Editor<'a> {
    /// Start a step on these curves.
    pub fn new(curves: &[Curve], car: Car, roles: &'a Roles) -> Self {
        let shapes = crate::car::shapes(curves);
        let names = curves
            .iter()
            .map(|c| {
                if c.label.is_empty() || c.label == c.id {
                    c.id.clone()
                } else {
                    format!("{} ({})", c.label, c.id)
                }
            })
            .collect();
        let base = Baseline::new(&shapes, names, &car);
        Editor {
            labels: curves.iter().map(|c| c.label.clone()).collect(),
            fixed: curves.iter().map(|c| c.fixed).collect(),
            shapes,
            car,
            base,
            roles,
            applied: Vec::new(),
            skipped: Vec::new(),
        }
    }

    /// The car the step reads.
    pub fn car(&self) -> &Car {
        &self.car
    }

    fn find(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label)
    }

    fn skip(&mut self, source: &str, rule: &Rule, label: &str, why: impl Into<String>) {
        self.skipped.push(Skipped {
            source: source.to_owned(),
            row: rule.row.clone(),
            label: label.to_owned(),
            why: why.into(),
        });
    }

    /// Apply one rule at `amount` (−1..1; 0 does nothing).
    pub fn apply(&mut self, source: &str, rule: &Rule, amount: f64) {
        if amount == 0.0 {
            return;
        }
        if rule.measure.per_curve() {
            for label in &rule.labels {
                self.apply_to_curve(source, rule, label, amount);
            }
        } else {
            self.apply_global(source, rule, amount);
        }
    }

    fn ground(&self, rule: &Rule) -> Option<usize> {
        let g = self.roles.ground.as_deref()?;
        if rule.labels.iter().any(|l| l == g) {
            return None;
        }
        self.find(g)
    }

    /// The measure of curve `i` in `shapes`.
    fn measure_curve(&self, rule: &Rule, i: usize, shapes: &[BezierChain]) -> Result<f64, String> {
        let c = &shapes[i];
        let need_back = || {
            self.car.back.ok_or("which end is the back is unknown (no meta.wheels, no front_tip/rear_tip key points)")
        };
        let v = match rule.measure {
            Measure::Tension => {
                measure::tension(c).ok_or("the line is straight: no bend to tense")?
            }
            Measure::Sharpness => {
                measure::sharpness(c).ok_or("the line is straight: no bend to sharpen")?
            }
            Measure::Crown => measure::crown(c).ok_or("the curve is closed: no chord")?,
            Measure::Convexity => {
                let inside = match rule.outward_from {
                    Outward::Body => self.car.centre,
                    Outward::Wheel => self
                        .car
                        .nearest_wheel(c.start().lerp(c.end(), 0.5))
                        .ok_or("convexity from a wheel needs meta.wheels")?
                        .contact(),
                };
                measure::convexity(c, inside).ok_or("the curve is closed: no chord")?
            }
            Measure::Acceleration => {
                measure::acceleration(c)
                    .ok_or("the line is straight: nothing to accelerate")?
                    .0
            }
            Measure::Roundness => {
                measure::roundness(c).ok_or("the curve is straight: no circle through it")?
            }
            Measure::Slope => measure::slope(c).ok_or("the curve has no chord")?,
            Measure::Wedge => measure::wedge(c, need_back()?).ok_or("the curve has no chord")?,
            Measure::BackTurning => {
                measure::back_turning(c, need_back()?).ok_or("the curve has no length")?
            }
            Measure::GapBelow => {
                let to = rule.to.as_deref().unwrap_or_default();
                let j = self
                    .find(to)
                    .ok_or_else(|| format!("no curve labelled `{to}` to measure the gap to"))?;
                measure::gap_below(c, &shapes[j])
                    .ok_or_else(|| format!("`{to}` does not run above this curve's top"))?
            }
            _ => unreachable!("per-curve measures only"),
        };
        Ok(v)
    }

    /// The edit of curve `i` at knob `k`.
    fn edit_curve(&self, rule: &Rule, c: &BezierChain, k: f64, aux: Aux) -> Option<BezierChain> {
        Some(match rule.measure {
            Measure::Tension | Measure::Sharpness => shape::scale_handles(c, k),
            Measure::Crown | Measure::Convexity | Measure::GapBelow => {
                shape::bulge(c, k, aux.normal?)
            }
            Measure::Acceleration => shape::slide(c, k, aux.to_end),
            Measure::Roundness => shape::toward_circle(c, k)?,
            Measure::Slope => shape::shear_top(c, k),
            Measure::Wedge => shape::rotate(c, k),
            Measure::BackTurning => shape::turn_back_handle(c, k, self.car.back?),
            _ => return None,
        })
    }

    /// The knob's range (either sign) for an edit; `chord` is the edited
    /// curve's chord length (per-curve edits).
    fn knob_range(&self, m: Measure, chord: f64) -> f64 {
        match m {
            Measure::Tension | Measure::Sharpness => 2.5f64.ln(),
            Measure::Crown | Measure::Convexity | Measure::GapBelow => 0.5,
            Measure::Acceleration => 0.3,
            Measure::Roundness | Measure::BackTurning | Measure::CurvatureJump => 1.0,
            Measure::Slope => chord,
            Measure::Wedge => 20f64.to_radians(),
            Measure::RearOverhang | Measure::FrontOverhang => {
                0.5 * self.car.wheelbase().unwrap_or(self.car.length)
            }
            Measure::RoofHeight => 0.5 * self.car.height,
        }
    }

    /// `before ± amount × strength`, held inside the measure's range; a
    /// value already past the end it is asked to move towards stays.
    fn wanted(rule: &Rule, before: f64, amount: f64) -> f64 {
        let (lo, hi) = rule.measure.bounds();
        let step = rule.direction.sign() * amount * rule.strength;
        let w = (before + step).clamp(lo, hi);
        if (w - before) * step < 0.0 { before } else { w }
    }

    fn apply_to_curve(&mut self, source: &str, rule: &Rule, label: &str, amount: f64) {
        let Some(i) = self.find(label) else {
            return self.skip(source, rule, label, format!("no curve labelled `{label}`"));
        };
        if self.fixed[i] {
            return self.skip(source, rule, label, "the curve is pinned (fixed)");
        }
        let before = match self.measure_curve(rule, i, &self.shapes) {
            Ok(v) => v,
            Err(e) => return self.skip(source, rule, label, e),
        };
        let c0 = self.shapes[i].clone();
        let aux = Aux {
            normal: match rule.measure {
                Measure::Convexity => {
                    let inside = match rule.outward_from {
                        Outward::Body => Some(self.car.centre),
                        Outward::Wheel => self
                            .car
                            .nearest_wheel(c0.start().lerp(c0.end(), 0.5))
                            .map(|w| w.contact()),
                    };
                    inside.and_then(|p| outward_normal(&c0, p))
                }
                _ => shape::bulge_normal(&c0).map(|(n, _)| n),
            },
            to_end: measure::acceleration(&c0).is_none_or(|a| a.1),
        };
        let wanted = Self::wanted(rule, before, amount);
        let kmax = self.knob_range(rule.measure, c0.start().distance(c0.end()));
        let outcome = {
            let eval = |k: f64| -> Option<(Vec<BezierChain>, f64)> {
                let edited = self.edit_curve(rule, &c0, k, aux)?;
                let mut cand = self.shapes.clone();
                cand[i] = edited;
                let mut mask = vec![false; cand.len()];
                mask[i] = true;
                let cand = self.follow(cand, &mask);
                let m = self.measure_curve(rule, i, &cand).ok()?;
                Some((cand, m))
            };
            self.solve_rule(rule, before, wanted, kmax, &eval)
        };
        self.record(source, rule, label, before, wanted, outcome);
    }

    /// Put joints back together after edits and keep pinned curves pinned.
    fn follow(&self, mut cand: Vec<BezierChain>, edited: &[bool]) -> Vec<BezierChain> {
        joints::follow_at(self.base.joints(), &self.shapes, &mut cand, edited);
        for (i, f) in self.fixed.iter().enumerate() {
            if *f {
                cand[i] = self.shapes[i].clone();
            }
        }
        cand
    }

    /// Solve a rule's knob and check it: the new shapes and what was
    /// reached, or why nothing could be done.
    fn solve_rule(
        &self,
        rule: &Rule,
        before: f64,
        wanted: f64,
        kmax: f64,
        eval: &dyn Fn(f64) -> Option<(Vec<BezierChain>, f64)>,
    ) -> Result<Solution, String> {
        if (wanted - before).abs() < 1e-12 {
            return Err("already at the end of the measure's range".into());
        }
        let max_move_px = rule.max_move / 100.0 * self.car.length;
        let ground = self.ground(rule);
        let check = |cand: &[BezierChain]| {
            let changed: Vec<bool> = cand.iter().zip(&self.shapes).map(|(a, b)| a != b).collect();
            self.base
                .check(&self.car, cand, &self.shapes, &changed, ground, max_move_px)
        };
        let sol = solve(before, wanted, kmax, eval, &check)
            .ok_or("the edit does not move this measure on this curve")?;
        if sol.knob == 0.0 {
            return Err(sol
                .limited_by
                .unwrap_or_else(|| "no change possible".into()));
        }
        Ok(sol)
    }

    #[allow(clippy::too_many_arguments)]
    fn record(
        &mut self,
        source: &str,
        rule: &Rule,
        label: &str,
        before: f64,
        wanted: f64,
        outcome: Result<Solution, String>,
    ) {
        match outcome {
            Err(why) => self.skip(source, rule, label, why),
            Ok(sol) => {
                self.shapes = sol.shapes;
                self.applied.push(Applied {
                    source: source.to_owned(),
                    row: rule.row.clone(),
                    label: label.to_owned(),
                    measure: rule.measure,
                    before,
                    wanted,
                    after: sol.measure,
                    limited_by: sol.limited_by,
                });
            }
        }
    }

    fn apply_global(&mut self, source: &str, rule: &Rule, amount: f64) {
        let label = match rule.measure {
            Measure::CurvatureJump => rule.labels.join(", "),
            m => m.name().to_owned(),
        };
        let r = match rule.measure {
            Measure::CurvatureJump => self.joint_rule(rule),
            Measure::RearOverhang | Measure::FrontOverhang => self.overhang_rule(rule),
            Measure::RoofHeight => self.roof_rule(),
            _ => unreachable!("global measures only"),
        };
        let g = match r {
            Ok(g) => g,
            Err(e) => return self.skip(source, rule, &label, e),
        };
        let before = (g.measure)(&self.shapes);
        let wanted = Self::wanted(rule, before, amount);
        let kmax = self.knob_range(rule.measure, 0.0);
        let outcome = {
            let eval = |k: f64| {
                let cand = (g.edit)(&self.shapes, k);
                let edited: Vec<bool> =
                    cand.iter().zip(&self.shapes).map(|(a, b)| a != b).collect();
                let cand = self.follow(cand, &edited);
                let m = (g.measure)(&cand);
                Some((cand, m))
            };
            self.solve_rule(rule, before, wanted, kmax, &eval)
        };
        self.record(source, rule, &label, before, wanted, outcome);
    }

    /// Soft joints: at each smooth joint between two of the rule's labels,
    /// both handles' lengths change so the curvatures on either side move
    /// towards their mean (knob 1: equal, G2).
    fn joint_rule(&self, rule: &Rule) -> Result<Global, String> {
        let mut pairs = Vec::new();
        for j in self.base.joints() {
            for (a, b) in j.smooth_pairs(&self.shapes) {
                let ok = |e: joints::End| {
                    !self.fixed[e.curve] && rule.labels.contains(&self.labels[e.curve])
                };
                if !(ok(a) && ok(b)) {
                    continue;
                }
                let a_end = a.side == joints::Side::End;
                let b_end = b.side == joints::Side::End;
                let (ka, kb) = measure::joint_curvatures(
                    &self.shapes[a.curve],
                    a_end,
                    &self.shapes[b.curve],
                    b_end,
                );
                // Handle lengths set |κ| at an end (κ ∝ 1/h²), not its sign.
                if ka * kb > 1e-14 {
                    pairs.push((a, a_end, ka, b, b_end, kb));
                }
            }
        }
        if pairs.is_empty() {
            return Err(
                "no smooth (G1) joint between these lines bends the same way on both sides".into(),
            );
        }
        let pairs2 = pairs.clone();
        Ok(Global {
            measure: Box::new(move |shapes: &[BezierChain]| {
                pairs
                    .iter()
                    .map(|(a, ae, _, b, be, _)| {
                        measure::joint_jump(&shapes[a.curve], *ae, &shapes[b.curve], *be)
                    })
                    .sum::<f64>()
                    / pairs.len() as f64
            }),
            edit: Box::new(move |shapes: &[BezierChain], s: f64| {
                let mut out = shapes.to_vec();
                for (a, ae, ka, b, be, kb) in &pairs2 {
                    let mean = 0.5 * (ka + kb);
                    for (e, at_end, k) in [(a, ae, ka), (b, be, kb)] {
                        let want = k + s * (mean - k);
                        if want * k <= 0.0 {
                            continue;
                        }
                        let f = (k / want).sqrt().clamp(0.4, 2.5);
                        out[e.curve] = shape::scale_end_handle(&out[e.curve], *at_end, f);
                    }
                }
                out
            }),
        })
    }

    /// Overhang: the body beyond the wheel arch is stretched (or squeezed)
    /// along the wheelbase line, its far end by the knob (px), the arch
    /// and everything inside the wheelbase staying.
    fn overhang_rule(&self, rule: &Rule) -> Result<Global, String> {
        let (front, rear) = self
            .car
            .wheels
            .ok_or("needs the wheels (meta.wheels, as detect writes it)")?;
        let back = self.car.back.ok_or("which end is the back is unknown")?;
        let rear_end = rule.measure == Measure::RearOverhang;
        let (w, dir) = if rear_end {
            (rear, back)
        } else {
            (front, back * -1.0)
        };
        let along = move |p: Point| (p - w.centre).x * dir.x + (p - w.centre).y * dir.y;
        // Where the stretch starts: past the arch of this wheel.
        let arch_end = self
            .roles
            .wheel_arches
            .iter()
            .filter_map(|l| self.find(l))
            .flat_map(|i| crate::car::samples(&self.shapes[i]))
            .filter(|p| p.distance(w.centre) < 3.0 * w.r)
            .map(along)
            .fold(1.25 * w.r, f64::max);
        let tip = move |shapes: &[BezierChain]| {
            shapes
                .iter()
                .flat_map(crate::car::samples)
                .map(along)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let tip0 = tip(&self.shapes);
        if tip0 <= arch_end + 1.0 {
            return Err("no curve reaches beyond the wheel arch".into());
        }
        let wb = self.car.wheelbase().unwrap_or(1.0);
        let fixed = self.fixed.clone();
        Ok(Global {
            measure: Box::new(move |shapes: &[BezierChain]| tip(shapes) / wb * 100.0),
            edit: field(fixed, move |p, k| {
                // Squeezed to at most half its length: further, the band's
                // far end would overtake its near end and the picture fold.
                let band = tip0 - arch_end;
                let k = k.max(-MAX_SQUEEZE * band);
                let t = ((along(p) - arch_end) / band).clamp(0.0, 1.0);
                p + dir * (k * t)
            }),
        })
    }

    /// Roof height: everything above the belt line's top stretched
    /// vertically, the roof's top by the knob (px).
    fn roof_rule(&self) -> Result<Global, String> {
        let roof_label = self
            .roles
            .roof
            .as_deref()
            .ok_or("the rules name no roof line")?;
        let roof = self
            .find(roof_label)
            .ok_or_else(|| format!("no curve labelled `{roof_label}`"))?;
        let top = measure::top(&self.shapes[roof]).y;
        let ground = self.car.ground_y;
        let base = self
            .roles
            .belt
            .as_deref()
            .and_then(|b| self.find(b))
            .map(|b| {
                self.shapes[b]
                    .points()
                    .iter()
                    .map(|p| p.y)
                    .fold(f64::INFINITY, f64::min)
            })
            .filter(|y| *y > top + 1.0)
            .unwrap_or(0.5 * (top + ground));
        if base <= top + 1.0 {
            return Err("the roof is not above the belt line".into());
        }
        let height = self.car.height;
        let fixed = self.fixed.clone();
        Ok(Global {
            measure: Box::new(move |shapes: &[BezierChain]| {
                (ground - measure::top(&shapes[roof]).y) / height * 100.0
            }),
            edit: field(fixed, move |p, k| {
                let t = ((base - p.y) / (base - top)).clamp(0.0, 1.0);
                Point::new(p.x, p.y - k * t)
            }),
        })
    }
}

/// What a per-curve edit needs besides its knob.
#[derive(Clone, Copy)]
struct Aux {
    /// The direction a bulge pushes.
    normal: Option<Point>,
    /// Acceleration gathers the bend towards the chain's end.
    to_end: bool,
}

/// An edit of all curves at once with its measure.
struct Global {
    measure: Box<MeasureAll>,
    edit: Box<EditAll>,
}

/// An edit that moves every control point of every curve not pinned by a
/// displacement field (continuous, so curves that met still meet).
fn field(fixed: Vec<bool>, f: impl Fn(Point, f64) -> Point + 'static) -> Box<EditAll> {
    Box::new(move |shapes: &[BezierChain], k: f64| {
        shapes
            .iter()
            .zip(&fixed)
            .map(|(c, pinned)| {
                let mut c = c.clone();
                if !pinned {
                    for p in c.points_mut() {
                        *p = f(*p, k);
                    }
                }
                c
            })
            .collect()
    })
}

/// A measure of all shapes.
type MeasureAll = dyn Fn(&[BezierChain]) -> f64;
/// An edit of all shapes by a knob.
type EditAll = dyn Fn(&[BezierChain], f64) -> Vec<BezierChain>;

/// The chord normal pointing away from `inside`, seen from the chord's middle.
fn outward_normal(c: &BezierChain, inside: Point) -> Option<Point> {
    let (a, b) = (c.start(), c.end());
    let len = a.distance(b);
    if len < 1e-6 {
        return None;
    }
    let u = (b - a) * (1.0 / len);
    let n = Point::new(-u.y, u.x);
    let d = a.lerp(b, 0.5) - inside;
    Some(if d.x * n.x + d.y * n.y < 0.0 {
        n * -1.0
    } else {
        n
    })
}

/// A solved knob.
struct Solution {
    knob: f64,
    shapes: Vec<BezierChain>,
    measure: f64,
    limited_by: Option<String>,
}

/// Find the knob that brings the measure from `before` to `wanted`, then
/// back it off until `check` passes. `None` when the edit does not move
/// the measure towards `wanted` either way.
fn solve(
    before: f64,
    wanted: f64,
    kmax: f64,
    eval: &dyn Fn(f64) -> Option<(Vec<BezierChain>, f64)>,
    check: &dyn Fn(&[BezierChain]) -> Result<(), String>,
) -> Option<Solution> {
    let gap = |m: f64| (m - wanted).abs();
    // Which sign of the knob moves the measure towards `wanted`.
    let probe = kmax * 1e-3;
    let toward = |k: f64| eval(k).map(|(_, m)| gap(m)).unwrap_or(f64::INFINITY);
    let (gp, gn) = (toward(probe), toward(-probe));
    let g0 = gap(before);
    let sign = if gp < g0 && gp <= gn {
        1.0
    } else if gn < g0 {
        -1.0
    } else {
        return None;
    };
    let side = |m: f64| (m - wanted).signum() == (before - wanted).signum();
    // Scan for the first crossing of `wanted`.
    let (mut lo, mut hi) = (0.0, None);
    let mut best = (0.0, g0);
    for s in 1..=SCAN {
        let k = sign * kmax * s as f64 / SCAN as f64;
        let Some((_, m)) = eval(k) else { break };
        if gap(m) < best.1 {
            best = (k, gap(m));
        }
        if !side(m) {
            hi = Some(k);
            break;
        }
        lo = k;
    }
    let mut limited_by = None;
    let mut k = match hi {
        Some(mut h) => {
            for _ in 0..40 {
                let mid = 0.5 * (lo + h);
                match eval(mid) {
                    Some((_, m)) if side(m) => lo = mid,
                    Some(_) => h = mid,
                    None => h = mid,
                }
            }
            // The side that lands nearer the wanted value.
            let near = |k: f64| eval(k).map(|(_, m)| gap(m)).unwrap_or(f64::INFINITY);
            if near(h) < near(lo) { h } else { lo }
        }
        None => {
            limited_by = Some("the edit's range ends before the wanted value".to_owned());
            best.0
        }
    };
    let (mut shapes, mut m) = eval(k)?;
    if let Err(e) = check(&shapes) {
        limited_by = Some(e);
        let (mut ok, mut bad) = (0.0, k);
        for _ in 0..14 {
            let mid = 0.5 * (ok + bad);
            match eval(mid) {
                Some((s, _)) if check(&s).is_ok() => ok = mid,
                _ => bad = mid,
            }
        }
        k = ok;
        if k == 0.0 {
            return Some(Solution {
                knob: 0.0,
                shapes: Vec::new(),
                measure: before,
                limited_by,
            });
        }
        (shapes, m) = eval(k)?;
        // Held back so far that the measure went the other way (edits are
        // not all monotone near 0): better nothing.
        if (m - before) * (wanted - before) <= 0.0 {
            return Some(Solution {
                knob: 0.0,
                shapes: Vec::new(),
                measure: before,
                limited_by,
            });
        }
    }
    Some(Solution {
        knob: k,
        shapes,
        measure: m,
        limited_by,
    })
}
