//! Behaviour of the whole warp on synthetic scenes.

use restyle_sdk::geometry::{BezierChain, Point};
use restyle_sdk::{ColorLayout, Curve, Document, Host, Image, Pixels};

use crate::resample::{Interpolation, source_positions};
use crate::scene::{character_lines, coordinate_ramp, curve_fidelity, ramp_lookup};
use crate::solve::Smoothness;
use crate::warp::{Options, Solver, build_pairs, inverse_map, warp_document};

fn chain(pts: &[(f64, f64)]) -> BezierChain {
    BezierChain::new(pts.iter().map(|&(x, y)| Point::new(x, y)).collect()).unwrap()
}

fn circle(cx: f64, cy: f64, r: f64) -> BezierChain {
    let k = 0.552_284_75 * r;
    chain(&[
        (cx + r, cy),
        (cx + r, cy + k),
        (cx + k, cy + r),
        (cx, cy + r),
        (cx - k, cy + r),
        (cx - r, cy + k),
        (cx - r, cy),
        (cx - r, cy - k),
        (cx - k, cy - r),
        (cx, cy - r),
        (cx + k, cy - r),
        (cx + r, cy - k),
        (cx + r, cy),
    ])
}

fn warp(doc: Document, opts: &Options) -> Document {
    warp_document(doc, opts, &Host::detached()).unwrap().0
}

#[test]
fn no_edit_leaves_the_image_unchanged() {
    let mut doc = Document::new(coordinate_ramp(160, 120));
    doc.curves.push(Curve::new(
        "a",
        chain(&[(20.0, 30.0), (60.0, 10.0), (100.0, 50.0), (140.0, 40.0)]),
    ));
    let before = doc.image.clone();
    // (Not the paper's scheme: it snaps each curve point to a node, so
    // even an unchanged curve shifts pixels by up to half a pixel.)
    for smoothness in [Smoothness::Harmonic, Smoothness::Biharmonic] {
        let out = warp(
            doc.clone(),
            &Options {
                smoothness,
                ..Options::default()
            },
        );
        assert!(
            out.image == before,
            "{smoothness:?}: an unchanged document moved"
        );
    }
}

#[test]
fn moved_curve_lands_on_its_target_sub_pixel() {
    let (w, h) = (600.0, 400.0);
    let curves = character_lines(w, h, 1.0);
    // The map itself, evaluated exactly: both energies.
    for smoothness in [Smoothness::Harmonic, Smoothness::Biharmonic] {
        let opts = Options {
            smoothness,
            ..Options::default()
        };
        let (pairs, _) = build_pairs(&curves, w, h, &opts).unwrap();
        let map = inverse_map(&pairs, w, h, &opts).unwrap();
        let (mean, max) = curve_fidelity(&curves, |p| map.eval(p));
        assert!(
            mean < 0.01 && max < 0.05,
            "{smoothness:?}: mean {mean} max {max}"
        );
    }
    // Through the pixels: a warped coordinate ramp read back. The harmonic
    // map kinks across a moved curve, which reading back between pixel
    // centres blurs; the bi-Laplacian map has no kink.
    let mut doc = Document::new(coordinate_ramp(w as u32, h as u32));
    doc.curves = curves.clone();
    let opts = Options {
        smoothness: Smoothness::Biharmonic,
        ..Options::default()
    };
    let out = warp(doc, &opts);
    let (mean, max) = curve_fidelity(&curves, |p| ramp_lookup(&out.image, p));
    assert!(
        mean < 0.05 && max < 0.25,
        "ramp fidelity mean {mean} max {max}"
    );
    // Source became target.
    assert_eq!(out.curves[0].source, *curves[0].target.as_ref().unwrap());
    assert!(out.curves[0].target.is_none());
}

#[test]
fn restyle_solver_is_more_faithful_than_the_paper() {
    let (w, h) = (600.0, 400.0);
    let curves = character_lines(w, h, 1.0);
    let opts = Options::default();
    let (pairs, _) = build_pairs(&curves, w, h, &opts).unwrap();
    let ours = inverse_map(&pairs, w, h, &opts).unwrap();
    let paper_opts = Options {
        solver: Solver::Paper,
        ..Options::default()
    };
    let (ppairs, _) = build_pairs(&curves, w, h, &paper_opts).unwrap();
    let paper = inverse_map(&ppairs, w, h, &paper_opts).unwrap();
    let (m1, x1) = curve_fidelity(&curves, |p| ours.eval(p));
    let (m2, x2) = curve_fidelity(&curves, |p| paper.eval(p));
    assert!(m1 * 5.0 < m2 && x1 < x2, "ours {m1}/{x1}, paper {m2}/{x2}");
}

