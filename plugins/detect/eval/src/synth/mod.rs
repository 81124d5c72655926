//! `detect-eval synth`: a benchmark set made from a seed. Side views of
//! parametric bodies ([`body`]) are drawn ([`draw`]) under a random view,
//! style, background and occlusion, then put through picture conditions
//! ([`condition`]), and written with a `ground_truth.json` in the format
//! of `../shared/data` (plus a `synth` record per picture: kind, style,
//! background, conditions) — so the same `detect-eval DIR` scores it.
//!
//! Scene `k` of seed `s` depends on `(s, k)` alone: a set of 300 is the
//! first 300 of a set of 1000, and one scene can be made again by itself.

pub mod body;
pub mod condition;
pub mod draw;
pub mod rng;

use std::path::Path;

use image::RgbaImage;
use rayon::prelude::*;
use serde_json::{Map, Value, json};

use body::{Body, P};
use condition::Condition;
use draw::{Background, Occluder, Scene, Style, View, ellipse_of};
use rng::Rng;

/// Format version of what `synth` writes (in `_generator`): scenes of the
/// same seed and version are the same pictures.
pub const VERSION: u32 = 1;

/// One scene's picture and ground truth entry.
pub struct Made {
    pub name: String,
    pub image: RgbaImage,
    pub alpha: bool,
    pub jpeg: Option<u8>,
    pub truth: Value,
}

fn pick_kind(rng: &mut Rng) -> &'static str {
    // Cars most, then the rest; negatives about one in nine.
    let table: [(&str, f64); 14] = [
        ("hatchback", 9.0),
        ("sedan", 9.0),
        ("estate", 7.0),
        ("suv", 8.0),
        ("pickup", 7.0),
        ("van", 6.0),
        ("bus", 6.0),
        ("lorry", 5.0),
        ("fire-truck", 4.0),
        ("sports", 7.0),
        ("cartoon", 7.0),
        ("motorcycle", 5.0),
        ("non-vehicle", 7.0),
        ("wheel-pair-decoy", 4.0),
    ];
    let total: f64 = table.iter().map(|t| t.1).sum();
    let mut x = rng.range(0.0, total);
    for (k, w) in table {
        if x < w {
            return k;
        }
        x -= w;
    }
    "sedan"
}

