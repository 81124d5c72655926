//! Parametric side views: a vehicle (or a non-vehicle) as closed outlines,
//! windows, wheels and details in *body units* — wheelbase 1, front wheel
//! centre at (0, 0), rear at (1, 0), y down, front on the left — with the
//! ground truth's key points and lines taken from the same curves that are
//! drawn, so the truth is exact by construction.

use super::rng::Rng;

pub type P = [f64; 2];

/// A wheel: centre, tyre radius, rim radius, spokes.
#[derive(Clone, Copy, Debug)]
pub struct Wheel {
    pub c: P,
    pub r: f64,
    pub rim: f64,
    pub spokes: usize,
}

/// One drawn shape with its fill role.
#[derive(Clone, Debug)]
pub enum Shape {
    /// The body's closed outline (paint).
    Body(Vec<P>),
    /// Glass (closed).
    Glass(Vec<P>),
    /// A darker panel or trim (closed): bumpers, lights, the lorry's box.
    Panel(Vec<P>, [u8; 3]),
    /// A thin line on the body (door cuts, handles).
    Line(Vec<P>),
    /// The dark wheel well inside an arch (not drawn in line drawings).
    Well(Vec<P>),
}

/// Everything drawn and the truth about it, in body units.
#[derive(Clone, Debug, Default)]
pub struct Body {
    pub shapes: Vec<Shape>,
    /// Wheels, front to rear, all axles.
    pub wheels: Vec<Wheel>,
    /// Ground line (tyre bottoms).
    pub ground: f64,
    pub keypoints: Vec<(&'static str, P)>,
    pub polylines: Vec<(&'static str, Vec<P>)>,
    /// What the ground truth's `eval` says: full, wheels or negative.
    pub eval: &'static str,
}

impl Body {
    /// Bounding box of every drawn point: x0, y0, x1, y1.
    pub fn bounds(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut add = |p: P| {
            b[0] = b[0].min(p[0]);
            b[1] = b[1].min(p[1]);
            b[2] = b[2].max(p[0]);
            b[3] = b[3].max(p[1]);
        };
        for s in &self.shapes {
            let (Shape::Body(v)
            | Shape::Glass(v)
            | Shape::Panel(v, _)
            | Shape::Line(v)
            | Shape::Well(v)) = s;
            v.iter().copied().for_each(&mut add);
        }
        for w in &self.wheels {
            add([w.c[0] - w.r, w.c[1] - w.r]);
            add([w.c[0] + w.r, w.c[1] + w.r]);
        }
        b
    }
}

/// A cubic from `a` to `b` with handles `ha`, `hb` (absolute points),
/// sampled with `n` steps (both ends included).
fn cubic(a: P, ha: P, hb: P, b: P, n: usize) -> Vec<P> {
    (0..=n)
        .map(|k| {
            let t = k as f64 / n as f64;
            let s = 1.0 - t;
            let (w0, w1, w2, w3) = (s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t);
            [
                w0 * a[0] + w1 * ha[0] + w2 * hb[0] + w3 * b[0],
                w0 * a[1] + w1 * ha[1] + w2 * hb[1] + w3 * b[1],
            ]
        })
        .collect()
}

fn lerp(a: P, b: P, t: f64) -> P {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]
}

/// A cubic whose handles sit a third of the way along, bowed by `bow`
/// (× the chord, positive = up on screen for a left-to-right curve).
fn bowed(a: P, b: P, bow: f64, n: usize) -> Vec<P> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let nrm = [d[1], -d[0]];
    let ha = lerp(a, b, 1.0 / 3.0);
    let hb = lerp(a, b, 2.0 / 3.0);
    let off = |p: P| [p[0] + nrm[0] * bow, p[1] + nrm[1] * bow];
    cubic(a, off(ha), off(hb), b, n)
}

/// Join point runs, dropping each run's first point after the first run.
fn join(runs: &[Vec<P>]) -> Vec<P> {
    let mut out: Vec<P> = Vec::new();
    for r in runs {
        let skip = usize::from(!out.is_empty());
        out.extend(r.iter().skip(skip));
    }
    out
}

