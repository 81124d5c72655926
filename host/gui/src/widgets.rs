//! Filter panels generated from descriptors: each parameter kind maps to
//! one widget, so a third party's plugin gets a panel with no GUI code.

use restyle_sdk::descriptor::{ParamKind, ParamSpec};
use serde_json::Value;

/// The widget a parameter gets.
#[derive(Clone, Debug, PartialEq)]
pub enum Widget {
    /// A slider over the descriptor's UI range (else its hard range),
    /// clamped to the hard range, with the unit as suffix.
    Slider {
        /// Slider range.
        range: [f64; 2],
        /// Hard range (typed values are clamped to it).
        hard: [f64; 2],
        /// Whole numbers only.
        integer: bool,
        /// Suffix (`px`, `%`, `°`, ...).
        unit: String,
    },
    /// On or off.
    Checkbox,
    /// One of these `(id, label)`.
    Choice(Vec<(String, String)>),
    /// A curve label, picked from those in the document (empty = all).
    CurveLabel,
    /// A path, with a file picker.
    File,
    /// Free text.
    Text,
}

/// Whether a range is too wide for a linear slider to be usable.
fn is_wide(range: [f64; 2]) -> bool {
    range[0] >= 0.0 && range[1] > 1000.0 * range[0].max(1.0)
}

/// The widget for a parameter.
pub fn widget_for(spec: &ParamSpec) -> Widget {
    match &spec.kind {
        ParamKind::Float {
            min,
            max,
            ui_range,
            unit,
            ..
        } => Widget::Slider {
            range: ui_range.unwrap_or([*min, *max]),
            hard: [*min, *max],
            integer: false,
            unit: unit.clone(),
        },
        ParamKind::Int {
            min,
            max,
            ui_range,
            unit,
            ..
        } => Widget::Slider {
            range: ui_range
                .map(|[a, b]| [a as f64, b as f64])
                .unwrap_or([*min as f64, *max as f64]),
            hard: [*min as f64, *max as f64],
            integer: true,
            unit: unit.clone(),
        },
        ParamKind::Bool { .. } => Widget::Checkbox,
        ParamKind::Choice { choices, .. } => Widget::Choice(
            choices
                .iter()
                .map(|c| (c.id.clone(), c.label.clone()))
                .collect(),
        ),
        ParamKind::CurveLabel { .. } => Widget::CurveLabel,
        ParamKind::File { .. } => Widget::File,
        ParamKind::Text { .. } | ParamKind::Unknown => Widget::Text,
    }
}

/// Draw the widget for `spec` editing `value`; whether it changed.
/// `labels` are the curve labels in the document, for curve-label
/// parameters; `pick_file` is called when the file button is pressed.
pub fn show(
    ui: &mut egui::Ui,
    spec: &ParamSpec,
    value: &mut Value,
    labels: &[String],
    pick_file: &mut dyn FnMut(&mut String),
) -> bool {
    let label = if spec.label.is_empty() {
        &spec.key
    } else {
        &spec.label
    };
    let mut changed = false;
    let response = match widget_for(spec) {
        Widget::Slider {
            range,
            hard,
            integer,
            unit,
        } => {
            let mut v = value.as_f64().unwrap_or(range[0]);
            let suffix = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            let r = ui.add(
                egui::Slider::new(&mut v, range[0]..=range[1])
                    .text(label)
                    .suffix(suffix)
                    .logarithmic(is_wide(range))
                    .integer_or(integer)
                    .clamping(egui::SliderClamping::Never),
            );
            if r.changed() {
                let v = v.clamp(hard[0], hard[1]);
                *value = if integer {
                    Value::from(v.round() as i64)
                } else {
                    Value::from(v)
                };
                changed = true;
            }
            r
        }
        Widget::Checkbox => {
            let mut b = value.as_bool().unwrap_or(false);
            let r = ui.checkbox(&mut b, label);
            if r.changed() {
                *value = Value::from(b);
                changed = true;
            }
            r
        }
        Widget::Choice(choices) => {
            let mut cur = value.as_str().unwrap_or_default().to_owned();
            let shown = choices
                .iter()
                .find(|(id, _)| *id == cur)
                .map(|(_, l)| l.clone())
                .unwrap_or_else(|| cur.clone());
            // Long choice names are shortened in the closed box (the list
            // shows them whole), so the panel keeps its width.
            let r = egui::ComboBox::new(&spec.key, label)
                .selected_text(shorten(&shown, 30))
                .show_ui(ui, |ui| {
                    for (id, l) in &choices {
                        ui.selectable_value(&mut cur, id.clone(), l);
                    }
                })
                .response;
            if value.as_str() != Some(cur.as_str()) {
                *value = Value::from(cur);
                changed = true;
            }
            r
        }
        Widget::CurveLabel => {
            let mut cur = value.as_str().unwrap_or_default().to_owned();
            let r = egui::ComboBox::from_label(label)
                .selected_text(
                    if cur.is_empty() {
                        "all curves"
                    } else {
                        cur.as_str()
                    }
                    .to_owned(),
                )
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut cur, String::new(), "all curves");
                    for l in labels {
                        ui.selectable_value(&mut cur, l.clone(), l);
                    }
                })
                .response;
            if value.as_str() != Some(cur.as_str()) {
                *value = Value::from(cur);
                changed = true;
            }
            r
        }
        Widget::File | Widget::Text => {
            let is_file = matches!(widget_for(spec), Widget::File);
            let mut s = value.as_str().unwrap_or_default().to_owned();
            let r = ui
                .horizontal(|ui| {
                    let r = ui.add(egui::TextEdit::singleline(&mut s).desired_width(160.0));
                    if is_file && ui.button("…").on_hover_text("Choose a file").clicked() {
                        pick_file(&mut s);
                    }
                    ui.label(label);
                    r
                })
                .inner;
            if value.as_str() != Some(s.as_str()) {
                *value = Value::from(s);
                changed = true;
            }
            r
        }
    };
    if !spec.doc.is_empty() {
        response.on_hover_text(&spec.doc);
    }
    changed
}

