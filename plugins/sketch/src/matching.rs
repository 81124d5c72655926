//! Which rendering curve corresponds to which sketch curve: by label.

use restyle_sdk::{BezierChain, Curve};

/// A curve found in both: the rendering's shape and the sketch's.
#[derive(Clone, Debug)]
pub struct Matched {
    /// The shared label.
    pub label: String,
    /// Where it is in the rendering (its `source`).
    pub rendering: BezierChain,
    /// Where it is in the sketch (its target if it has one, as a curve
    /// adjusted by hand in the window keeps it, else its source).
    pub sketch: BezierChain,
}

/// What label matching found.
#[derive(Clone, Debug, Default)]
pub struct Matching {
    /// Curves in both, in the sketch's order.
    pub matched: Vec<Matched>,
    /// Labels only the rendering has.
    pub only_rendering: Vec<String>,
    /// Labels only the sketch has.
    pub only_sketch: Vec<String>,
}

/// A curve's label; its id when it has none (hand-made curves files).
pub fn key(c: &Curve) -> &str {
    if c.label.is_empty() { &c.id } else { &c.label }
}

/// Pair curves by label. A label used several times on both sides pairs
/// its k-th rendering curve with its k-th sketch curve; the rest are
/// unmatched.
pub fn match_curves(rendering: &[Curve], sketch: &[Curve]) -> Matching {
    let mut used = vec![false; rendering.len()];
    let mut out = Matching::default();
    for s in sketch {
        let found = rendering
            .iter()
            .enumerate()
            .find(|(i, r)| !used[*i] && key(r) == key(s));
        match found {
            Some((i, r)) => {
                used[i] = true;
                out.matched.push(Matched {
                    label: key(s).to_owned(),
                    rendering: r.source.clone(),
                    sketch: s.target_or_source().clone(),
                });
            }
            None => out.only_sketch.push(key(s).to_owned()),
        }
    }
    out.only_rendering = rendering
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(r, _)| key(r).to_owned())
        .collect();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use restyle_sdk::Point;

    fn curve(id: &str, label: &str) -> Curve {
        let p = |x: f64| Point::new(x, 0.0);
        let mut c = Curve::new(
            id,
            BezierChain::new(vec![p(0.0), p(1.0), p(2.0), p(3.0)]).unwrap(),
        );
        c.label = label.into();
        c
    }

    #[test]
    fn labels_pair_in_order_and_leftovers_are_named() {
        let r = [
            curve("a", "roof"),
            curve("b", "arch"),
            curve("c", "arch"),
            curve("d", ""),
        ];
        let s = [
            curve("x", "arch"),
            curve("y", "roof"),
            curve("d", ""),
            curve("z", "belt"),
        ];
        let m = match_curves(&r, &s);
        let labels: Vec<&str> = m.matched.iter().map(|m| m.label.as_str()).collect();
        assert_eq!(labels, ["arch", "roof", "d"]);
        assert_eq!(m.only_sketch, ["belt"]);
        assert_eq!(m.only_rendering, ["arch"]);
    }
}