/// Points on a circle from angle `a0` to `a1` (radians, screen: y down).
fn arc(c: P, r: f64, a0: f64, a1: f64, n: usize) -> Vec<P> {
    (0..=n)
        .map(|k| {
            let a = a0 + (a1 - a0) * k as f64 / n as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin()]
        })
        .collect()
}

/// The lower outline from the rear bumper's foot to the front's: the
/// bumpers' feet at `low`, the sill at `rocker`, a round arch of radius
/// `ra` over every wheel. Returns it with the rocker's two ends.
fn underside(
    front_x: f64,
    rear_x: f64,
    low: f64,
    rocker: f64,
    wheels: &[Wheel],
    ra: f64,
) -> (Vec<P>, P, P, Vec<Shape>) {
    use std::f64::consts::PI;
    let yl = rocker.clamp(-0.9 * ra, 0.9 * ra);
    let h = (ra * ra - yl * yl).sqrt();
    let a = yl.atan2(h);
    let last = wheels.len() - 1;
    let mut out = vec![[rear_x, low]];
    let wells = wheels
        .iter()
        .map(|w| Shape::Well(arc([w.c[0], 0.0], ra * 0.995, a, -PI - a, 40)))
        .collect();
    for (k, w) in wheels.iter().enumerate().rev() {
        if k == last {
            out.push([w.c[0] + h, low]);
        }
        // From the right end over the top (angle −π/2, y down) to the left.
        out.extend(arc([w.c[0], 0.0], ra, a, -PI - a, 40));
        if k == 0 {
            out.push([w.c[0] - h, low]);
        }
    }
    out.push([front_x, low]);
    let rocker_front = [wheels[0].c[0] + h, yl];
    let rocker_rear = [wheels[last].c[0] - h, yl];
    (out, rocker_front, rocker_rear, wells)
}

/// Proportions of a car-like body, body units.
struct Car {
    r: f64,
    arch: f64,
    fo: f64,
    ro: f64,
    low: f64,
    rocker: f64,
    front_tip_y: f64,
    rear_tip_y: f64,
    hood_y: f64,
    ws: P,
    roof_front: P,
    roof_rear: P,
    roof_bow: f64,
    belt_front: P,
    belt_rear: P,
    /// Where the rear ends: (tail top, rear tip) shape.
    rear: Rear,
}

enum Rear {
    /// Sloping hatch from the roof to the tail top.
    Hatch(P),
    /// A rear window down to a boot deck, then the deck to the tail.
    Notch { deck_front: P, tail: P },
    /// Nearly vertical tail from the roof's end.
    Square(P),
    /// Cab back down to the bed rail, the bed to the tail.
    Bed { rail: P, tail: P },
}

