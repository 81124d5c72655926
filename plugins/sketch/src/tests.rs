//! A synthetic rendering and a sketch whose curves are a known deformation
//! of the rendering's (a similarity plus a bend), checked on the output
//! pixels.

use restyle_sdk::{
    AuxInput, BezierChain, ColorLayout, Curve, Document, Host, Image, Pixels, Point,
};

use crate::compose::Lines;
use crate::fit::Model;
use crate::render::{Options, render};
use crate::silhouette;

const RW: u32 = 400;
const RH: u32 = 240;
const SW: u32 = 520;
const SH: u32 = 340;

/// The labels, each with the colour of the marks drawn along it in the
/// rendering.
const MARKS: [(&str, [u8; 3]); 4] = [
    ("top", [255, 0, 0]),
    ("rear", [0, 255, 0]),
    ("bottom", [0, 0, 255]),
    ("front", [255, 0, 255]),
];

fn chain(p: [(f64, f64); 4]) -> BezierChain {
    BezierChain::new(p.iter().map(|&(x, y)| Point::new(x, y)).collect()).unwrap()
}

/// A closed body outline of four curves meeting at their ends.
fn rendering_curves() -> Vec<Curve> {
    let shapes = [
        chain([(60.0, 70.0), (150.0, 40.0), (250.0, 40.0), (340.0, 70.0)]),
        chain([
            (340.0, 70.0),
            (355.0, 110.0),
            (355.0, 150.0),
            (340.0, 180.0),
        ]),
        chain([
            (340.0, 180.0),
            (250.0, 185.0),
            (150.0, 185.0),
            (60.0, 180.0),
        ]),
        chain([(60.0, 180.0), (45.0, 150.0), (45.0, 110.0), (60.0, 70.0)]),
    ];
    MARKS
        .iter()
        .zip(shapes)
        .map(|((label, _), s)| {
            let mut c = Curve::new(format!("r-{label}"), s);
            c.label = (*label).into();
            c
        })
        .collect()
}

/// The known deformation: scale 1.2, rotation 4°, a shift, and a bend that
/// lifts the middle of the picture.
fn deform(p: Point) -> Point {
    let (s, th) = (1.2_f64, 4f64.to_radians());
    let q = Point::new(
        s * (th.cos() * p.x - th.sin() * p.y) + 30.0,
        s * (th.sin() * p.x + th.cos() * p.y) + 10.0,
    );
    let u = (q.x - 250.0) / 250.0;
    Point::new(q.x, q.y - 18.0 * (1.0 - u * u).max(0.0))
}

fn sketch_curves() -> Vec<Curve> {
    rendering_curves()
        .into_iter()
        .map(|mut c| {
            let pts = c.source.points().iter().map(|p| deform(*p)).collect();
            c.id = c.id.replace("r-", "s-");
            c.source = BezierChain::new(pts).unwrap();
            c
        })
        .collect()
}

fn polyline(c: &BezierChain) -> Vec<Point> {
    c.sample_by_arc_step(0.5)
        .into_iter()
        .map(|s| s.point)
        .collect()
}

fn distance_to(points: &[Point], p: Point) -> f64 {
    points
        .iter()
        .map(|q| q.distance(p))
        .fold(f64::MAX, f64::min)
}

/// Pixels within `r` px of a polyline, by stamping each point.
fn near(line: &[Point], w: u32, h: u32, r: f64) -> Vec<bool> {
    let mut out = vec![false; (w * h) as usize];
    for p in line {
        let (x0, x1) = (
            (p.x - r - 1.0).max(0.0) as u32,
            ((p.x + r + 1.0) as u32).min(w),
        );
        let (y0, y1) = (
            (p.y - r - 1.0).max(0.0) as u32,
            ((p.y + r + 1.0) as u32).min(h),
        );
        for y in y0..y1 {
            for x in x0..x1 {
                if Point::new(x as f64 + 0.5, y as f64 + 0.5).distance(*p) <= r {
                    out[(y * w + x) as usize] = true;
                }
            }
        }
    }
    out
}

