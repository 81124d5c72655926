//! The semantic filter on the synthetic car: every Table 2 row moves its
//! measure the named way, more for a larger amount; the invariants hold;
//! rules files are data.

use restyle_sdk::{BezierChain, Host, Params, Point};
use serde_json::Value;

use crate::rules::{self, RulesFile};
use crate::synthetic::car_document;
use crate::*;

fn files() -> Vec<RulesFile> {
    let (files, bad) = rules::discover_in(&[], &rules::known_templates());
    assert!(bad.is_empty(), "{bad:?}");
    files
}

fn params(given: &[(&str, Value)]) -> Params {
    let d = descriptor_for(&files(), &[]);
    d.resolve(
        given
            .iter()
            .map(|(k, v)| (*k, restyle_sdk::GivenValue::Json(v))),
    )
    .unwrap()
}

fn run(given: &[(&str, Value)]) -> Document {
    edit_document(car_document(), &params(given), &files(), &Host::detached()).unwrap()
}

fn applied(d: &Document) -> Vec<Value> {
    d.meta["semantic"]["applied"].as_array().unwrap().clone()
}

fn skipped(d: &Document) -> Vec<Value> {
    d.meta["semantic"]["skipped"].as_array().unwrap().clone()
}

fn entry<'a>(list: &'a [Value], row: &str, label: &str) -> Option<&'a Value> {
    list.iter().find(|v| v["row"] == row && v["label"] == label)
}

const CHARACTERS: [&str; 5] = [
    "sportiness",
    "dynamism",
    "aggressiveness",
    "elegance",
    "friendliness",
];

/// Every (row, label) a character's rules name, as reported.
fn rows(character: &str) -> Vec<(String, String, f64)> {
    let files = files();
    let ch = rules::by_id(&files)[character];
    ch.rules
        .iter()
        .flat_map(|r| {
            let labels = if r.measure.per_curve() {
                r.labels.clone()
            } else if r.measure == Measure::CurvatureJump {
                vec![r.labels.join(", ")]
            } else {
                vec![r.measure.name().to_owned()]
            };
            labels
                .into_iter()
                .map(move |l| (r.row.clone(), l, r.direction.sign()))
        })
        .collect()
}

#[test]
fn every_row_moves_its_measure_the_named_way_and_more_for_more() {
    for ch in CHARACTERS {
        let half = run(&[("character", ch.into()), ("amount", 0.5.into())]);
        let full = run(&[("character", ch.into()), ("amount", 1.0.into())]);
        let (ah, af) = (applied(&half), applied(&full));
        assert!(skipped(&full).is_empty(), "{ch}: {:?}", skipped(&full));
        for (row, label, sign) in rows(ch) {
            let h = entry(&ah, &row, &label)
                .unwrap_or_else(|| panic!("{ch}: `{row}` on {label} not applied at 0.5"));
            let f = entry(&af, &row, &label).unwrap();
            let dh = (h["after"].as_f64().unwrap() - h["before"].as_f64().unwrap()) * sign;
            let df = (f["after"].as_f64().unwrap() - f["before"].as_f64().unwrap()) * sign;
            assert!(
                dh > 0.0,
                "{ch}: `{row}` on {label} moved the wrong way: {h}"
            );
            assert!(
                df >= dh - 1e-9,
                "{ch}: `{row}` on {label}: 1.0 moved less than 0.5: {h} {f}"
            );
        }
    }
}

#[test]
fn negative_amounts_move_the_other_way() {
    for ch in CHARACTERS {
        let neg = run(&[("character", ch.into()), ("amount", (-0.5).into())]);
        let mut moved = 0;
        let an = applied(&neg);
        for (row, label, sign) in rows(ch) {
            if let Some(e) = entry(&an, &row, &label) {
                let d = (e["after"].as_f64().unwrap() - e["before"].as_f64().unwrap()) * sign;
                assert!(d < 0.0, "{ch}: `{row}` on {label} at -0.5: {e}");
                moved += 1;
            }
        }
        assert!(
            moved > 0,
            "{ch}: nothing moved at -0.5: {:?}",
            skipped(&neg)
        );
    }
}

#[test]
fn amount_zero_is_the_identity() {
    for ch in CHARACTERS {
        let d = run(&[("character", ch.into()), ("amount", 0.0.into())]);
        let src = car_document();
        assert_eq!(d.curves, src.curves, "{ch}");
        assert!(d.curves.iter().all(|c| c.target.is_none()));
    }
}