fn car_body(kind: &'static str, rng: &mut Rng) -> Body {
    let u = |rng: &mut Rng, a: f64, b: f64| rng.range(a, b);
    let r = match kind {
        "suv" | "pickup" => u(rng, 0.12, 0.16),
        "van" => u(rng, 0.09, 0.115),
        "sports" => u(rng, 0.11, 0.14),
        "cartoon" => u(rng, 0.14, 0.22),
        _ => u(rng, 0.10, 0.13),
    };
    let arch = r * u(rng, 1.1, 1.25);
    let fo = match kind {
        "van" => u(rng, 0.15, 0.25),
        "cartoon" => u(rng, 0.2, 0.3),
        _ => u(rng, 0.22, 0.32),
    };
    let ro = match kind {
        "hatchback" | "cartoon" => u(rng, 0.18, 0.26),
        "pickup" => u(rng, 0.28, 0.4),
        _ => u(rng, 0.24, 0.34),
    };
    let rocker = match kind {
        "suv" | "pickup" => u(rng, -0.05, 0.0),
        "sports" => u(rng, 0.0, 0.05),
        _ => u(rng, -0.02, 0.04),
    };
    let low = rocker + u(rng, 0.0, 0.04);
    let front_tip_y = u(rng, -0.12, -0.05) + rocker.min(0.0);
    let rear_tip_y = u(rng, -0.14, -0.06) + rocker.min(0.0);
    let (hood_y, roof_y) = match kind {
        "sports" => (u(rng, -0.16, -0.13), u(rng, -0.38, -0.32)),
        "suv" => (u(rng, -0.26, -0.22), u(rng, -0.6, -0.52)),
        "pickup" => (u(rng, -0.27, -0.23), u(rng, -0.6, -0.52)),
        "van" => (u(rng, -0.25, -0.2), u(rng, -0.78, -0.62)),
        "cartoon" => (u(rng, -0.24, -0.18), u(rng, -0.62, -0.48)),
        _ => (u(rng, -0.22, -0.17), u(rng, -0.5, -0.42)),
    };
    let ws = match kind {
        "van" => [u(rng, -0.12, -0.04), hood_y - u(rng, 0.03, 0.06)],
        "sports" => [u(rng, 0.2, 0.3), hood_y - u(rng, 0.03, 0.06)],
        _ => [u(rng, 0.05, 0.22), hood_y - u(rng, 0.03, 0.08)],
    };
    let rake = match kind {
        "van" => u(rng, 0.1, 0.2),
        "sports" => u(rng, 0.3, 0.4),
        _ => u(rng, 0.2, 0.32),
    };
    let roof_front = [ws[0] + rake, roof_y];
    let roof_end = match kind {
        "estate" | "suv" => 1.0 + ro - u(rng, 0.06, 0.12),
        "van" => 1.0 + ro - u(rng, 0.02, 0.06),
        // From the roof's front, not absolute: the roof front (windshield
        // base plus rake) reaches 0.54 on a pickup and 0.7 on a sports
        // car, and an absolute end drew roofs of length zero or less (a
        // median 4 % of the car's length, against 18-33 % on the real set).
        "pickup" => roof_front[0] + u(rng, 0.18, 0.32),
        "sports" => roof_front[0] + u(rng, 0.15, 0.28),
        "sedan" => u(rng, 0.72, 0.85),
        _ => u(rng, 0.8, 0.95),
    };
    let roof_rear = [roof_end, roof_y + u(rng, 0.0, 0.03)];
    let belt_y = ws[1] + u(rng, 0.0, 0.03);
    let belt_front = [ws[0] + u(rng, 0.04, 0.09), belt_y];
    let belt_rear = match kind {
        "pickup" => [roof_end - u(rng, 0.02, 0.04), belt_y - u(rng, 0.0, 0.02)],
        "estate" | "suv" | "van" => [roof_end - u(rng, 0.03, 0.08), belt_y - u(rng, 0.0, 0.03)],
        _ => [roof_end + u(rng, 0.02, 0.08), belt_y - u(rng, 0.01, 0.04)],
    };
    let rear = match kind {
        "sedan" => {
            let deck_y = belt_rear[1] - u(rng, 0.0, 0.04);
            Rear::Notch {
                deck_front: [roof_end + u(rng, 0.12, 0.2), deck_y],
                tail: [1.0 + ro - u(rng, 0.01, 0.04), deck_y + u(rng, 0.0, 0.03)],
            }
        }
        "sports" => Rear::Hatch([
            1.0 + ro - u(rng, 0.02, 0.05),
            belt_rear[1] + u(rng, -0.02, 0.02),
        ]),
        "estate" | "suv" | "van" => {
            Rear::Square([1.0 + ro - u(rng, 0.0, 0.03), roof_y + u(rng, 0.1, 0.2)])
        }
        "pickup" => Rear::Bed {
            rail: [
                roof_end + u(rng, 0.02, 0.05),
                belt_rear[1] + u(rng, -0.01, 0.02),
            ],
            tail: [1.0 + ro, belt_rear[1] + u(rng, -0.01, 0.03)],
        },
        _ => Rear::Hatch([1.0 + ro - u(rng, 0.02, 0.06), u(rng, -0.32, -0.24)]),
    };
    let car = Car {
        r,
        arch,
        fo,
        ro,
        low,
        rocker,
        front_tip_y,
        rear_tip_y,
        hood_y,
        ws,
        roof_front,
        roof_rear,
        roof_bow: u(rng, 0.0, 0.05),
        belt_front,
        belt_rear,
        rear,
    };
    build_car(kind, &car, rng)
}