/// Scene `index` of `seed`, drawn at most `max_width` wide (everything
/// else as in the full-size scene): quick sets for tests and trials.
pub fn scene_at_most(seed: u64, index: usize, max_width: u32) -> Made {
    let mut rng = Rng::new(seed.wrapping_mul(1_000_003).wrapping_add(index as u64));
    let kind = pick_kind(&mut rng);
    let body: Body = body::make(kind, &mut rng);
    let style = if kind == "cartoon" {
        Style::Flat
    } else if rng.chance(0.1) {
        Style::Lines
    } else {
        Style::Paint
    };
    let background = *rng.pick(&[
        Background::Cutout,
        Background::Cutout,
        Background::Plain,
        Background::Studio,
        Background::Studio,
        Background::Street,
        Background::Street,
        Background::Foliage,
    ]);
    // Widths 80–4000, a quarter small (under 400), a quarter large.
    let width = match rng.below(4) {
        0 => rng.range(80f64.ln(), 400f64.ln()).exp(),
        3 => rng.range(2000f64.ln(), 4000f64.ln()).exp(),
        _ => rng.range(400f64.ln(), 2000f64.ln()).exp(),
    }
    .round()
    .min(max_width as f64)
    .max(16.0) as u32;
    let yaw = if rng.chance(0.6) {
        0.0
    } else {
        rng.range(2.0, 15.0)
    };
    let b = body.bounds();
    let mut view = View {
        mirror: rng.chance(0.5),
        yaw,
        centre: (b[0] + b[2]) / 2.0,
        distance: rng.range(3.0, 6.0) * (b[2] - b[0]),
        scale: 1.0,
        origin: [0.0, 0.0],
    };
    // Extent at unit scale: every drawn point and the tyres.
    let mut pts: Vec<P> = Vec::new();
    for s in &body.shapes {
        let (body::Shape::Body(v)
        | body::Shape::Glass(v)
        | body::Shape::Panel(v, _)
        | body::Shape::Line(v)
        | body::Shape::Well(v)) = s;
        pts.extend(v.iter().map(|&p| view.project(p)));
    }
    for w in &body.wheels {
        pts.extend(view.tyre(w, w.r));
    }
    let (c, hw, hh) = ellipse_of(&pts);
    let (ex0, ey0) = (c[0] - hw, c[1] - hh);
    let (bw, bh) = (2.0 * hw, 2.0 * hh);
    let cutout = background == Background::Cutout;
    let (w, h);
    if cutout {
        let pad = rng.range(0.005, 0.05) * width as f64;
        view.scale = (width as f64 - 2.0 * pad) / bw;
        w = width;
        h = (bh * view.scale + 2.0 * pad).round().max(8.0) as u32;
        view.origin = [pad - ex0 * view.scale, pad - ey0 * view.scale];
    } else {
        let fill = if rng.chance(0.15) {
            rng.range(0.4, 0.55)
        } else {
            rng.range(0.55, 0.93)
        };
        view.scale = fill * width as f64 / bw;
        let car_h = bh * view.scale;
        w = width;
        h = (width as f64 * rng.range(0.45, 0.75))
            .max(car_h * 1.25)
            .round() as u32;
        let left = rng.range(0.02, 0.98 - fill) * width as f64;
        let bottom = rng.range(0.8, 0.97) * h as f64;
        view.origin = [left - ex0 * view.scale, bottom - (ey0 + bh) * view.scale];
    }
    let mut occluders = Vec::new();
    if !cutout && rng.chance(0.15) {
        occluders.push(*rng.pick(&[Occluder::Pole, Occluder::Bush, Occluder::Neighbour]));
    }
    let colour = [
        rng.below(256) as u8,
        rng.below(256) as u8,
        rng.below(256) as u8,
    ];
    let pm = draw::render(
        &Scene {
            body: &body,
            view,
            size: (w, h),
            style,
            background,
            occluders: &occluders,
            colour,
        },
        &mut rng,
    );
    let mut image = RgbaImage::from_fn(w, h, |x, y| {
        let p = pm.pixel(x, y).expect("inside").demultiply();
        image::Rgba([p.red(), p.green(), p.blue(), p.alpha()])
    });
    let mut conditions = Vec::new();
    // Blur and noise in picture pixels, kept gentle on tiny pictures.
    let px = (width as f64 / 600.0).clamp(0.4, 2.5);
    if rng.chance(0.15) {
        conditions.push(Condition::Blur(rng.range(0.5, 1.5) * px));
    }
    if rng.chance(0.12) {
        conditions.push(Condition::LowLight(
            -rng.range(1.0, 3.0),
            rng.range(3.0, 10.0),
        ));
    }
    if rng.chance(0.18) {
        conditions.push(Condition::Gamma(rng.range(0.6, 1.6)));
    }
    if rng.chance(0.1) {
        conditions.push(Condition::ToneMap(rng.range(1.0, 4.0)));
    }
    if rng.chance(0.15) {
        conditions.push(Condition::Noise(rng.range(2.0, 12.0)));
    }
    if !cutout && rng.chance(0.2) {
        conditions.push(Condition::Jpeg(rng.range(30.0, 90.0) as u8));
    }
    condition::apply(&mut image, &conditions, &mut rng);
    let jpeg = conditions.iter().find_map(|c| match c {
        Condition::Jpeg(q) => Some(*q),
        _ => None,
    });
    let name = format!(
        "synth-{index:04}-{kind}.{}",
        if jpeg.is_some() { "jpg" } else { "png" }
    );
    let mut groups: Vec<String> = conditions.iter().map(|c| c.group().to_owned()).collect();
    if width < 400 {
        groups.push("small".into());
    }
    if width > 2000 {
        groups.push("large".into());
    }
    if yaw > 0.0 {
        groups.push("off-side".into());
    }
    if cutout {
        groups.push("cut-out".into());
    }
    if matches!(background, Background::Street | Background::Foliage) {
        groups.push("cluttered".into());
    }
    if !occluders.is_empty() {
        groups.push("occluded".into());
    }
    if style == Style::Lines {
        groups.push("drawing".into());
    }
    if groups.is_empty() {
        groups.push("clean".into());
    }
    let truth = truth_of(
        &body,
        &view,
        (w, h),
        &SceneInfo {
            kind,
            style,
            background,
            occluders: &occluders,
            conditions: &conditions,
            groups: &groups,
            seed,
            index,
        },
    );
    Made {
        name,
        image,
        alpha: cutout,
        jpeg,
        truth,
    }
}

struct SceneInfo<'a> {
    kind: &'static str,
    style: Style,
    background: Background,
    occluders: &'a [Occluder],
    conditions: &'a [Condition],
    groups: &'a [String],
    seed: u64,
    index: usize,
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

