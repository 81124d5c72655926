//! A labelled synthetic car: the bundled car template laid out in pixels,
//! with wheels and key points in `meta` as `detect` writes them. Its
//! windshield, roof and rear window meet smoothly (G1), as a stylist's
//! drawing would, so joint rules have joints to act on. For tests and the
//! figures in `docs/semantic-rules.md`.

use restyle_sdk::template::Template;
use restyle_sdk::{BezierChain, ColorLayout, Curve, Document, Image, Point};
use serde_json::json;

/// Wheelbase of the synthetic car, px.
pub const WHEELBASE: f64 = 600.0;
/// Front wheel centre, px (the car faces left).
pub const FRONT: Point = Point::new(300.0, 380.0);

/// The car template laid out with its front wheel at [`FRONT`], its rear
/// wheel [`WHEELBASE`] px to the right, on a `1200 × 500` white image.
pub fn car_document() -> Document {
    let t = Template::from_json(crate::rules::BUILTIN_TEMPLATES[0], "car-side template")
        .expect("bundled template reads");
    let to_px = |p: [f64; 2]| Point::new(FRONT.x + WHEELBASE * p[0], FRONT.y + WHEELBASE * p[1]);
    let mut curves: Vec<Curve> = t
        .curves
        .iter()
        .map(|c| {
            let chain = BezierChain::new(c.points.iter().map(|p| to_px(*p)).collect())
                .expect("template chains are valid");
            let mut curve = Curve::new(c.label.clone(), chain);
            curve.label = c.label.clone();
            curve
        })
        .collect();
    // Smooth joints where the glasshouse lines meet: the roof's handles
    // turned onto the windshield's and the rear window's tangents.
    let get = |curves: &[Curve], l: &str| curves.iter().position(|c| c.label == l).expect(l);
    let (ws, roof, rw) = (
        get(&curves, "windshield_line"),
        get(&curves, "roof_line"),
        get(&curves, "rear_window_line"),
    );
    let ws_dir = {
        let p = curves[ws].source.points();
        let n = p.len();
        p[n - 1] - p[n - 2]
    };
    let rw_dir = {
        let p = curves[rw].source.points();
        p[0] - p[1]
    };
    {
        let pts = curves[roof].source.points_mut();
        let n = pts.len();
        let h0 = pts[1].distance(pts[0]);
        pts[1] = pts[0] + ws_dir * (h0 / ws_dir.norm());
        let h1 = pts[n - 2].distance(pts[n - 1]);
        pts[n - 2] = pts[n - 1] + rw_dir * (h1 / rw_dir.norm());
    }
    let mut doc = Document::new(Image::blank(1200, 500, ColorLayout::Rgb, 8));
    doc.curves = std::mem::take(&mut curves);
    let r = match t.anchor {
        restyle_sdk::template::Anchor::Wheels { radius, .. } => radius * WHEELBASE,
        _ => unreachable!("the car template is wheel-anchored"),
    };
    doc.meta.insert("template".into(), json!(t.id));
    doc.meta.insert(
        "wheels".into(),
        json!([
            {"cx": FRONT.x, "cy": FRONT.y, "r": r},
            {"cx": FRONT.x + WHEELBASE, "cy": FRONT.y, "r": r}
        ]),
    );
    let kp: serde_json::Map<String, serde_json::Value> = t
        .keypoints
        .iter()
        .map(|(k, p)| {
            let q = to_px(*p);
            (k.clone(), json!([q.x, q.y]))
        })
        .collect();
    doc.meta.insert("keypoints".into(), kp.into());
    doc.meta.insert("front_is".into(), json!("left"));
    doc
}