fn wheel(c: P, r: f64, rng: &mut Rng) -> Wheel {
    Wheel {
        c,
        r,
        rim: r * rng.range(0.55, 0.75),
        spokes: *rng.pick(&[0, 3, 5, 5, 6, 8, 10]),
    }
}

fn build_car(kind: &'static str, c: &Car, rng: &mut Rng) -> Body {
    let front_x = -c.fo;
    let rear_x = 1.0 + c.ro;
    let hood_front = [front_x + 0.03, c.hood_y];
    let front_tip = [front_x, c.front_tip_y];
    let front_foot = [front_x + 0.02, c.low];
    // Upper outline, front foot to rear foot.
    let nose = cubic(
        front_foot,
        [front_x - 0.005, c.low - 0.03],
        [front_x, c.front_tip_y + 0.02],
        front_tip,
        12,
    );
    let nose_up = cubic(
        front_tip,
        [front_x, c.front_tip_y - 0.04],
        [front_x + 0.0, c.hood_y + 0.02],
        hood_front,
        12,
    );
    let hood = bowed(hood_front, c.ws, 0.04, 24);
    let wind = bowed(c.ws, c.roof_front, 0.03, 24);
    let roof = bowed(c.roof_front, c.roof_rear, c.roof_bow, 40);
    let (rear_part, tail_top): (Vec<P>, P) = match c.rear {
        Rear::Hatch(t) => (bowed(c.roof_rear, t, 0.06, 24), t),
        Rear::Notch { deck_front, tail } => (
            join(&[
                bowed(c.roof_rear, deck_front, 0.06, 20),
                bowed(deck_front, tail, 0.01, 16),
            ]),
            tail,
        ),
        Rear::Square(t) => (bowed(c.roof_rear, t, 0.08, 16), t),
        Rear::Bed { rail, tail } => (
            join(&[
                vec![c.roof_rear, [rail[0] - 0.01, c.roof_rear[1] + 0.02]],
                bowed([rail[0] - 0.01, c.roof_rear[1] + 0.02], rail, 0.0, 12),
                bowed(rail, tail, 0.0, 20),
            ]),
            tail,
        ),
    };
    let rear_tip = [rear_x, c.rear_tip_y];
    let rear_foot = [rear_x - 0.02, c.low];
    let tail_down = cubic(
        tail_top,
        [rear_x, tail_top[1] + 0.03],
        [rear_x, c.rear_tip_y - 0.03],
        rear_tip,
        12,
    );
    let tail_foot = cubic(
        rear_tip,
        [rear_x, c.rear_tip_y + 0.04],
        [rear_x - 0.01, c.low - 0.02],
        rear_foot,
        12,
    );
    let top = join(&[
        nose,
        nose_up,
        hood,
        wind,
        roof.clone(),
        rear_part,
        tail_down,
        tail_foot,
    ]);
    let wheels = vec![wheel([0.0, 0.0], c.r, rng), wheel([1.0, 0.0], c.r, rng)];
    let (under, rocker_front, rocker_rear, wells) = underside(
        front_foot[0],
        rear_foot[0],
        c.low,
        c.rocker,
        &wheels,
        c.arch,
    );
    let mut outline = top.clone();
    outline.extend(under.iter().skip(1));
    // Silhouette top: the front tip to the rear tip along the upper outline.
    let i0 = top.iter().position(|p| *p == front_tip).unwrap_or(0);
    let i1 = top
        .iter()
        .rposition(|p| *p == rear_tip)
        .unwrap_or(top.len() - 1);
    let silhouette: Vec<P> = top[i0..=i1].to_vec();
    // Glass: the belt below, the pillars inset from the outline.
    let t = rng.range(0.02, 0.035);
    let belt = bowed(c.belt_front, c.belt_rear, rng.range(-0.01, 0.01), 24);
    let a_pillar_top = [c.roof_front[0] + t * 0.6, c.roof_front[1] + t];
    let c_pillar_top = [c.roof_rear[0] - t * 1.4, c.roof_rear[1] + t];
    let mut glass = belt.clone();
    glass.extend(
        bowed(c.belt_rear, c_pillar_top, 0.02, 8)
            .into_iter()
            .skip(1),
    );
    glass.extend(
        bowed(c_pillar_top, a_pillar_top, -c.roof_bow, 24)
            .into_iter()
            .skip(1),
    );
    glass.extend(
        bowed(a_pillar_top, c.belt_front, 0.0, 8)
            .into_iter()
            .skip(1),
    );
    let mut shapes = wells;
    shapes.extend([Shape::Body(outline), Shape::Glass(glass)]);
    // A B-pillar splits the glass (not on a coupé-ish sports car).
    if kind != "sports" || rng.chance(0.3) {
        let bx = lerp(c.belt_front, c.belt_rear, rng.range(0.42, 0.55))[0];
        let w = rng.range(0.012, 0.03);
        let yb = lerp(c.belt_front, c.belt_rear, 0.5)[1] + 0.005;
        shapes.push(Shape::Panel(
            vec![
                [bx, yb],
                [bx + w, yb],
                [bx + w * 0.6, c.roof_front[1] + t * 0.5],
                [bx - w * 0.2, c.roof_front[1] + t * 0.5],
            ],
            [30, 30, 34],
        ));
        // Door cut below it.
        shapes.push(Shape::Line(vec![
            [bx + w * 0.5, yb + 0.01],
            [bx + w * 0.5 + 0.01, c.rocker - 0.02],
        ]));
    }
    // Lights and a bumper strip.
    let hl = [front_x + 0.01, c.front_tip_y - 0.07];
    shapes.push(Shape::Panel(
        vec![
            hl,
            [hl[0] + 0.07, hl[1] - 0.005],
            [hl[0] + 0.065, hl[1] + 0.03],
            [hl[0] + 0.005, hl[1] + 0.035],
        ],
        [235, 235, 210],
    ));
    let tl = [rear_x - 0.05, c.rear_tip_y - 0.08];
    shapes.push(Shape::Panel(
        vec![
            tl,
            [tl[0] + 0.045, tl[1]],
            [tl[0] + 0.045, tl[1] + 0.05],
            [tl[0], tl[1] + 0.05],
        ],
        [170, 20, 20],
    ));
    if rng.chance(0.6) {
        shapes.push(Shape::Line(vec![
            [front_x + 0.05, c.front_tip_y + 0.04],
            [0.0 - c.arch - 0.01, c.front_tip_y + 0.04],
        ]));
    }
    let keypoints = vec![
        ("front_tip", front_tip),
        ("rear_tip", rear_tip),
        ("windshield_base", c.ws),
        ("roof_front", c.roof_front),
        ("roof_rear", c.roof_rear),
        (
            "roof_top",
            *roof
                .iter()
                .min_by(|a, b| a[1].total_cmp(&b[1]))
                .expect("points"),
        ),
        ("belt_front", c.belt_front),
        ("belt_rear", c.belt_rear),
        ("rocker_front", rocker_front),
        ("rocker_rear", rocker_rear),
        ("arch_top_front", [0.0, -c.arch]),
        ("arch_top_rear", [1.0, -c.arch]),
    ];
    Body {
        shapes,
        ground: c.r,
        keypoints,
        polylines: vec![
            ("roof_line", roof),
            ("belt_line", belt),
            ("rocker_line", vec![rocker_front, rocker_rear]),
            ("silhouette_top", silhouette),
        ],
        wheels,
        eval: "full",
    }
}