#[test]
fn border_stays_fixed() {
    let (w, h) = (300.0, 200.0);
    let curves = character_lines(w, h, 3.0);
    for smoothness in [Smoothness::Harmonic, Smoothness::Biharmonic] {
        let opts = Options {
            smoothness,
            ..Options::default()
        };
        let (pairs, _) = build_pairs(&curves, w, h, &opts).unwrap();
        let map = inverse_map(&pairs, w, h, &opts).unwrap();
        let g = &map.grid;
        for j in 0..g.ny() {
            for i in 0..g.nx() {
                if g.on_border(i, j) {
                    assert_eq!(map.values[g.node(i, j)], Point::new(g.xs[i], g.ys[j]));
                }
            }
        }
    }
}

#[test]
fn fixed_closed_region_keeps_the_deformation_inside() {
    // Fig. 9: a fixed circle around a moved curve; outside the circle
    // nothing moves.
    let (w, h) = (300.0, 240.0);
    let mut fence = Curve::new("fence", circle(150.0, 120.0, 80.0));
    fence.fixed = true;
    let mut inner = Curve::new(
        "inner",
        chain(&[
            (110.0, 120.0),
            (135.0, 110.0),
            (165.0, 110.0),
            (190.0, 120.0),
        ]),
    );
    inner.target = Some(chain(&[
        (110.0, 120.0),
        (135.0, 95.0),
        (165.0, 95.0),
        (190.0, 120.0),
    ]));
    let curves = vec![fence, inner];
    let outside_motion = |solver| {
        let opts = Options {
            solver,
            ..Options::default()
        };
        let (pairs, _) = build_pairs(&curves, w, h, &opts).unwrap();
        let map = inverse_map(&pairs, w, h, &opts).unwrap();
        let pos = source_positions(&map, w as u32, h as u32);
        let (mut outside, mut inside) = (0.0f64, 0.0f64);
        for y in 0..h as usize {
            for x in 0..w as usize {
                let c = Point::new(x as f64 + 0.5, y as f64 + 0.5);
                let moved = pos[y * w as usize + x].distance(c);
                let r = c.distance(Point::new(150.0, 120.0));
                if r > 80.0 {
                    outside = outside.max(moved);
                } else if r < 60.0 {
                    inside = inside.max(moved);
                }
            }
        }
        (inside, outside)
    };
    let (inside, outside) = outside_motion(Solver::Restyle);
    assert!(inside > 5.0, "the inner curve moved the inside: {inside}");
    // Soft constraints between nodes let a little through right at the
    // fence (measured 0.17 px); the paper's node-snapped fence leaks more.
    let (_, paper_outside) = outside_motion(Solver::Paper);
    assert!(
        outside < 0.2,
        "outside the fixed region pixels stay: {outside}"
    );
    assert!(
        outside * 4.0 < paper_outside,
        "ours {outside}, paper {paper_outside}"
    );
    let opts = Options::default();

    // An open fixed curve does not fence anything: the far side moves too.
    let open = vec![
        {
            let mut c = Curve::new(
                "wall",
                chain(&[
                    (40.0, 200.0),
                    (100.0, 200.0),
                    (200.0, 200.0),
                    (260.0, 200.0),
                ]),
            );
            c.fixed = true;
            c
        },
        curves[1].clone(),
    ];
    let (pairs, _) = build_pairs(&open, w, h, &opts).unwrap();
    let map = inverse_map(&pairs, w, h, &opts).unwrap();
    let far = map
        .eval(Point::new(150.0, 40.0))
        .distance(Point::new(150.0, 40.0));
    assert!(far > 0.5, "open curves deform the whole image: {far}");
}