/// At most `n` characters, with an ellipsis when cut.
fn shorten(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_owned()
    } else {
        let mut t: String = s.chars().take(n - 1).collect();
        t.push('…');
        t
    }
}

trait IntegerOr {
    fn integer_or(self, integer: bool) -> Self;
}

impl IntegerOr for egui::Slider<'_> {
    fn integer_or(self, integer: bool) -> Self {
        if integer { self.integer() } else { self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use restyle_sdk::descriptor::ParamSpec;

    #[test]
    fn every_parameter_kind_maps_to_its_widget() {
        let f = ParamSpec::float("amount", "Amount", 0.5, -1.0, 1.0);
        assert_eq!(
            widget_for(&f),
            Widget::Slider {
                range: [-1.0, 1.0],
                hard: [-1.0, 1.0],
                integer: false,
                unit: String::new()
            }
        );
        let mut i = ParamSpec::int("mesh_step", "Mesh step", 8, 1, 512);
        if let ParamKind::Int { ui_range, unit, .. } = &mut i.kind {
            *ui_range = Some([2, 64]);
            *unit = "px".into();
        }
        assert_eq!(
            widget_for(&i),
            Widget::Slider {
                range: [2.0, 64.0],
                hard: [1.0, 512.0],
                integer: true,
                unit: "px".into()
            }
        );
        assert_eq!(
            widget_for(&ParamSpec::bool("debug", "Debug", false)),
            Widget::Checkbox
        );
        let c = ParamSpec::choice(
            "joints",
            "Joints",
            "follow",
            &[("follow", "Follow"), ("pin", "Pin")],
        );
        assert_eq!(
            widget_for(&c),
            Widget::Choice(vec![
                ("follow".into(), "Follow".into()),
                ("pin".into(), "Pin".into())
            ])
        );
        let mut file = f.clone();
        file.kind = ParamKind::File {
            default: String::new(),
        };
        assert_eq!(widget_for(&file), Widget::File);
        file.kind = ParamKind::Unknown;
        assert_eq!(
            widget_for(&file),
            Widget::Text,
            "a newer sdk's kind is edited as text"
        );
        file.kind = ParamKind::CurveLabel {
            default: String::new(),
        };
        assert_eq!(widget_for(&file), Widget::CurveLabel);
    }

    #[test]
    fn long_choice_names_are_shortened_in_the_closed_box() {
        assert_eq!(shorten("Harmonic", 30), "Harmonic");
        let s = shorten("Harmonic (local; may kink across a moved curve)", 30);
        assert_eq!(s.chars().count(), 30);
        assert!(s.ends_with('…'));
    }

    #[test]
    fn only_wide_positive_ranges_get_a_logarithmic_slider() {
        assert!(is_wide([1.0, 100_000.0]));
        assert!(!is_wide([-1.0, 1.0]));
        assert!(!is_wide([0.0, 100.0]));
    }
}