/// A bus: a long rounded box on two axles, a band of windows.
fn bus(rng: &mut Rng) -> Body {
    let r = rng.range(0.075, 0.095);
    let arch = r * rng.range(1.08, 1.2);
    let (fo, ro) = (rng.range(0.2, 0.32), rng.range(0.28, 0.45));
    let rocker = rng.range(-0.03, 0.0);
    let roof_y = rng.range(-0.5, -0.42);
    let (fx, rx) = (-fo, 1.0 + ro);
    let round = rng.range(0.02, 0.05);
    let front_tip = [fx, rng.range(-0.12, -0.06)];
    let rear_tip = [rx, rng.range(-0.12, -0.06)];
    let roof_front = [fx + round + rng.range(0.02, 0.06), roof_y];
    let roof_rear = [rx - round - 0.01, roof_y];
    let ws = [fx + rng.range(0.0, 0.02), rng.range(-0.2, -0.14)];
    let nose = join(&[
        vec![[fx + 0.01, rocker], front_tip, ws],
        bowed(ws, roof_front, 0.04, 16),
    ]);
    let roof = bowed(roof_front, roof_rear, 0.0, 40);
    let tail = join(&[
        bowed(roof_rear, [rx, roof_y + round + 0.02], 0.05, 8),
        vec![rear_tip, [rx - 0.01, rocker]],
    ]);
    let top = join(&[nose, roof.clone(), tail]);
    let wheels = vec![wheel([0.0, 0.0], r, rng), wheel([1.0, 0.0], r, rng)];
    let (under, rocker_front, rocker_rear, wells) =
        underside(fx + 0.01, rx - 0.01, rocker, rocker, &wheels, arch);
    let mut outline = top.clone();
    outline.extend(under.iter().skip(1));
    let belt_y = rng.range(-0.26, -0.2);
    let belt_front = [ws[0] + 0.06, belt_y];
    let belt_rear = [rx - rng.range(0.04, 0.08), belt_y];
    let belt = bowed(belt_front, belt_rear, 0.0, 30);
    let top_y = roof_y + rng.range(0.04, 0.07);
    let mut glass = belt.clone();
    glass.extend([[belt_rear[0], top_y], [belt_front[0], top_y]]);
    let mut shapes = wells;
    shapes.extend([Shape::Body(outline), Shape::Glass(glass)]);
    let n = rng.below(5) + 4;
    for k in 1..n {
        let x = belt_front[0] + (belt_rear[0] - belt_front[0]) * k as f64 / n as f64;
        shapes.push(Shape::Panel(
            vec![
                [x, belt_y],
                [x + 0.012, belt_y],
                [x + 0.012, top_y],
                [x, top_y],
            ],
            [40, 40, 40],
        ));
    }
    let silhouette = join(&[
        vec![front_tip, ws],
        bowed(ws, roof_front, 0.04, 16),
        roof.clone(),
        bowed(roof_rear, [rx, roof_y + round + 0.02], 0.05, 8),
        vec![rear_tip],
    ]);
    Body {
        shapes,
        ground: r,
        keypoints: vec![
            ("front_tip", front_tip),
            ("rear_tip", rear_tip),
            ("roof_front", roof_front),
            ("roof_rear", roof_rear),
            ("belt_front", belt_front),
            ("belt_rear", belt_rear),
            ("rocker_front", rocker_front),
            ("rocker_rear", rocker_rear),
            ("arch_top_front", [0.0, -arch]),
            ("arch_top_rear", [1.0, -arch]),
        ],
        polylines: vec![
            ("roof_line", roof),
            ("belt_line", belt),
            ("rocker_line", vec![rocker_front, rocker_rear]),
            ("silhouette_top", silhouette),
        ],
        wheels,
        eval: "full",
    }
}