fn xy(p: P) -> Value {
    json!([round2(p[0]), round2(p[1])])
}

/// The ground-truth entry: the drawing's own geometry, projected.
fn truth_of(body: &Body, view: &View, (w, h): (u32, u32), info: &SceneInfo<'_>) -> Value {
    let wheel = |k: usize, pos: &str| {
        let wh = &body.wheels[k];
        let (c, rx, ry) = ellipse_of(&view.tyre(wh, wh.r));
        let (_, _, rim) = ellipse_of(&view.tyre(wh, wh.rim));
        json!({
            "pos": pos,
            "cx": round2(c[0]),
            "cy": round2(c[1]),
            "r_tire": round2(ry),
            "r_rim": round2(rim),
            "ellipse": if view.yaw > 0.0 { json!([round2(rx), round2(ry), 0]) } else { Value::Null },
            "unc_px": 0.5,
        })
    };
    let vehicle = body.eval != "negative";
    let wheels: Vec<Value> = if vehicle {
        vec![wheel(0, "front"), wheel(body.wheels.len() - 1, "rear")]
    } else {
        Vec::new()
    };
    let others: Vec<Value> = if vehicle {
        (1..body.wheels.len() - 1)
            .map(|k| wheel(k, "middle"))
            .collect()
    } else {
        Vec::new()
    };
    let mut kps = Map::new();
    for (name, p) in &body.keypoints {
        kps.insert(
            (*name).into(),
            json!({"xy": xy(view.project(*p)), "unc_px": 0.5}),
        );
    }
    let mut polys = Map::new();
    for (name, pts) in &body.polylines {
        let v: Vec<Value> = pts.iter().map(|&p| xy(view.project(p))).collect();
        polys.insert((*name).into(), Value::Array(v));
    }
    json!({
        "size": [w, h],
        "view": if view.yaw > 0.0 { format!("near-side ({:.0} deg)", view.yaw) } else { "side".into() },
        "kind": info.kind,
        "front_is": if view.mirror { "right" } else { "left" },
        "wheels": wheels,
        "keypoints": kps,
        "polylines": polys,
        "eval": body.eval,
        "synth": {
            "kind": info.kind,
            "style": format!("{:?}", info.style).to_lowercase(),
            "background": format!("{:?}", info.background).to_lowercase(),
            "occluders": info.occluders.iter().map(|o| format!("{o:?}").to_lowercase()).collect::<Vec<_>>(),
            "conditions": info.conditions.iter().map(Condition::describe).collect::<Vec<_>>(),
            "groups": info.groups,
            "other_wheels": others,
            "seed": info.seed,
            "index": info.index,
        },
    })
}

/// Write one picture atomically (the host's temp-and-rename writer).
fn write(dir: &Path, made: &Made) -> Result<(), String> {
    let path = dir.join(&made.name);
    let mut bytes = Vec::new();
    let encoded = if let Some(q) = made.jpeg {
        let rgb = image::DynamicImage::ImageRgba8(made.image.clone()).to_rgb8();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, q).encode_image(&rgb)
    } else if made.alpha {
        made.image
            .write_with_encoder(image::codecs::png::PngEncoder::new(&mut bytes))
    } else {
        let rgb = image::DynamicImage::ImageRgba8(made.image.clone()).to_rgb8();
        rgb.write_with_encoder(image::codecs::png::PngEncoder::new(&mut bytes))
    };
    encoded.map_err(|e| format!("{}: {e}", path.display()))?;
    write_bytes(&path, &bytes)
}

fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), String> {
    restyle_host::files::write_atomic(path, |w| {
        w.write_all(bytes)
            .map_err(|e| restyle_host::Error::io(path, e))
    })
    .map_err(|e| e.to_string())
}

