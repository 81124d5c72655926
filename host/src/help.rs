//! Text generated from filter descriptors: `apply FILTER --help` and the
//! `plugins` listing.

use restyle_sdk::descriptor::{ParamKind, Requirement};
use restyle_sdk::{FilterDescriptor, ParamSpec};

use crate::registry::Registry;

fn placeholder(p: &ParamSpec) -> &'static str {
    match &p.kind {
        ParamKind::Float { .. } => "<number>",
        ParamKind::Int { .. } => "<integer>",
        ParamKind::Bool { .. } => "<true|false>",
        ParamKind::Choice { .. } => "<choice>",
        ParamKind::CurveLabel { .. } => "<label>",
        ParamKind::File { .. } => "<path>",
        ParamKind::Text { .. } | ParamKind::Unknown => "<text>",
    }
}

fn detail(p: &ParamSpec) -> Vec<String> {
    let mut lines = Vec::new();
    if !p.doc.is_empty() {
        lines.push(p.doc.clone());
    }
    match &p.kind {
        ParamKind::Float {
            default,
            min,
            max,
            ui_range,
            unit,
        } => {
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            lines.push(format!("range {min} to {max}{unit}, default {default}"));
            if let Some([lo, hi]) = ui_range {
                lines.push(format!("useful range {lo} to {hi}{unit}"));
            }
        }
        ParamKind::Int {
            default,
            min,
            max,
            ui_range,
            unit,
        } => {
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            lines.push(format!("range {min} to {max}{unit}, default {default}"));
            if let Some([lo, hi]) = ui_range {
                lines.push(format!("useful range {lo} to {hi}{unit}"));
            }
        }
        ParamKind::Choice { default, choices } => {
            for c in choices {
                let mark = if &c.id == default { " (default)" } else { "" };
                lines.push(format!("  {}: {}{mark}", c.id, c.label));
            }
        }
        ParamKind::Bool { default } => lines.push(format!("default {default}")),
        ParamKind::CurveLabel { default }
        | ParamKind::File { default }
        | ParamKind::Text { default } => {
            if !default.is_empty() {
                lines.push(format!("default \"{default}\""));
            }
        }
        ParamKind::Unknown => lines.push("a parameter kind this host does not know".into()),
    }
    lines
}

/// The generated `--help` of a filter.
pub fn filter_help(d: &FilterDescriptor) -> String {
    let mut s = format!("{} — {}\n", d.id, d.label);
    if !d.doc.is_empty() {
        s.push('\n');
        s.push_str(d.doc.trim_end());
        s.push('\n');
    }
    let inputs: String = d
        .inputs
        .iter()
        .map(|i| {
            let mut one = format!("{}=FILE", i.id);
            match i.curves {
                Requirement::Required => one.push_str(&format!(" {}=FILE", i.curves_key())),
                Requirement::Optional => one.push_str(&format!(" [{}=FILE]", i.curves_key())),
                Requirement::None => {}
            }
            if i.required {
                format!(" {one}")
            } else {
                format!(" [{one}]")
            }
        })
        .collect();
    s.push_str(&format!(
        "\nUsage: restyle apply {} IN -o OUT [--curves FILE] [--save-curves FILE]{inputs} [key=value ...]\n",
        d.id
    ));
    if !d.inputs.is_empty() {
        s.push_str("\nInputs (a pipeline step takes the same keys, paths relative to the file):\n");
        for i in &d.inputs {
            let need = if i.required { "required" } else { "optional" };
            s.push_str(&format!("  {}=<path>  {} ({need})\n", i.id, i.label));
            if !i.doc.is_empty() {
                s.push_str(&format!("        {}\n", i.doc));
            }
            match i.curves {
                Requirement::None => {}
                r => s.push_str(&format!(
                    "  {}=<path>  its curves file ({})\n",
                    i.curves_key(),
                    if r == Requirement::Required {
                        "required"
                    } else {
                        "optional"
                    }
                )),
            }
        }
    }
    if d.params.is_empty() {
        s.push_str("\nThis filter takes no parameters.\n");
        return s;
    }
    s.push_str("\nParameters:\n");
    for p in &d.params {
        s.push_str(&format!("  {}={}  {}\n", p.key, placeholder(p), p.label));
        for line in detail(p) {
            s.push_str(&format!("        {line}\n"));
        }
    }
    s
}

/// The `plugins` listing as text.
pub fn plugins_text(reg: &Registry) -> String {
    let mut s = String::new();
    for p in &reg.plugins {
        s.push_str(&format!(
            "{} {}  ({})\n",
            p.name,
            p.version,
            p.path.display()
        ));
        for f in &p.filters {
            s.push_str(&format!("  {:<12} {}\n", f.id, f.label));
            for i in &f.inputs {
                let need = if i.required { "required" } else { "optional" };
                s.push_str(&format!("      input {} ({need}): {}\n", i.id, i.label));
            }
            for prm in &f.params {
                s.push_str(&format!("      {}\n", prm.summary()));
            }
        }
    }
    if reg.plugins.is_empty() {
        s.push_str("no plugins found\n");
    }
    let dirs: Vec<String> = reg
        .search_path
        .iter()
        .map(|d| d.display().to_string())
        .collect();
    s.push_str(&format!("searched: {}\n", dirs.join(", ")));
    s
}

/// The `plugins --json` listing.
pub fn plugins_json(reg: &Registry) -> serde_json::Value {
    use serde_json::json;
    json!({
        "abi_version": restyle_sdk::ABI_VERSION,
        "search_path": reg.search_path,
        "plugins": reg.plugins.iter().map(|p| json!({
            "name": p.name,
            "version": p.version,
            "path": p.path,
            "filters": p.filters,
        })).collect::<Vec<_>>(),
        "rejected": reg.rejected.iter().map(|r| json!({
            "path": r.path,
            "reason": r.reason,
            "refused": r.is_plugin,
        })).collect::<Vec<_>>(),
        "warnings": reg.warnings,
    })
}