/// A lorry or fire truck: a cab on the front axle, a box or tank behind,
/// three or four axles. The truth names the front and the rearmost axle;
/// lines are not scored (a cab and a box have no one roof line).
fn lorry(kind: &'static str, rng: &mut Rng) -> Body {
    let r = rng.range(0.085, 0.12);
    let (fo, ro) = (rng.range(0.18, 0.28), rng.range(0.12, 0.3));
    let (fx, rx) = (-fo, 1.0 + ro);
    let low = rng.range(-0.04, 0.0);
    let cab_back = rng.range(0.16, 0.3);
    let cab_top = rng.range(-0.62, -0.48);
    let box_top = cab_top + rng.range(-0.1, 0.08);
    let box_bottom = rng.range(-0.14, -0.08);
    let ws_top = [fx + 0.06, cab_top + 0.02];
    let front_tip = [fx, rng.range(-0.2, -0.1)];
    let cab = vec![
        [fx + 0.01, low],
        front_tip,
        [fx + 0.01, -0.3],
        ws_top,
        [cab_back - 0.02, cab_top],
        [cab_back, cab_top + 0.03],
        [cab_back, low],
        [fx + 0.01, low],
    ];
    let mut wheels = vec![wheel([0.0, 0.0], r, rng)];
    let extra = if rng.chance(0.5) { 1 } else { 2 };
    for k in 0..extra {
        wheels.push(wheel(
            [1.0 - (extra - k) as f64 * rng.range(0.24, 0.3), 0.0],
            r,
            rng,
        ));
    }
    wheels.push(wheel([1.0, 0.0], r, rng));
    let box_front = cab_back + rng.range(0.02, 0.05);
    let colour = if kind == "fire-truck" {
        [200, 20, 20]
    } else {
        *rng.pick(&[[230, 230, 230], [60, 90, 160], [200, 200, 60]])
    };
    let mut shapes = vec![
        Shape::Body(cab),
        Shape::Glass(vec![
            [fx + 0.035, -0.32],
            ws_top,
            [cab_back - 0.05, cab_top + 0.04],
            [cab_back - 0.05, -0.3],
        ]),
        Shape::Panel(
            vec![
                [box_front, box_top],
                [rx, box_top],
                [rx, box_bottom],
                [box_front, box_bottom],
            ],
            colour,
        ),
        Shape::Panel(
            vec![
                [box_front - 0.02, box_bottom],
                [rx, box_bottom],
                [rx, low + 0.01],
                [box_front - 0.02, low + 0.01],
            ],
            [50, 50, 50],
        ),
    ];
    if kind == "fire-truck" {
        shapes.push(Shape::Panel(
            vec![
                [box_front, box_top - 0.03],
                [rx - 0.05, box_top - 0.03],
                [rx - 0.05, box_top - 0.01],
                [box_front, box_top - 0.01],
            ],
            [190, 190, 190],
        ));
        for k in 0..6 {
            let x = box_front + 0.05 + k as f64 * 0.1;
            shapes.push(Shape::Line(vec![
                [x, box_top + 0.05],
                [x, box_bottom - 0.03],
            ]));
        }
    }
    Body {
        shapes,
        ground: r,
        keypoints: vec![
            ("front_tip", front_tip),
            ("rear_tip", [rx, (box_top + box_bottom) / 2.0]),
        ],
        polylines: vec![],
        wheels,
        eval: "wheels",
    }
}