#[test]
fn sixteen_bit_rgba_keeps_depth_layout_and_alpha() {
    let n = 200 * 120;
    let px: Vec<u16> = (0..n)
        .flat_map(|i| {
            [
                (i % 200 * 300) as u16,
                1000,
                40000,
                if i % 7 == 0 { 0 } else { 65535 },
            ]
        })
        .collect();
    let mut doc = Document::new(Image::new(200, 120, ColorLayout::Rgba, Pixels::U16(px)).unwrap());
    let mut c = Curve::new(
        "c",
        chain(&[(30.0, 60.0), (80.0, 60.0), (120.0, 60.0), (170.0, 60.0)]),
    );
    c.target = Some(chain(&[
        (30.0, 60.0),
        (80.0, 45.0),
        (120.0, 45.0),
        (170.0, 60.0),
    ]));
    doc.curves.push(c);
    for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
        let out = warp(
            doc.clone(),
            &Options {
                interpolation,
                ..Options::default()
            },
        );
        assert_eq!(out.image.layout(), ColorLayout::Rgba);
        assert_eq!(out.image.bit_depth(), 16);
        assert_ne!(out.image, doc.image);
        let Pixels::U16(v) = out.image.pixels() else {
            unreachable!()
        };
        // Far from the curve (top-left corner) pixels are untouched.
        assert_eq!(&v[..4], &doc_px(&doc)[..4]);
    }
}

fn doc_px(d: &Document) -> Vec<u16> {
    match d.image.pixels() {
        Pixels::U16(v) => v.clone(),
        Pixels::U8(_) => unreachable!(),
    }
}

#[test]
fn bad_curves_get_clear_errors_or_documented_behaviour() {
    let (w, h) = (200.0, 100.0);
    let opts = Options::default();
    // NaN: an error naming the curve.
    let mut nan = Curve::new(
        "nan",
        chain(&[(10.0, 10.0), (20.0, 10.0), (30.0, 10.0), (40.0, 10.0)]),
    );
    nan.source.points_mut()[1].x = f64::NAN;
    let e = build_pairs(&[nan], w, h, &opts).unwrap_err();
    assert!(e.contains("\"nan\"") && e.contains("not finite"), "{e}");
    // Zero-length target of a real curve: an error naming it.
    let mut collapse = Curve::new(
        "collapse",
        chain(&[(10.0, 10.0), (20.0, 10.0), (30.0, 10.0), (40.0, 10.0)]),
    );
    collapse.target = Some(chain(&[(5.0, 5.0); 4]));
    let e = build_pairs(&[collapse], w, h, &opts).unwrap_err();
    assert!(
        e.contains("\"collapse\"") && e.contains("zero length"),
        "{e}"
    );
    // A zero-length curve whose target is too: a point handle.
    let mut pin = Curve::new("pin", chain(&[(50.0, 50.0); 4]));
    pin.target = Some(chain(&[(55.0, 52.0); 4]));
    let (pairs, _) = build_pairs(&[pin], w, h, &opts).unwrap();
    assert_eq!(pairs.len(), 1);
    // Wholly outside: ignored with a warning.
    let mut away = Curve::new(
        "away",
        chain(&[
            (500.0, 500.0),
            (520.0, 500.0),
            (540.0, 500.0),
            (560.0, 500.0),
        ]),
    );
    away.target = Some(chain(&[
        (500.0, 520.0),
        (520.0, 520.0),
        (540.0, 520.0),
        (560.0, 520.0),
    ]));
    let (pairs, warnings) = build_pairs(&[away], w, h, &opts).unwrap();
    assert!(pairs.is_empty());
    assert!(
        warnings[0].contains("\"away\"") && warnings[0].contains("outside"),
        "{warnings:?}"
    );
}

