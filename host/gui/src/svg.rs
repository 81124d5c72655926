//! Curves as SVG paths, so a designer can take them into Inkscape or
//! Illustrator and bring edited ones back.
//!
//! Export writes two groups, `restyle-source` and `restyle-target`, one
//! `<path>` per curve whose `data-curve` is the curve's id (and
//! `data-label`, `data-fixed`); the picture's size is the view box. Import
//! reads any SVG: paths inside a `restyle-target` group become targets of
//! the curve they name; every other path is a source — of the named curve,
//! or a new curve (a path drawn from scratch). Transforms on paths and
//! their groups are applied; lines, quadratics and arcs become cubics; a
//! path with several sub-paths gives a curve each.

use std::fmt::Write;

use restyle_sdk::Curve;
use restyle_sdk::geometry::{BezierChain, Point};
use svgtypes::{SimplePathSegment, SimplifyingPathParser, Transform};

/// Group id of the source paths.
pub const SOURCE_GROUP: &str = "restyle-source";
/// Group id of the target paths.
pub const TARGET_GROUP: &str = "restyle-target";

fn path_data(chain: &BezierChain) -> String {
    let p = chain.points();
    let mut d = format!("M {} {}", p[0].x, p[0].y);
    for s in p[1..].chunks_exact(3) {
        let _ = write!(
            d,
            " C {} {} {} {} {} {}",
            s[0].x, s[0].y, s[1].x, s[1].y, s[2].x, s[2].y
        );
    }
    d
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The curves of a `width × height` picture as an SVG document.
pub fn export(curves: &[Curve], width: u32, height: u32) -> String {
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\">\n"
    );
    for (group, colour, target) in [
        (SOURCE_GROUP, "#1f6feb", false),
        (TARGET_GROUP, "#2da44e", true),
    ] {
        let _ = writeln!(
            s,
            "  <g id=\"{group}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\">"
        );
        for c in curves {
            let chain = if target {
                match &c.target {
                    Some(t) => t,
                    None => continue,
                }
            } else {
                &c.source
            };
            let _ = writeln!(
                s,
                "    <path data-curve=\"{}\" data-label=\"{}\"{} d=\"{}\"/>",
                escape(&c.id),
                escape(&c.label),
                if c.fixed { " data-fixed=\"true\"" } else { "" },
                path_data(chain)
            );
        }
        s.push_str("  </g>\n");
    }
    s.push_str("</svg>\n");
    s
}

/// One path read from an SVG.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedPath {
    /// The curve it belongs to (`data-curve`, else the element's `id`).
    pub curve: Option<String>,
    /// `data-label`, if any.
    pub label: String,
    /// Whether it was in the target group.
    pub target: bool,
    /// `data-fixed="true"`.
    pub fixed: bool,
    /// The shape, in picture coordinates.
    pub chain: BezierChain,
}

fn compose(outer: Transform, inner: Transform) -> Transform {
    Transform::new(
        outer.a * inner.a + outer.c * inner.b,
        outer.b * inner.a + outer.d * inner.b,
        outer.a * inner.c + outer.c * inner.d,
        outer.b * inner.c + outer.d * inner.d,
        outer.a * inner.e + outer.c * inner.f + outer.e,
        outer.b * inner.e + outer.d * inner.f + outer.f,
    )
}

fn apply(t: Transform, x: f64, y: f64) -> Point {
    Point::new(t.a * x + t.c * y + t.e, t.b * x + t.d * y + t.f)
}