/// A motorcycle: two wheels (the front one may be smaller), a frame and
/// tank between them, a rider sometimes. Wheels only are scored.
fn motorcycle(rng: &mut Rng) -> Body {
    let r = rng.range(0.2, 0.26);
    let rf = r * rng.range(0.9, 1.05);
    let lift = rf - r;
    let front = wheel([0.0, -lift], rf, rng);
    let rear = wheel([1.0, 0.0], r, rng);
    let tank = vec![[0.3, -0.45], [0.6, -0.5], [0.7, -0.38], [0.35, -0.3]];
    let seat = vec![[0.6, -0.45], [0.95, -0.42], [0.95, -0.37], [0.62, -0.38]];
    let engine = vec![[0.35, -0.28], [0.65, -0.3], [0.62, -0.05], [0.4, -0.05]];
    let mut shapes = vec![
        Shape::Body(tank),
        Shape::Panel(seat, [25, 25, 25]),
        Shape::Panel(engine, [120, 120, 125]),
        Shape::Line(vec![[0.0, -lift], [0.22, -0.62]]),
        Shape::Line(vec![[1.0, 0.0], [0.62, -0.15]]),
        Shape::Line(vec![[0.22, -0.62], [0.15, -0.7]]),
    ];
    if rng.chance(0.4) {
        shapes.push(Shape::Panel(
            vec![[0.55, -0.45], [0.75, -0.5], [0.7, -1.0], [0.5, -0.95]],
            [40, 50, 90],
        ));
    }
    Body {
        shapes,
        ground: r,
        keypoints: vec![("front_tip", [-rf, -lift]), ("rear_tip", [1.0 + r, 0.0])],
        polylines: vec![],
        wheels: vec![front, rear],
        eval: "wheels",
    }
}