fn dense(c: &BezierChain) -> Vec<Point> {
    let n = 150 * c.segment_count();
    (0..=n)
        .map(|i| c.eval(c.segment_count() as f64 * i as f64 / n as f64))
        .collect()
}

/// Whether two curves cross, away from points they share (brute force,
/// independent of the invariant code).
fn cross_count(a: &BezierChain, b: &BezierChain) -> usize {
    let (pa, pb) = (dense(a), dense(b));
    let o = |p: Point, q: Point, r: Point| (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
    let mut n = 0;
    for s in pa.windows(2) {
        for t in pb.windows(2) {
            if o(s[0], s[1], t[0]) * o(s[0], s[1], t[1]) < 0.0
                && o(t[0], t[1], s[0]) * o(t[0], t[1], s[1]) < 0.0
            {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn invariants_hold_after_every_character_both_ways() {
    let src = car_document();
    let shapes: Vec<BezierChain> = src.curves.iter().map(|c| c.source.clone()).collect();
    let joints = restyle_sdk::joints::find_joints(&shapes, restyle_sdk::joints::JOINT_TOLERANCE);
    let smooth: Vec<_> = joints
        .iter()
        .flat_map(|j| j.smooth_pairs(&shapes))
        .collect();
    assert!(joints.len() >= 7 && smooth.len() >= 2, "{joints:?}");
    let wheels = [(300.0, 380.0), (900.0, 380.0)];
    let r = 0.115 * 600.0;
    for ch in CHARACTERS {
        for amount in [-1.0, 1.0] {
            let d = run(&[("character", ch.into()), ("amount", amount.into())]);
            let out: Vec<BezierChain> = d
                .curves
                .iter()
                .map(|c| c.target_or_source().clone())
                .collect();
            let at = format!("{ch} {amount}");
            for j in &joints {
                let p = j.ends[0].point(&out[j.ends[0].curve]);
                for e in &j.ends[1..] {
                    assert!(
                        e.point(&out[e.curve]).distance(p) <= 0.5,
                        "{at}: joint parted {j:?}"
                    );
                }
            }
            for (a, b) in &smooth {
                let err = restyle_sdk::joints::g1_error_deg(*a, *b, &out).unwrap();
                assert!(err <= 2.0, "{at}: G1 joint {a:?}/{b:?} now {err:.2}°");
            }
            for (c, o) in shapes.iter().zip(&out) {
                for (cx, cy) in wheels {
                    let w = Point::new(cx, cy);
                    let before = dense(c)
                        .iter()
                        .map(|p| p.distance(w))
                        .fold(f64::INFINITY, f64::min);
                    let after = dense(o)
                        .iter()
                        .map(|p| p.distance(w))
                        .fold(f64::INFINITY, f64::min);
                    assert!(
                        after >= before.min(r) - 0.5,
                        "{at}: a curve cut into a tyre"
                    );
                }
            }
            for i in 0..out.len() {
                for j in i + 1..out.len() {
                    let touching = joints.iter().any(|jt| jt.has_curve(i) && jt.has_curve(j));
                    if !touching {
                        assert!(
                            cross_count(&out[i], &out[j]) <= cross_count(&shapes[i], &shapes[j]),
                            "{at}: `{}` and `{}` cross",
                            d.curves[i].label,
                            d.curves[j].label
                        );
                    }
                }
            }
            let rocker = d.curves.iter().find(|c| c.label == "rocker_line").unwrap();
            let ys: Vec<f64> = rocker
                .target_or_source()
                .points()
                .iter()
                .map(|p| p.y)
                .collect();
            let ys0: Vec<f64> = rocker.source.points().iter().map(|p| p.y).collect();
            assert_eq!(ys, ys0, "{at}: the rocker changed height");
            // Wheels are data the rules never write.
            assert_eq!(d.meta["wheels"], src.meta["wheels"]);
        }
    }
}

#[test]
fn unrelated_curves_are_unchanged() {
    let d = run(&[("character", "sportiness".into()), ("amount", 1.0.into())]);
    for l in [
        "hood_line",
        "windshield_line",
        "belt_line",
        "rocker_line",
        "headlight_contour",
        "front_profile",
    ] {
        let c = d.curves.iter().find(|c| c.label == l).unwrap();
        assert!(c.target.is_none(), "sportiness changed {l}");
    }
    for l in [
        "roof_line",
        "shoulder_line",
        "wheel_arch_front",
        "wheel_arch_rear",
        "rear_profile",
    ] {
        let c = d.curves.iter().find(|c| c.label == l).unwrap();
        assert!(c.target.is_some(), "sportiness left {l} alone");
    }
}

#[test]
fn a_document_without_the_labels_is_skipped_with_notes() {
    let mut doc = car_document();
    doc.curves.retain(|c| c.label == "rocker_line");
    doc.meta.remove("wheels");
    let p = params(&[("character", "sportiness".into()), ("amount", 1.0.into())]);
    let d = edit_document(doc.clone(), &p, &files(), &Host::detached()).unwrap();
    assert_eq!(d.curves, doc.curves);
    let s = skipped(&d);
    assert_eq!(s.len(), rows("sportiness").len(), "{s:?}");
    assert!(
        s.iter().any(|v| v["label"] == "roof_line"
            && v["why"].as_str().unwrap().contains("no curve labelled"))
    );
    assert!(s.iter().any(|v| v["label"] == "rear_overhang" && v["why"].as_str().unwrap().contains("wheels")));
}

#[test]
fn a_pinned_curve_is_skipped() {
    let mut doc = car_document();
    doc.curves
        .iter_mut()
        .find(|c| c.label == "roof_line")
        .unwrap()
        .fixed = true;
    let p = params(&[("character", "sportiness".into()), ("amount", 1.0.into())]);
    let d = edit_document(doc, &p, &files(), &Host::detached()).unwrap();
    let roof = d.curves.iter().find(|c| c.label == "roof_line").unwrap();
    assert!(roof.target.is_none());
    assert!(
        skipped(&d)
            .iter()
            .any(|v| v["label"] == "roof_line" && v["why"].as_str().unwrap().contains("pinned"))
    );
}

#[test]
fn proportion_edits_reach_their_values() {
    for (key, value) in [
        ("rear_overhang", -6.0),
        ("front_overhang", 8.0),
        ("roof_height", 6.0),
        ("roof_height", -6.0),
        ("windshield_slope", 6.0),
        ("wheelbase_angle", 2.0),
    ] {
        let d = run(&[(key, value.into())]);
        let a = applied(&d);
        assert!(!a.is_empty(), "{key}: {:?}", skipped(&d));
        for e in &a {
            let change = e["after"].as_f64().unwrap() - e["before"].as_f64().unwrap();
            assert!(
                (change - value).abs() < 0.02 * value.abs(),
                "{key} {value}: {e}"
            );
        }
    }
}

#[test]
fn steps_chain() {
    let once = run(&[("character", "sportiness".into()), ("amount", 0.5.into())]);
    let p = params(&[("character", "sportiness".into()), ("amount", 0.5.into())]);
    let twice = edit_document(once.clone(), &p, &files(), &Host::detached()).unwrap();
    assert_eq!(twice.meta["semantic"]["steps"].as_array().unwrap().len(), 2);
    let roof = |d: &Document| {
        let c = d.curves.iter().find(|c| c.label == "roof_line").unwrap();
        crate::measure::tension(c.target_or_source()).unwrap()
    };
    assert!(roof(&twice) > roof(&once) && roof(&once) > roof(&car_document()));
}

const MINI: &str = r#"{
  "format": 1, "id": "com.acme.rugged", "templates": ["org.restyle.car-pickup"],
  "characters": {
    "ruggedness": {"label": "Ruggedness", "rules": [
      {"row": "arches crowned", "labels": ["wheel_arch_front", "wheel_arch_rear"], "measure": "crown", "direction": "increase", "strength": 0.05},
      {"row": "roof slack", "labels": ["roof_line"], "measure": "tension", "direction": "decrease", "strength": 0.05}
    ]}
  }
}"#;

#[test]
fn a_third_party_rules_file_adds_a_character() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("rugged.rules.json");
    std::fs::write(&f, MINI).unwrap();
    let (files, bad) = rules::discover_in(&[f], &rules::known_templates());
    assert!(bad.is_empty(), "{bad:?}");
    let d = descriptor_for(&files, &[]);
    let json = serde_json::to_value(&d).unwrap();
    let choices: Vec<&str> = json["params"][0]["choices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["id"].as_str().unwrap())
        .collect();
    assert!(
        choices.contains(&"ruggedness") && choices.contains(&"sportiness"),
        "{choices:?}"
    );
    let mut doc = car_document();
    doc.meta
        .insert("template".into(), "org.restyle.car-pickup".into());
    let p = d
        .resolve([
            ("character", restyle_sdk::GivenValue::Text("ruggedness")),
            ("amount", restyle_sdk::GivenValue::Text("1")),
        ])
        .unwrap();
    let out = edit_document(doc.clone(), &p, &files, &Host::detached()).unwrap();
    assert_eq!(applied(&out).len(), 3, "{:?}", skipped(&out));
    // Not for the car-side template.
    doc.meta
        .insert("template".into(), "org.restyle.car-side".into());
    let e = edit_document(doc, &p, &files, &Host::detached())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("org.restyle.car-pickup") && e.contains("ruggedness"),
        "{e}"
    );
}

#[test]
fn bad_rules_files_name_the_file_and_the_field() {
    let t = rules::known_templates();
    for (from, to, field) in [
        (
            "\"roof_line\"]",
            "\"roof_lien\"]",
            "characters.ruggedness.rules[1].labels[0]",
        ),
        (
            "\"crown\"",
            "\"crownness\"",
            "characters.ruggedness.rules[0].measure",
        ),
        (
            "\"decrease\"",
            "\"downwards\"",
            "characters.ruggedness.rules[1].direction",
        ),
        (
            "\"strength\": 0.05}\n    ]",
            "\"strength\": -1}\n    ]",
            "characters.ruggedness.rules[1].strength",
        ),
        (
            "car-pickup\"]",
            "car-pickup\", \"com.nowhere\"]",
            "templates[1]",
        ),
        (
            "\"row\": \"roof slack\",",
            "\"row\": \"roof slack\", \"colour\": 1,",
            "characters.ruggedness.rules[1]",
        ),
    ] {
        assert!(MINI.contains(from), "{from}");
        let text = MINI.replace(from, to);
        let e = RulesFile::from_json(&text, "acme/rugged.rules.json", &t).unwrap_err();
        assert!(
            e.contains("acme/rugged.rules.json") && e.contains(field),
            "{field}: {e}"
        );
    }
    let e = RulesFile::from_json("{\n \"format\": 1,", "x.rules.json", &t).unwrap_err();
    assert!(e.contains("x.rules.json") && e.contains("line"), "{e}");
    // A UTF-8 byte-order mark is accepted.
    RulesFile::from_json(&format!("\u{feff}{MINI}"), "bom.rules.json", &t).unwrap();
}

#[test]
fn bundled_rules_cover_every_row_of_table_2() {
    let files = files();
    let ids: Vec<String> = rules::character_ids(&files)
        .into_iter()
        .map(|(i, _)| i)
        .collect();
    assert_eq!(ids, CHARACTERS);
    // Rows per character, as in the paper (soft joints count once).
    let counts: Vec<usize> = CHARACTERS
        .iter()
        .map(|c| rules::by_id(&files)[*c].rules.len())
        .collect();
    assert_eq!(counts, [5, 4, 2, 2, 4]);
}

/// The JSON Schema in docs/ names the measures and required fields the
/// reader knows.
#[test]
fn the_schema_matches_the_reader() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/rules.schema.json");
    let schema: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let rule =
        &schema["properties"]["characters"]["additionalProperties"]["properties"]["rules"]["items"];
    let measures: Vec<&str> = rule["properties"]["measure"]["enum"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(measures, rules::MEASURES.map(|(n, _)| n));
    let required: Vec<&str> = rule["required"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(required, ["row", "measure", "direction", "strength"]);
    let top: Vec<&str> = schema["required"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(top, ["format", "id", "templates", "characters"]);
    // Each top-level required field really is required by the reader.
    let t = rules::known_templates();
    let full: Value = serde_json::from_str(MINI).unwrap();
    for key in top {
        let mut v = full.clone();
        v.as_object_mut().unwrap().remove(key);
        let e = RulesFile::from_json(&v.to_string(), "x.rules.json", &t).unwrap_err();
        assert!(e.contains(key), "{key}: {e}");
    }
}

#[test]
fn a_measure_already_past_its_end_is_not_pushed_back() {
    // The shoulder line lowered through the front arch's top: they cross, the
    // gap is negative, and "tangent" (gap decreasing) has nothing to do; the
    // gap must not be pulled back to 0 by lowering the arch.
    let mut doc = car_document();
    let sh = doc
        .curves
        .iter_mut()
        .find(|c| c.label == "shoulder_line")
        .unwrap();
    for p in sh.source.points_mut() {
        p.y += 40.0;
    }
    let p = params(&[("character", "sportiness".into()), ("amount", 1.0.into())]);
    let d = edit_document(doc.clone(), &p, &files(), &Host::detached()).unwrap();
    let gap_row = "accent line tangent to the over-wheel-arch";
    for e in applied(&d).iter().filter(|e| e["row"] == gap_row) {
        assert!(e["after"].as_f64() <= e["before"].as_f64(), "{e}");
    }
    assert!(
        skipped(&d)
            .iter()
            .any(|v| v["row"] == gap_row && v["label"] == "wheel_arch_front"),
        "{:?}",
        skipped(&d)
    );
}

#[test]
fn hostile_documents_are_skipped_not_panicked() {
    let mut doc = car_document();
    // A zero-length roof, a closed windshield, a belt far off the image,
    // wheels that are not wheels.
    let p = Point::new(600.0, 100.0);
    doc.curves
        .iter_mut()
        .find(|c| c.label == "roof_line")
        .unwrap()
        .source = BezierChain::new(vec![p; 4]).unwrap();
    let ws = doc
        .curves
        .iter_mut()
        .find(|c| c.label == "windshield_line")
        .unwrap();
    let s = ws.source.start();
    ws.source = BezierChain::new(vec![
        s,
        s + Point::new(30.0, -40.0),
        s + Point::new(60.0, 0.0),
        s,
    ])
    .unwrap();
    for c in doc.curves.iter_mut().filter(|c| c.label == "belt_line") {
        for q in c.source.points_mut() {
            q.x *= 1e7;
        }
    }
    for wheels in [
        serde_json::json!("not a list"),
        serde_json::json!([{"cx": "a", "cy": 1, "r": 2}, {"cx": 1, "cy": 1, "r": -3}]),
        serde_json::json!([{"cx": 300, "cy": 380, "r": 1e300}, {"cx": 900, "cy": 380, "r": 69}]),
        serde_json::json!([{"cx": 300, "cy": 380, "r": 69}, {"cx": 300, "cy": 380, "r": 69}]),
    ] {
        doc.meta.insert("wheels".into(), wheels.clone());
        for ch in CHARACTERS {
            for (k, v) in [
                ("amount", 1.0),
                ("rear_overhang", -30.0),
                ("roof_height", 20.0),
                ("windshield_slope", -20.0),
                ("wheelbase_angle", 10.0),
            ] {
                let mut given = vec![("character", Value::from(ch))];
                given.push((k, v.into()));
                let p = params(&given);
                let d = edit_document(doc.clone(), &p, &files(), &Host::detached())
                    .unwrap_or_else(|e| panic!("{ch} {k} with wheels {wheels}: {e}"));
                restyle_sdk::curves::validate_curves(&d.curves).unwrap();
            }
        }
    }
    // No curves at all.
    let mut empty = car_document();
    empty.curves.clear();
    for (k, v) in [
        ("amount", 1.0),
        ("rear_overhang", -30.0),
        ("roof_height", 20.0),
    ] {
        let p = params(&[(k, v.into())]);
        let d = edit_document(empty.clone(), &p, &files(), &Host::detached()).unwrap();
        assert!(d.curves.is_empty() && !skipped(&d).is_empty());
    }
}

#[test]
fn an_overhang_is_never_squeezed_past_half_its_length_beyond_the_arch() {
    // −30 % of the wheelbase would squeeze the synthetic car's 90-px band
    // behind its rear arch to nothing: the rule stops at half and says so.
    let d = run(&[("rear_overhang", (-30.0).into())]);
    let a = &applied(&d)[0];
    assert!(a["limited_by"].as_str().unwrap().contains("range"), "{a}");
    let lost = (a["before"].as_f64().unwrap() - a["after"].as_f64().unwrap()) / 100.0 * 600.0;
    let band = 0.293 * 600.0 - 1.25 * 0.115 * 600.0;
    assert!(
        lost > 0.45 * band && lost < 0.5 * band + 1.0,
        "lost {lost:.1} px of a {band:.1}-px band"
    );
}

#[test]
fn broken_rules_files_never_panic() {
    let templates: Vec<restyle_sdk::Template> = rules::BUILTIN_TEMPLATES
        .iter()
        .map(|j| restyle_sdk::Template::from_json(j, "t").unwrap())
        .collect();
    let seeds = vec![rules::BUILTIN_CAR_RULES.to_owned()];
    assert!(RulesFile::from_json(&seeds[0], "seed", &templates).is_ok());
    restyle_sdk::mutate::fuzz("rules", &seeds, |t| {
        let _ = RulesFile::from_json(t, "fuzz", &templates);
    });
}