/// Parse path data into chains (one per sub-path with at least one
/// segment), under transform `t`.
fn chains_of(d: &str, t: Transform) -> Result<Vec<BezierChain>, String> {
    let mut out = Vec::new();
    let mut pts: Vec<Point> = Vec::new();
    let mut start = Point::default();
    let finish = |pts: &mut Vec<Point>, out: &mut Vec<BezierChain>| {
        if pts.len() >= 4
            && let Ok(c) = BezierChain::new(std::mem::take(pts))
        {
            out.push(c);
        }
        pts.clear();
    };
    let line = |pts: &mut Vec<Point>, to: Point| {
        let from = *pts.last().expect("a path starts with M");
        pts.extend([from.lerp(to, 1.0 / 3.0), from.lerp(to, 2.0 / 3.0), to]);
    };
    for seg in SimplifyingPathParser::from(d) {
        let seg = seg.map_err(|e| format!("path data: {e}"))?;
        if pts.is_empty() && !matches!(seg, SimplePathSegment::MoveTo { .. }) {
            return Err("path data must start with a move (M)".into());
        }
        match seg {
            SimplePathSegment::MoveTo { x, y } => {
                finish(&mut pts, &mut out);
                start = apply(t, x, y);
                pts.push(start);
            }
            SimplePathSegment::LineTo { x, y } => line(&mut pts, apply(t, x, y)),
            SimplePathSegment::CurveTo {
                x1,
                y1,
                x2,
                y2,
                x,
                y,
            } => pts.extend([apply(t, x1, y1), apply(t, x2, y2), apply(t, x, y)]),
            SimplePathSegment::Quadratic { x1, y1, x, y } => {
                // Degree elevation: exact.
                let from = *pts.last().expect("after a move");
                let (q, to) = (apply(t, x1, y1), apply(t, x, y));
                pts.extend([from.lerp(q, 2.0 / 3.0), to.lerp(q, 2.0 / 3.0), to]);
            }
            SimplePathSegment::ClosePath => {
                let last = *pts.last().expect("after a move");
                if last.distance(start) > 1e-9 {
                    line(&mut pts, start);
                }
                finish(&mut pts, &mut out);
            }
        }
    }
    finish(&mut pts, &mut out);
    Ok(out)
}

fn transform_of(node: roxmltree::Node) -> Result<Transform, String> {
    match node.attribute("transform") {
        None => Ok(Transform::default()),
        Some(s) => s
            .parse::<Transform>()
            .map_err(|e| format!("transform \"{s}\": {e}")),
    }
}

/// Every path of an SVG document. Errors name the element (by its
/// `data-curve` or `id`, else its line) and what was wrong.
pub fn import(text: &str) -> Result<Vec<ImportedPath>, String> {
    let doc = roxmltree::Document::parse(text).map_err(|e| format!("not an SVG file: {e}"))?;
    let mut out = Vec::new();
    for node in doc.descendants().filter(|n| n.has_tag_name("path")) {
        let name = node
            .attribute("data-curve")
            .or(node.attribute("id"))
            .map(str::to_owned);
        let at = || match &name {
            Some(n) => format!("path \"{n}\""),
            None => format!("path on line {}", doc.text_pos_at(node.range().start).row),
        };
        let mut t = Transform::default();
        let mut target = false;
        for a in node.ancestors() {
            t = compose(transform_of(a).map_err(|e| format!("{}: {e}", at()))?, t);
            if a.has_tag_name("g") && a.attribute("id") == Some(TARGET_GROUP) {
                target = true;
            }
        }
        let d = node.attribute("d").unwrap_or_default();
        let chains = chains_of(d, t).map_err(|e| format!("{}: {e}", at()))?;
        let many = chains.len() > 1;
        for (k, chain) in chains.into_iter().enumerate() {
            if chain.points().iter().any(|p| !p.is_finite()) {
                return Err(format!("{}: a coordinate is not a finite number", at()));
            }
            out.push(ImportedPath {
                curve: name
                    .clone()
                    .map(|n| if many { format!("{n}_{}", k + 1) } else { n }),
                label: node.attribute("data-label").unwrap_or_default().to_owned(),
                target,
                fixed: node.attribute("data-fixed") == Some("true"),
                chain,
            });
        }
    }
    Ok(out)
}