/// Make scenes `0..count` of `seed` into `dir` (created; an existing
/// `ground_truth.json` there must be one `synth` wrote, so a real data
/// set is never overwritten). Returns the number written.
pub fn generate(dir: &Path, count: usize, seed: u64, max_width: u32) -> Result<usize, String> {
    let gt_path = dir.join("ground_truth.json");
    if let Ok(text) = std::fs::read_to_string(&gt_path) {
        let made_here = serde_json::from_str::<Value>(&text)
            .ok()
            .is_some_and(|v| v.get("_generator").is_some());
        if !made_here {
            return Err(format!(
                "{}: exists and was not written by `detect-eval synth`; choose an empty folder",
                gt_path.display()
            ));
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let made: Vec<Result<(String, Value), String>> = (0..count)
        .into_par_iter()
        .map(|k| {
            let m = scene_at_most(seed, k, max_width);
            write(dir, &m)?;
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if n % 50 == 0 || n == count {
                eprintln!("synth: {n} of {count} scenes");
            }
            Ok((m.name, m.truth))
        })
        .collect();
    let mut gt = Map::new();
    gt.insert(
        "_about".into(),
        json!("Synthetic side views made by `detect-eval synth`; ground truth in the format of ../shared/data/ground_truth.json (see its ANNOTATION.md), exact by construction, plus `synth` per picture: kind, style, background, occluders, conditions, report groups, other_wheels (axles between the front and the rear one)."),
    );
    gt.insert(
        "_generator".into(),
        json!({"seed": seed, "count": count, "version": VERSION}),
    );
    for m in made {
        let (name, truth) = m?;
        gt.insert(name, truth);
    }
    let text = serde_json::to_string_pretty(&Value::Object(gt)).expect("plain JSON");
    write_bytes(&gt_path, text.as_bytes())?;
    Ok(count)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn alpha(m: &Made, p: [f64; 2]) -> Option<u8> {
        let (x, y) = (p[0].floor(), p[1].floor());
        (x >= 0.0 && y >= 0.0 && (x as u32) < m.image.width() && (y as u32) < m.image.height())
            .then(|| m.image.get_pixel(x as u32, y as u32).0[3])
    }

    fn pts(v: &Value) -> Vec<[f64; 2]> {
        v.as_array()
            .into_iter()
            .flatten()
            .filter_map(|p| Some([p[0].as_f64()?, p[1].as_f64()?]))
            .collect()
    }

    /// The truth is checked against the drawing itself: on cut-outs the
    /// alpha channel is the silhouette, so just above the silhouette's
    /// top and the roof line is background and just below is body; the
    /// wheel centres are opaque and the ground under the tyres is not.
    #[test]
    fn ground_truth_matches_the_drawing() {
        let mut checked = 0;
        for k in 0..120 {
            let m = scene_at_most(11, k, 500);
            let t = &m.truth;
            // Filled cut-outs (a line drawing's alpha is its strokes).
            if !m.alpha
                || t["eval"] != "full"
                || t["synth"]["style"] == "lines"
                || !t["synth"]["conditions"].as_array().unwrap().is_empty()
            {
                continue;
            }
            checked += 1;
            let d = (0.012 * m.image.width() as f64).max(2.5);
            for line in ["silhouette_top", "roof_line"] {
                let poly = pts(&t["polylines"][line]);
                assert!(poly.len() >= 2, "{}: {line}", m.name);
                // The middle part (the ends are corners), where the line
                // runs more across than up: above a vertical stretch (a
                // cab back) is the line itself.
                let inner: Vec<[f64; 2]> = (poly.len() / 5..poly.len() * 4 / 5)
                    .filter(|&i| {
                        let (a, b) = (poly[i.saturating_sub(1)], poly[(i + 1).min(poly.len() - 1)]);
                        (b[1] - a[1]).abs() < 0.5 * (b[0] - a[0]).abs()
                    })
                    .map(|i| poly[i])
                    .collect();
                // Outside the picture counts as background (a tight crop).
                let above = inner
                    .iter()
                    .filter(|p| alpha(&m, [p[0], p[1] - d]).is_none_or(|a| a == 0))
                    .count();
                let below = inner
                    .iter()
                    .filter(|p| alpha(&m, [p[0], p[1] + d]).is_some_and(|a| a > 200))
                    .count();
                assert!(
                    above * 10 >= inner.len() * 9,
                    "{}: {line} above {above}/{}",
                    m.name,
                    inner.len()
                );
                assert!(
                    below * 10 >= inner.len() * 9,
                    "{}: {line} below {below}/{}",
                    m.name,
                    inner.len()
                );
            }
            for w in t["wheels"].as_array().unwrap() {
                let (cx, cy, r) = (
                    w["cx"].as_f64().unwrap(),
                    w["cy"].as_f64().unwrap(),
                    w["r_tire"].as_f64().unwrap(),
                );
                assert_eq!(alpha(&m, [cx, cy]), Some(255), "{}: wheel centre", m.name);
                assert!(
                    alpha(&m, [cx, cy + r + d]).is_none_or(|a| a < 40),
                    "{}: under the tyre",
                    m.name
                );
                assert!(
                    alpha(&m, [cx, cy + r - d]).is_some_and(|a| a > 200),
                    "{}: tyre bottom",
                    m.name
                );
            }
            let rocker = pts(&t["polylines"]["rocker_line"]);
            let mid = [
                (rocker[0][0] + rocker[1][0]) / 2.0,
                (rocker[0][1] + rocker[1][1]) / 2.0,
            ];
            assert!(
                alpha(&m, [mid[0], mid[1] + d]).is_some_and(|a| a < 40),
                "{}: under the rocker",
                m.name
            );
            assert!(
                alpha(&m, [mid[0], mid[1] - d]).is_some_and(|a| a > 200),
                "{}: above the rocker",
                m.name
            );
        }
        assert!(
            checked >= 5,
            "only {checked} clean cut-outs among 120 scenes"
        );
    }

    /// Every car's roof runs from its front to its rear with a real
    /// length: the real set's roofs are 18-33 % of the car's length, and an
    /// absolute roof end once drew sports and pickup roofs of length zero
    /// or less.
    #[test]
    fn every_roof_has_a_length() {
        let mut checked = 0;
        for k in 0..300 {
            let m = scene_at_most(1, k, 40);
            let kp = &m.truth["keypoints"];
            let (Some(f), Some(r), Some(ft), Some(rt)) = (
                xy(&kp["roof_front"]["xy"]),
                xy(&kp["roof_rear"]["xy"]),
                xy(&kp["front_tip"]["xy"]),
                xy(&kp["rear_tip"]["xy"]),
            ) else {
                continue;
            };
            checked += 1;
            // Along the car, front to rear, as a share of its length.
            let along = (r[0] - f[0]) / (rt[0] - ft[0]);
            assert!(along > 0.08, "{}: roof {along:.3} of the length", m.name);
        }
        assert!(checked > 150, "{checked}");
    }

    fn xy(v: &Value) -> Option<[f64; 2]> {
        Some([v[0].as_f64()?, v[1].as_f64()?])
    }

    #[test]
    fn a_scene_depends_on_its_seed_and_index_alone() {
        let (a, b) = (scene_at_most(5, 3, 300), scene_at_most(5, 3, 300));
        assert_eq!(a.name, b.name);
        assert_eq!(a.image.as_raw(), b.image.as_raw());
        assert_eq!(a.truth, b.truth);
        assert_ne!(scene_at_most(6, 3, 300).truth, a.truth);
    }

    #[test]
    fn the_set_covers_the_kinds_and_conditions_it_promises() {
        let mut kinds = std::collections::BTreeSet::new();
        let mut groups = std::collections::BTreeSet::new();
        for k in 0..300 {
            // Drawn 40 px wide: kinds and conditions do not depend on
            // the width (the size groups do, and are not checked here).
            let m = scene_at_most(1, k, 40);
            kinds.insert(m.truth["synth"]["kind"].as_str().unwrap().to_owned());
            for g in m.truth["synth"]["groups"].as_array().unwrap() {
                groups.insert(g.as_str().unwrap().to_owned());
            }
        }
        for k in [
            "hatchback",
            "sedan",
            "estate",
            "suv",
            "pickup",
            "van",
            "bus",
            "lorry",
            "fire-truck",
            "sports",
            "cartoon",
            "motorcycle",
            "non-vehicle",
        ] {
            assert!(kinds.contains(k), "no {k} among 300 scenes");
        }
        for g in [
            "small",
            "gamma",
            "tone-map",
            "low-light",
            "noise",
            "blur",
            "jpeg",
            "occluded",
            "off-side",
            "cut-out",
            "cluttered",
            "drawing",
        ] {
            assert!(groups.contains(g), "no {g} among 300 scenes");
        }
    }

    #[test]
    fn a_real_data_set_is_never_overwritten() {
        let dir = std::env::temp_dir().join(format!("restyle-synth-guard-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let gt = dir.join("ground_truth.json");
        std::fs::write(&gt, "{\"car.png\": {}}").unwrap();
        let err = generate(&dir, 2, 1, 64).unwrap_err();
        assert!(err.contains("not written by `detect-eval synth`"), "{err}");
        assert_eq!(std::fs::read_to_string(&gt).unwrap(), "{\"car.png\": {}}");
        std::fs::remove_file(&gt).unwrap();
        assert_eq!(generate(&dir, 2, 1, 64), Ok(2));
        // Its own output may be made again.
        assert_eq!(generate(&dir, 2, 1, 64), Ok(2));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
