//! # restyle-semantic
//!
//! The `semantic` filter (paper §4.1, Table 2): turns a character and an
//! amount — "sportier, 0.6" — and proportion edits a stylist asks for by
//! name (rear overhang, roof height, windshield slope, ...) into edited
//! target curves. Pixels are untouched; a following `warp` makes the image.
//!
//! ## How the parts fit
//! - [`rules`]: the rules as data (`templates/*.rules.json`): which labels
//!   each character touches, by which measure, which way, how strongly.
//!   The descriptor's `character` choices come from the files found.
//! - [`measure`]: each stylist's word (tensed, sharp, crowned, accelerated,
//!   soft joint, sloped, convex, round) as a number on a Bézier chain.
//! - [`shape`]: one edit per measure, driven by a single knob.
//! - [`car`]: what the rules read about the car (wheels, which way is the
//!   back, length, height) from `meta` and the curves.
//! - [`edit`]: per rule, the knob that moves the measure by
//!   `amount × strength`, held back by [`invariants`] (lines that met still
//!   meet, no tyre cut, no new crossing, the ground line's height, a move
//!   limit), then reported in `meta.semantic`.
//! - [`synthetic`]: a labelled synthetic car, for tests and the docs'
//!   figures.
//!
//! Joints (which curve ends meet, moving them together) are the sdk's
//! [`restyle_sdk::joints`], shared with the window and the warp.

pub mod car;
pub mod edit;
pub mod invariants;
pub mod measure;
pub mod rules;
pub mod shape;
pub mod synthetic;

use restyle_sdk::{Document, Error, FilterDescriptor, Host, ParamSpec, Params, Plugin};
use serde_json::{Value, json};

use crate::car::Car;
use crate::edit::Editor;
use crate::rules::{Direction, Measure, Outward, Roles, Rule, RulesFile};

/// The proportion edits: key, label, unit, range (±), measure.
pub const PROPORTIONS: [(&str, &str, &str, f64, Measure); 5] = [
    (
        "rear_overhang",
        "Rear overhang",
        "% of wheelbase",
        30.0,
        Measure::RearOverhang,
    ),
    (
        "front_overhang",
        "Front overhang",
        "% of wheelbase",
        30.0,
        Measure::FrontOverhang,
    ),
    (
        "roof_height",
        "Roof height",
        "% of car height",
        20.0,
        Measure::RoofHeight,
    ),
    (
        "windshield_slope",
        "Windshield slope",
        "°",
        20.0,
        Measure::Slope,
    ),
    (
        "wheelbase_angle",
        "Key lines' angle to the wheelbase",
        "°",
        10.0,
        Measure::Wedge,
    ),
];

/// The `semantic` descriptor, with the characters of these rules files.
pub fn descriptor_for(files: &[RulesFile], broken: &[String]) -> FilterDescriptor {
    let ids = rules::character_ids(files);
    let choices: Vec<(&str, &str)> = ids.iter().map(|(i, l)| (i.as_str(), l.as_str())).collect();
    let default = if ids.iter().any(|(i, _)| i == "sportiness") {
        "sportiness"
    } else {
        choices.first().map(|c| c.0).unwrap_or("")
    };
    let mut character_doc = String::from(
        "the aesthetic character to strengthen (amount > 0) or weaken (< 0); characters come \
         from the rules files beside the templates (docs/semantic-rules.md)",
    );
    for b in broken {
        character_doc.push_str(&format!("; not read: {b}"));
    }
    let mut d = FilterDescriptor::new(
        "semantic",
        "Semantic editing",
        "Edits the target curves for a character (sportiness, dynamism, aggressiveness, \
         elegance, friendliness: the paper's Table 2) and for named proportion edits. Reads the \
         labelled curves, meta.wheels and meta.keypoints (as detect writes them) and writes only \
         targets; follow it with warp. Lines that met still meet, wheels are never cut into, no \
         new crossings, the rocker keeps its height; meta.semantic reports each rule's measure \
         before and after, and what was skipped.",
    )
    .param(ParamSpec::choice("character", "Character", default, &choices).doc(&character_doc))
    .param(ParamSpec::float("amount", "Amount", 0.0, -1.0, 1.0).doc(
        "how much of the character: 1 = each rule's full-scale change, −1 = the opposite, 0 = none",
    ));
    for (key, label, unit, range, _) in PROPORTIONS {
        let doc = match key {
            "rear_overhang" => {
                "change of the rear overhang (rear wheel centre to the body's back end), + longer"
            }
            "front_overhang" => {
                "change of the front overhang (front wheel centre to the body's front end), + longer"
            }
            "roof_height" => {
                "change of the roof's height above the ground, + higher (the glasshouse above the belt line stretches)"
            }
            "windshield_slope" => {
                "change of the windshield's angle from the vertical, + more raked (its top moves back)"
            }
            _ => {
                "change of the key lines' angle to the wheelbase line, + rising more towards the back (a wedge)"
            }
        };
        d = d.param(
            ParamSpec::float(key, label, 0.0, -range, range)
                .unit(unit)
                .doc(doc),
        );
    }
    d
}