fn rgb_image(w: u32, h: u32, f: impl Fn(f64, f64) -> [u8; 3]) -> Image {
    let mut v = Vec::with_capacity((w * h * 3) as usize);
    for y in 0..h {
        for x in 0..w {
            v.extend(f(x as f64 + 0.5, y as f64 + 0.5));
        }
    }
    Image::new(w, h, ColorLayout::Rgb, Pixels::U8(v)).unwrap()
}

/// Grey-blue paint with a gradient inside the outline, white outside, and
/// 3-px marks of a distinct colour along each curve.
fn rendering() -> Image {
    let curves = rendering_curves();
    let lines: Vec<(Vec<bool>, [u8; 3])> = curves
        .iter()
        .zip(MARKS)
        .map(|(c, (_, col))| (near(&polyline(&c.source), RW, RH, 1.5), col))
        .collect();
    let (mask, _) = silhouette::from_curves(
        &curves.iter().map(|c| c.source.clone()).collect::<Vec<_>>(),
        &[],
        RW as usize,
        RH as usize,
        0.0,
    );
    rgb_image(RW, RH, |x, y| {
        let i = y as usize * RW as usize + x as usize;
        for (line, col) in &lines {
            if line[i] {
                return *col;
            }
        }
        if mask.at(x as usize, y as usize) > 0.5 {
            [90, (110.0 + y * 0.3) as u8, 160]
        } else {
            [255, 255, 255]
        }
    })
}

/// A light textured paper with black strokes along its curves, and one
/// extra stroke (a door line) inside the body at x = 280.
fn sketch() -> Image {
    let lines: Vec<Vec<bool>> = sketch_curves()
        .iter()
        .map(|c| near(&polyline(&c.source), SW, SH, 1.5))
        .collect();
    rgb_image(SW, SH, |x, y| {
        let i = y as usize * SW as usize + x as usize;
        if lines.iter().any(|l| l[i]) || door(x, y) {
            return [0, 0, 0];
        }
        let t = ((x * 0.05).sin() * 8.0 + (y * 0.07).cos() * 8.0) as i32;
        [(235 + t) as u8, (232 + t) as u8, (220 + t) as u8]
    })
}

fn door(x: f64, y: f64) -> bool {
    (x - 280.0).abs() <= 1.5 && (150.0..220.0).contains(&y)
}

fn document() -> Document {
    let mut doc = Document::new(rendering());
    doc.curves = rendering_curves();
    doc.aux.push((
        "sketch".into(),
        AuxInput {
            image: Some(sketch()),
            curves: sketch_curves(),
            meta: Default::default(),
        },
    ));
    doc
}

fn px(img: &Image, x: u32, y: u32) -> [u8; 3] {
    let Pixels::U8(v) = img.pixels() else {
        panic!("8-bit expected")
    };
    let i = ((y * img.width() + x) * 3) as usize;
    [v[i], v[i + 1], v[i + 2]]
}

fn run(opts: &Options) -> Document {
    render(document(), opts, &Host::detached()).unwrap()
}