/// Products that are not vehicles: a bottle, a box on feet, a clock, a
/// lamp; `decoy` gives them two round parts low down side by side (a
/// speaker's woofers, a pram-like cart's rollers are vehicles enough —
/// these are not: their circles are too small and too close).
fn non_vehicle(decoy: bool, rng: &mut Rng) -> Body {
    let mut shapes = Vec::new();
    let mut wheels = Vec::new();
    match rng.below(4) {
        0 => {
            // Bottle.
            let w = rng.range(0.15, 0.3);
            shapes.push(Shape::Body(join(&[
                vec![[0.5 - w, 0.0], [0.5 - w, -0.8]],
                bowed([0.5 - w, -0.8], [0.45, -1.0], -0.1, 8),
                vec![[0.45, -1.2], [0.55, -1.2], [0.55, -1.0]],
                bowed([0.55, -1.0], [0.5 + w, -0.8], -0.1, 8),
                vec![[0.5 + w, 0.0]],
            ])));
        }
        1 => {
            // Cabinet.
            shapes.push(Shape::Body(vec![
                [0.0, -0.05],
                [0.0, -0.6],
                [1.0, -0.6],
                [1.0, -0.05],
            ]));
            shapes.push(Shape::Line(vec![[0.5, -0.58], [0.5, -0.07]]));
        }
        2 => {
            // Clock face.
            shapes.push(Shape::Body(arc(
                [0.5, -0.4],
                0.4,
                0.0,
                std::f64::consts::TAU,
                64,
            )));
            shapes.push(Shape::Line(vec![[0.5, -0.4], [0.5, -0.7]]));
            shapes.push(Shape::Line(vec![[0.5, -0.4], [0.7, -0.4]]));
        }
        _ => {
            // Lamp.
            shapes.push(Shape::Body(vec![
                [0.2, -0.9],
                [0.8, -0.9],
                [0.65, -1.3],
                [0.35, -1.3],
            ]));
            shapes.push(Shape::Panel(
                vec![[0.47, -0.9], [0.53, -0.9], [0.53, -0.05], [0.47, -0.05]],
                [80, 80, 80],
            ));
            shapes.push(Shape::Panel(
                vec![[0.3, -0.05], [0.7, -0.05], [0.7, 0.0], [0.3, 0.0]],
                [80, 80, 80],
            ));
        }
    }
    if decoy {
        // Two small round feet or knobs close together.
        let r = rng.range(0.04, 0.07);
        wheels.push(wheel([0.35, -0.1], r, rng));
        wheels.push(wheel([0.65, -0.1], r, rng));
    }
    Body {
        shapes,
        ground: 0.0,
        keypoints: vec![],
        polylines: vec![],
        wheels,
        eval: "negative",
    }
}

/// A body of `kind` (the kinds of `super::pick_kind`).
pub fn make(kind: &'static str, rng: &mut Rng) -> Body {
    match kind {
        "bus" => bus(rng),
        "lorry" | "fire-truck" => lorry(kind, rng),
        "motorcycle" => motorcycle(rng),
        "non-vehicle" => non_vehicle(false, rng),
        "wheel-pair-decoy" => non_vehicle(true, rng),
        _ => car_body(kind, rng),
    }
}