/// Bring imported paths into a curve set: a target path sets its curve's
/// target (a target naming no known curve is an error); a source path
/// replaces its curve's source, or adds a curve. Returns how many curves
/// were added and how many changed.
pub fn merge(curves: &mut Vec<Curve>, paths: Vec<ImportedPath>) -> Result<(usize, usize), String> {
    let (mut added, mut changed) = (0, 0);
    // Sources first, so a file with both halves of a new curve works.
    let (targets, sources): (Vec<_>, Vec<_>) = paths.into_iter().partition(|p| p.target);
    for p in sources {
        match p
            .curve
            .as_ref()
            .and_then(|n| curves.iter().position(|c| &c.id == n))
        {
            Some(i) => {
                curves[i].source = p.chain;
                changed += 1;
            }
            None => {
                let id = p
                    .curve
                    .unwrap_or_else(|| format!("svg_{}", curves.len() + 1));
                let mut c = Curve::new(id, p.chain);
                c.label = p.label;
                c.fixed = p.fixed;
                curves.push(c);
                added += 1;
            }
        }
    }
    for p in targets {
        let name = p.curve.unwrap_or_default();
        let Some(i) = curves.iter().position(|c| c.id == name) else {
            return Err(format!(
                "target path \"{name}\" names no curve (expected data-curve of a source path or a loaded curve)"
            ));
        };
        curves[i].target = Some(p.chain);
        changed += 1;
    }
    Ok((added, changed))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<Curve> {
        let chain = |pts: &[(f64, f64)]| {
            BezierChain::new(pts.iter().map(|&(x, y)| Point::new(x, y)).collect()).unwrap()
        };
        let mut roof = Curve::new(
            "roof",
            chain(&[
                (10.0, 50.0),
                (60.0, 20.5),
                (140.0, 20.0),
                (190.0, 50.0),
                (200.0, 60.0),
                (210.0, 70.0),
                (220.0, 90.0),
            ]),
        );
        roof.label = "roof_line".into();
        roof.target = Some(chain(&[
            (10.0, 45.0),
            (60.0, 15.0),
            (140.0, 15.0),
            (190.0, 45.0),
        ]));
        let mut rocker = Curve::new(
            "rocker & co",
            chain(&[(0.0, 100.0), (50.0, 100.0), (100.0, 100.0), (150.0, 100.0)]),
        );
        rocker.fixed = true;
        vec![roof, rocker]
    }

    #[test]
    fn export_then_import_gives_the_same_curves() {
        let curves = sample();
        let svg = export(&curves, 400, 300);
        let mut back = Vec::new();
        let (added, changed) = merge(&mut back, import(&svg).unwrap()).unwrap();
        assert_eq!((added, changed), (2, 1));
        assert_eq!(back.len(), 2);
        for (a, b) in curves.iter().zip(&back) {
            assert_eq!(a.id, b.id);
            assert_eq!(a.label, b.label);
            assert_eq!(a.fixed, b.fixed);
            assert_eq!(a.source, b.source);
            assert_eq!(a.target, b.target);
        }
    }

    #[test]
    fn transforms_lines_and_subpaths_are_read_as_an_editor_writes_them() {
        let svg = r#"<svg xmlns="http://www.w3.org/2000/svg"><g transform="translate(10,20)">
            <path id="a" transform="scale(2)" d="m 0,0 l 10,0 q 5,5 10,0 M 50 50 H 60 z"/></g></svg>"#;
        let p = import(svg).unwrap();
        assert_eq!(p.len(), 2, "two sub-paths");
        assert_eq!(p[0].curve.as_deref(), Some("a_1"));
        let c = &p[0].chain;
        assert_eq!(c.segment_count(), 2);
        assert_eq!(c.start(), Point::new(10.0, 20.0));
        assert_eq!(c.points()[3], Point::new(30.0, 20.0));
        // The quadratic's peak (t = 0.5) is at y = 2.5 (× 2, + 20).
        let top = c.eval(1.5);
        assert!(
            (top.y - 25.0).abs() < 1e-9 && (top.x - 40.0).abs() < 1e-9,
            "{top:?}"
        );
        // Closed: ends where it started.
        assert_eq!(p[1].chain.end(), p[1].chain.start());
    }

    #[test]
    fn bad_files_name_what_is_wrong() {
        assert!(
            import("not xml")
                .unwrap_err()
                .starts_with("not an SVG file")
        );
        let e = import(r#"<svg><path id="x" d="L 1 2"/></svg>"#).unwrap_err();
        assert!(e.contains("path \"x\"") && e.contains("path data"), "{e}");
        let e = import(r#"<svg><path d="M 0 0 C 1 1 2" /></svg>"#).unwrap_err();
        assert!(e.contains("line 1"), "{e}");
        let mut curves = Vec::new();
        let e = merge(
            &mut curves,
            import(&format!(
                r#"<svg><g id="{TARGET_GROUP}"><path data-curve="ghost" d="M0 0 L 1 1"/></g></svg>"#
            ))
            .unwrap(),
        )
        .unwrap_err();
        assert!(e.contains("ghost"), "{e}");
    }
}