#[test]
fn crossing_targets_warn_and_still_warp() {
    let (w, h) = (200.0, 160.0);
    let mut a = Curve::new(
        "a",
        chain(&[(20.0, 60.0), (70.0, 60.0), (130.0, 60.0), (180.0, 60.0)]),
    );
    a.target = Some(chain(&[
        (20.0, 60.0),
        (70.0, 110.0),
        (130.0, 110.0),
        (180.0, 60.0),
    ]));
    let mut b = Curve::new(
        "b",
        chain(&[(20.0, 100.0), (70.0, 100.0), (130.0, 100.0), (180.0, 100.0)]),
    );
    b.target = Some(chain(&[
        (20.0, 100.0),
        (70.0, 50.0),
        (130.0, 50.0),
        (180.0, 100.0),
    ]));
    let mut doc = Document::new(coordinate_ramp(w as u32, h as u32));
    doc.curves = vec![a, b];
    let (out, report) = warp_document(doc, &Options::default(), &Host::detached()).unwrap();
    assert!(
        report.warnings.iter().any(|w| w.contains("cross")),
        "{:?}",
        report.warnings
    );
    assert!(report.fold_cells > 0, "swapping two curves folds the map");
    assert_eq!(out.meta["folds"]["cells"], report.fold_cells);
}

/// A glasshouse: windshield, roof and rear window meeting end to end.
fn glasshouse() -> Document {
    let mut doc = Document::new(coordinate_ramp(400, 240));
    for (id, pts) in [
        (
            "windshield",
            [(60.0, 200.0), (90.0, 150.0), (120.0, 110.0), (150.0, 90.0)],
        ),
        (
            "roof",
            [(150.0, 90.0), (200.0, 75.0), (260.0, 75.0), (300.0, 90.0)],
        ),
        (
            "rear",
            [
                (300.0, 90.0),
                (330.0, 110.0),
                (350.0, 150.0),
                (360.0, 200.0),
            ],
        ),
    ] {
        doc.curves.push(Curve::new(id, chain(&pts)));
    }
    // The roof raised by 15 px; the others keep their targets.
    let mut t = doc.curves[1].source.clone();
    for p in t.points_mut() {
        p.y -= 15.0;
    }
    doc.curves[1].target = Some(t);
    doc
}

#[test]
fn joints_follow_a_raised_roof_and_pin_warns_before_solving() {
    use crate::warp::Joints;
    let (out, report) =
        warp_document(glasshouse(), &Options::default(), &Host::detached()).unwrap();
    // The windshield's top and the rear window's top went up with the roof.
    assert_eq!(out.curves[0].source.end(), Point::new(150.0, 75.0));
    assert_eq!(out.curves[2].source.start(), Point::new(300.0, 75.0));
    assert_eq!(out.curves[0].source.start(), Point::new(60.0, 200.0));
    assert!(
        report.warnings.iter().all(|w| !w.contains("apart")),
        "{:?}",
        report.warnings
    );
    let pin = Options {
        joints: Joints::Pin,
        ..Options::default()
    };
    let (pinned, _) = warp_document(glasshouse(), &pin, &Host::detached()).unwrap();
    assert_eq!(pinned.curves[0].source.end(), Point::new(150.0, 90.0));
    let warnings = pinned.meta["warp"]["warnings"].as_array().unwrap();
    let torn: Vec<&str> = warnings
        .iter()
        .filter_map(|w| w.as_str())
        .filter(|w| w.contains("apart"))
        .collect();
    assert_eq!(torn.len(), 2, "{warnings:?}");
    assert!(
        torn[0].contains("\"windshield\"")
            && torn[0].contains("\"roof\"")
            && torn[0].contains("15.0 px"),
        "{torn:?}"
    );
    // Following keeps the picture whole where the pinned joint tears it.
    let folds = |d: &Document| d.meta["folds"]["cells"].as_u64().unwrap();
    assert!(
        folds(&out) <= folds(&pinned),
        "{} vs {}",
        folds(&out),
        folds(&pinned)
    );
}

#[test]
fn a_mesh_past_the_node_limit_is_refused_before_any_work() {
    // mesh_step 1 on 4000×3000 px: about 3 million nodes.
    let opts = Options {
        mesh_step: 1.0,
        ..Options::default()
    };
    let pairs = [crate::correspondence::Pair {
        target: restyle_sdk::Point::new(10.0, 10.0),
        source: restyle_sdk::Point::new(12.0, 10.0),
    }];
    let Err(e) = inverse_map(&pairs, 4000.0, 3000.0, &opts) else {
        panic!("a 3-million-node mesh was solved");
    };
    assert!(e.contains("mesh_step") && e.contains("2000000"), "{e}");
    let fine = Options {
        mesh_step: 2.0,
        ..Options::default()
    };
    assert!(inverse_map(&pairs, 200.0, 150.0, &fine).is_ok());
}