#[test]
fn each_rendering_curve_lands_on_its_sketch_curve_in_the_output_pixels() {
    let opts = Options {
        lines: Lines::None,
        ..Options::default()
    };
    let out = run(&opts);
    assert_eq!((out.image.width(), out.image.height()), (SW, SH));
    let sketch = sketch_curves();
    for ((label, col), target) in MARKS.iter().zip(&sketch) {
        let line = polyline(&target.source);
        // Pixels of this mark's colour in the output.
        let mut found = Vec::new();
        for y in 0..SH {
            for x in 0..SW {
                let c = px(&out.image, x, y);
                let close = (0..3).all(|k| (c[k] as i32 - col[k] as i32).abs() < 70);
                if close {
                    found.push(Point::new(x as f64 + 0.5, y as f64 + 0.5));
                }
            }
        }
        assert!(
            found.len() > 100,
            "{label}: only {} mark pixels",
            found.len()
        );
        let d: Vec<f64> = found.iter().map(|p| distance_to(&line, *p)).collect();
        let found_near = near(&found, SW, SH, 2.5);
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let max = d.iter().cloned().fold(0.0, f64::max);
        eprintln!(
            "{label}: {} mark pixels, mean {mean:.2} px, max {max:.2} px",
            d.len()
        );
        // The marks are 3 px wide (1.8 px after the 1.2 scale on each
        // side): their centre line on the curve puts the mean near 0.9.
        assert!(mean < 1.3, "{label}: mean distance {mean:.2} px");
        assert!(max < 3.0, "{label}: max distance {max:.2} px");
        // And the whole curve is covered: no stretch of it lost its mark.
        let covered = line
            .iter()
            .step_by(8)
            .filter(|q| {
                let (x, y) = (q.x as u32, q.y as u32);
                x < SW && y < SH && found_near[(y * SW + x) as usize]
            })
            .count();
        let all = line.iter().step_by(8).count();
        assert!(
            covered * 100 >= all * 95,
            "{label}: {covered}/{all} covered"
        );
    }
    let m = &out.meta["sketch"];
    assert!(m["fit"]["scale"].as_f64().unwrap() > 1.1, "{m}");
    assert!(m["max_curve_distance_px"].as_f64().unwrap() < 1.0, "{m}");
    assert_eq!(m["silhouette"], "outline");
    // The result carries the sketch's curves.
    assert_eq!(out.curves[0].source, sketch[0].source);
}

#[test]
fn outside_the_silhouette_the_output_is_the_sketch_and_multiply_keeps_strokes() {
    let out = run(&Options::default());
    let sk = sketch();
    let chains: Vec<_> = sketch_curves().into_iter().map(|c| c.source).collect();
    let (mask, _) = silhouette::from_curves(&chains, &[], SW as usize, SH as usize, 1.5);
    let (mut outside, mut inside_paint) = (0, 0);
    for y in 0..SH {
        for x in 0..SW {
            let m = mask.at(x as usize, y as usize);
            if m == 0.0 {
                assert_eq!(px(&out.image, x, y), px(&sk, x, y), "at ({x}, {y})");
                outside += 1;
            } else if m == 1.0 && px(&sk, x, y) != [0, 0, 0] {
                // Inside, away from strokes: the rendering's paint.
                let c = px(&out.image, x, y);
                if (c[0] as i32 - 90).abs() <= 6 && (c[2] as i32 - 160).abs() <= 8 {
                    inside_paint += 1;
                }
            }
        }
    }
    assert!(
        outside > 50_000 && inside_paint > 10_000,
        "{outside} {inside_paint}"
    );
    // The door stroke is no curve of either picture: multiply keeps it
    // black, none shows the paint through.
    let none = run(&Options {
        lines: Lines::None,
        ..Options::default()
    });
    let over = run(&Options {
        lines: Lines::Over,
        ..Options::default()
    });
    for y in [170, 190, 210] {
        assert_eq!(px(&out.image, 280, y), [0, 0, 0]);
        assert_eq!(px(&over.image, 280, y), [0, 0, 0]);
        assert!(
            px(&none.image, 280, y)[2] > 120,
            "{:?}",
            px(&none.image, 280, y)
        );
    }
}

#[test]
fn affine_fit_and_alpha_rendering() {
    // An affine fit of a similarity is the similarity.
    let out = run(&Options {
        fit: Model::Affine,
        ..Options::default()
    });
    let fit = &out.meta["sketch"]["fit"];
    assert_eq!(fit["model"], "affine");
    let s = fit["scale"].as_f64().unwrap();
    assert!((1.1..1.3).contains(&s), "{fit}");
    // A rendering with alpha: its own alpha is the silhouette, and a
    // transparent rendering shows only the sketch.
    let mut doc = document();
    let (w, h, _, Pixels::U8(rgb)) = doc.image.clone().into_parts() else {
        unreachable!()
    };
    let rgba: Vec<u8> = rgb.chunks(3).flat_map(|c| [c[0], c[1], c[2], 0]).collect();
    doc.image = Image::new(w, h, ColorLayout::Rgba, Pixels::U8(rgba)).unwrap();
    let out = render(doc, &Options::default(), &Host::detached()).unwrap();
    assert_eq!(out.meta["sketch"]["silhouette"], "alpha");
    assert_eq!(out.image, sketch());
}