/// The descriptor with the rules files found now.
pub fn descriptor() -> FilterDescriptor {
    let (files, broken) = rules::discover();
    descriptor_for(&files, &broken)
}

/// A rule for one proportion edit of `value` (in the parameter's unit).
fn proportion_rule(key: &str, measure: Measure, value: f64, roles: &Roles) -> Rule {
    let labels = match measure {
        Measure::Slope => roles.windshield.iter().cloned().collect(),
        Measure::Wedge => roles.key_lines.clone(),
        _ => Vec::new(),
    };
    Rule {
        row: format!("{key} {value:+}"),
        labels,
        measure,
        direction: if value >= 0.0 {
            Direction::Increase
        } else {
            Direction::Decrease
        },
        strength: value.abs(),
        to: None,
        outward_from: Outward::Body,
        // Asked for by number: no move limit beyond the parameter's range.
        max_move: f64::INFINITY,
    }
}

/// Run `semantic` with these rules files on a document.
pub fn edit_document(
    mut doc: Document,
    params: &Params,
    files: &[RulesFile],
    host: &Host<'_>,
) -> Result<Document, Error> {
    let amount = params.f64("amount").unwrap_or(0.0);
    let character = params.str("character").unwrap_or("sportiness").to_owned();
    let template = doc
        .meta
        .get("template")
        .and_then(Value::as_str)
        .map(str::to_owned);
    let chosen = if amount != 0.0 {
        Some(rules::pick(files, &character, template.as_deref())?)
    } else {
        None
    };
    let roles = match chosen {
        Some((f, _)) => f.roles.clone(),
        None => rules::default_roles(files, template.as_deref()),
    };
    let shapes = car::shapes(&doc.curves);
    let car = Car::read(&doc, &shapes);
    let mut ed = Editor::new(&doc.curves, car, &roles);
    if let Some((_, ch)) = chosen {
        let n = ch.rules.len();
        for (i, rule) in ch.rules.iter().enumerate() {
            host.check_cancelled()?;
            host.progress(i as f32 / (n + 1) as f32, &rule.row);
            ed.apply(&character, rule, amount);
        }
    }
    for (key, _, _, _, measure) in PROPORTIONS {
        let v = params.f64(key).unwrap_or(0.0);
        if v != 0.0 {
            host.check_cancelled()?;
            ed.apply(key, &proportion_rule(key, measure, v, &roles), 1.0);
        }
    }
    let mut changed = 0;
    for (c, s) in doc.curves.iter_mut().zip(&ed.shapes) {
        if s != c.target_or_source() {
            c.target = Some(s.clone());
            changed += 1;
        }
    }
    let sem = doc
        .meta
        .entry("semantic")
        .or_insert_with(|| json!({"steps": [], "applied": [], "skipped": []}));
    if !sem.is_object() {
        *sem = json!({"steps": [], "applied": [], "skipped": []});
    }
    let push = |sem: &mut Value, key: &str, items: Vec<Value>| {
        let slot = &mut sem[key];
        if !slot.is_array() {
            *slot = json!([]);
        }
        slot.as_array_mut().expect("array").extend(items);
    };
    let mut step = json!({"character": character, "amount": amount});
    for (key, ..) in PROPORTIONS {
        if let Some(v) = params.f64(key).filter(|v| *v != 0.0) {
            step[key] = json!(v);
        }
    }
    if let Some((f, _)) = chosen {
        step["rules"] = json!(f.origin);
    }
    push(sem, "steps", vec![step]);
    push(
        sem,
        "applied",
        ed.applied.iter().map(edit::Applied::to_json).collect(),
    );
    push(
        sem,
        "skipped",
        ed.skipped.iter().map(edit::Skipped::to_json).collect(),
    );
    for s in &ed.skipped {
        host.info(&format!(
            "semantic: skipped `{}` on {}: {}",
            s.row, s.label, s.why
        ));
    }
    let asked = amount != 0.0
        || PROPORTIONS
            .iter()
            .any(|p| params.f64(p.0).unwrap_or(0.0) != 0.0);
    if asked && changed == 0 {
        host.warn(
            "semantic changed no curve: every rule was skipped (see meta.semantic.skipped; the \
             document needs labelled curves, as detect writes them)",
        );
    }
    host.progress(1.0, "targets edited");
    Ok(doc)
}

/// The exported plugin.
#[derive(Default)]
pub struct SemanticPlugin;

impl Plugin for SemanticPlugin {
    fn filters(&self) -> Vec<FilterDescriptor> {
        vec![descriptor()]
    }

    fn apply(
        &self,
        filter: &str,
        doc: Document,
        params: &Params,
        host: &Host<'_>,
    ) -> Result<Document, Error> {
        if filter != "semantic" {
            return Err(format!("restyle-semantic has no filter \"{filter}\"").into());
        }
        let (files, broken) = rules::discover();
        if !broken.is_empty() {
            return Err(format!("rules files that do not read:\n{}", broken.join("\n")).into());
        }
        edit_document(doc, params, &files, host)
    }
}

restyle_sdk::export_plugin!(SemanticPlugin);

#[cfg(test)]
mod tests;
