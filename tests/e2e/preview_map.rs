//! The warp's preview map service, through the real ABI: the host loads the
//! staged plugins, opens a session for source curves, streams targets.

use restyle_host::registry::Registry;
use restyle_sdk::{BezierChain, Curve, Point};
use restyle_tests::*;

fn chain(pts: &[(f64, f64)]) -> BezierChain {
    BezierChain::new(pts.iter().map(|&(x, y)| Point::new(x, y)).collect()).unwrap()
}

fn eval(nv: &restyle_sdk::plugin::NodeValues, p: Point) -> Point {
    let loc = |lines: &[f64], x: f64| {
        let k = lines.partition_point(|&l| l <= x).clamp(1, lines.len() - 1) - 1;
        (k, (x - lines[k]) / (lines[k + 1] - lines[k]))
    };
    let ((i, tx), (j, ty)) = (loc(&nv.xs, p.x), loc(&nv.ys, p.y));
    let n = nv.xs.len();
    let v = |i: usize, j: usize| nv.values[j * n + i];
    (v(i, j) * (1.0 - tx) + v(i + 1, j) * tx) * (1.0 - ty)
        + (v(i, j + 1) * (1.0 - tx) + v(i + 1, j + 1) * tx) * ty
}

#[test]
fn warp_preview_map_follows_streamed_targets() {
    let _ = restyle_bin();
    let reg = Registry::load_from(vec![profile_dir().join("plugins")]);
    let (_, desc) = reg.find("warp").unwrap();
    let params = desc.resolve([]).unwrap();
    let src = chain(&[(20.0, 60.0), (70.0, 60.0), (130.0, 60.0), (180.0, 60.0)]);
    let mut curve = Curve::new("belt", src.clone());
    let preview = reg
        .open_map("warp", 200, 120, &[curve.clone()], &params)
        .unwrap();
    for lift in [4.0, 10.0, 16.0] {
        let target = chain(&[
            (20.0, 60.0),
            (70.0, 60.0 - lift),
            (130.0, 60.0 - lift),
            (180.0, 60.0),
        ]);
        curve.target = Some(target.clone());
        let nv = preview.update(std::slice::from_ref(&curve)).unwrap();
        let got = eval(&nv, src.eval(0.5));
        assert!(
            got.distance(target.eval(0.5)) < 0.05,
            "lift {lift}: {got:?}"
        );
        // Corners stay.
        assert_eq!(nv.values[0], Point::new(0.0, 0.0));
    }
}

#[test]
fn a_filter_without_a_preview_map_says_so() {
    let _ = restyle_bin();
    let reg = Registry::load_from(vec![profile_dir().join("plugins")]);
    let (_, desc) = reg.find("overlay").unwrap();
    let params = desc.resolve([]).unwrap();
    let e = reg
        .open_map("overlay", 10, 10, &[], &params)
        .err()
        .expect("no map");
    assert!(e.to_string().contains("offers no preview map"), "{e}");
}