#[test]
fn errors_name_what_is_missing() {
    let host = Host::detached();
    let mut doc = document();
    doc.aux.clear();
    let e = render(doc, &Options::default(), &host)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sketch=") && e.contains("sketch_curves="), "{e}");

    // Only two labels in common: the rest are named.
    let mut doc = document();
    for (i, c) in doc.aux[0].1.curves.iter_mut().enumerate() {
        if i >= 2 {
            c.label = format!("other-{i}");
        }
    }
    let e = render(doc, &Options::default(), &host)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("only 2") && e.contains("bottom") && e.contains("other-3"),
        "{e}"
    );

    // Sketch curves made for a much larger picture.
    let mut doc = document();
    for c in &mut doc.aux[0].1.curves {
        for p in c.source.points_mut() {
            *p = Point::new(p.x + 2000.0, p.y);
        }
    }
    let e = render(doc, &Options::default(), &host)
        .unwrap_err()
        .to_string();
    assert!(e.contains("wholly outside"), "{e}");
}

#[test]
fn wheels_both_pictures_report_are_mapped_onto_each_other() {
    // A wheel inside the body of each picture (clear of the curves), the
    // sketch's 10 % larger than
    // the similarity alone would make it; a rear wheel only the sketch has.
    let mut doc = document();
    let c = Point::new(200.0, 125.0);
    doc.meta = serde_json::from_value(serde_json::json!({
        "wheels": [{"cx": c.x, "cy": c.y, "r": 20.0, "axle": "front"}]
    }))
    .unwrap();
    let cs = deform(c);
    doc.aux[0].1.meta = serde_json::from_value(serde_json::json!({
        "wheels": [{"cx": cs.x, "cy": cs.y, "r": 26.4, "axle": "front"},
                   {"cx": 400.0, "cy": 250.0, "r": 20.0, "axle": "rear"}]
    }))
    .unwrap();
    let out = render(doc, &Options::default(), &Host::detached()).unwrap();
    let m = &out.meta["sketch"];
    assert_eq!(m["wheels"], serde_json::json!(["front"]), "{m}");
    let d = m["curve_distance_px"]["wheel_front"].as_f64().unwrap();
    assert!(d < 1.0, "{m}");
}

#[test]
fn depth_and_alpha_follow_the_inputs() {
    // A 16-bit gray sketch with alpha: the output is 16-bit RGBA, and the
    // sketch's transparent paper stays transparent outside the silhouette.
    let mut doc = document();
    let sk = sketch();
    let Pixels::U8(rgb) = sk.pixels() else {
        unreachable!()
    };
    let ga: Vec<u16> = rgb
        .chunks(3)
        .flat_map(|c| {
            let stroke = c == [0, 0, 0];
            [c[0] as u16 * 257, if stroke { 65535 } else { 0 }]
        })
        .collect();
    doc.aux[0].1.image = Some(Image::new(SW, SH, ColorLayout::GrayAlpha, Pixels::U16(ga)).unwrap());
    let out = render(doc, &Options::default(), &Host::detached()).unwrap();
    assert_eq!(
        (out.image.layout(), out.image.bit_depth()),
        (ColorLayout::Rgba, 16)
    );
    let Pixels::U16(v) = out.image.pixels() else {
        panic!("16-bit expected")
    };
    let at = |x: u32, y: u32| {
        let i = ((y * SW + x) * 4) as usize;
        [v[i], v[i + 1], v[i + 2], v[i + 3]]
    };
    assert_eq!(at(5, 5)[3], 0, "outside: the sketch's transparency");
    let inside = at(250, 150);
    assert_eq!(inside[3], 65535);
    // Paint 90/255 red in 16 bits, not multiplied dark: a transparent
    // sketch has no lines there.
    assert!((inside[0] as i32 - 90 * 257).abs() < 400, "{inside:?}");
}
