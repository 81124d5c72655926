//! Edges: a colour-gradient, two-scale Canny — our substitute for the
//! paper's Structured Forest Edges (SFE) + Canny, whose trained forest is
//! not available offline.
//!
//! Per scale, each RGB channel is blurred (Gaussian σ) and differentiated
//! (Sobel); the colour gradient is the largest eigenvector of the Di Zenzo
//! structure tensor, so a red–green boundary of equal brightness is still
//! an edge. Magnitudes are scale-normalised (× σ) and the larger of the two
//! scales wins per pixel: the fine scale places sharp edges precisely, the
//! coarse one keeps soft photographic edges. Then non-maximum suppression
//! across the edge, hysteresis (strong edges seed, weak ones extend) and
//! thinning to one-pixel lines.

use rayon::prelude::*;

use crate::raster::Rgbf;
use crate::tuning::NOISE_EDGE;

/// Detector settings (working-scale pixels, gradient per channel in 0..1).
#[derive(Clone, Debug)]
pub struct EdgeParams {
    /// Differentiate log(value + ε) instead of the value: contrast-
    /// invariant edges for dark, hazy photos (None: linear values).
    pub log_epsilon: Option<f32>,
    /// Blur of the fine and the coarse scale.
    pub sigmas: [f32; 2],
    /// Hysteresis: seed threshold on the scale-normalised magnitude.
    pub high: f32,
    /// Hysteresis: extension threshold.
    pub low: f32,
    /// Edges stand this many times above each scale's median gradient,
    /// the picture's noise (0: thresholds as given).
    pub noise_edge: f32,
}

impl Default for EdgeParams {
    fn default() -> Self {
        Self {
            log_epsilon: None,
            sigmas: [1.5, 3.0],
            high: 0.1,
            low: 0.04,
            noise_edge: NOISE_EDGE,
        }
    }
}

/// An edge map.
pub struct Edges {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Scale-normalised gradient magnitude.
    pub magnitude: Vec<f32>,
    /// Unit gradient direction (cos, sin), across the edge.
    pub direction: Vec<[f32; 2]>,
    /// Thin edge pixels after hysteresis.
    pub edge: Vec<bool>,
}

#[cfg(test)]
impl Edges {
    /// A `w` × `h` field with no edges, for tests to draw into.
    pub(crate) fn blank(w: usize, h: usize) -> Self {
        Self {
            width: w,
            height: h,
            magnitude: vec![0.0; w * h],
            direction: vec![[1.0, 0.0]; w * h],
            edge: vec![false; w * h],
        }
    }
}

impl Edges {
    /// Whether (x, y) is an edge pixel (false outside).
    pub fn is_edge(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.edge[y as usize * self.width + x as usize]
    }

    /// Number of edge pixels.
    pub fn count(&self) -> usize {
        self.edge.iter().filter(|&&e| e).count()
    }
}

fn gradient(rgb: &Rgbf, sigma: f32) -> (Vec<f32>, Vec<[f32; 2]>) {
    let blurred = image::imageops::blur(rgb, sigma);
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let px = blurred.as_raw();
    let at = |x: usize, y: usize, c: usize| px[(y * w + x) * 3 + c];
    let mut mag = vec![0.0f32; w * h];
    let mut ang = vec![[1.0f32, 0.0]; w * h];
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let (mut gxx, mut gyy, mut gxy) = (0.0f32, 0.0f32, 0.0f32);
            for c in 0..3 {
                let gx = (at(x + 1, y - 1, c) + 2.0 * at(x + 1, y, c) + at(x + 1, y + 1, c)
                    - at(x - 1, y - 1, c)
                    - 2.0 * at(x - 1, y, c)
                    - at(x - 1, y + 1, c))
                    / 8.0;
                let gy = (at(x - 1, y + 1, c) + 2.0 * at(x, y + 1, c) + at(x + 1, y + 1, c)
                    - at(x - 1, y - 1, c)
                    - 2.0 * at(x, y - 1, c)
                    - at(x + 1, y - 1, c))
                    / 8.0;
                gxx += gx * gx;
                gyy += gy * gy;
                gxy += gx * gy;
            }
            let d = ((gxx - gyy) * (gxx - gyy) + 4.0 * gxy * gxy).sqrt();
            let lambda = 0.5 * (gxx + gyy + d);
            mag[y * w + x] = lambda.sqrt() * sigma;
            // The major eigenvector at half the angle of (gxx − gyy, 2gxy),
            // by half-angle formulas: no atan2 and sin_cos per pixel.
            if d > 0.0 {
                let c2 = ((gxx - gyy) / d).clamp(-1.0, 1.0);
                let (c, s) = ((0.5 * (1.0 + c2)).sqrt(), (0.5 * (1.0 - c2)).sqrt());
                ang[y * w + x] = [c, if gxy < 0.0 { -s } else { s }];
            }
        }
    }
    (mag, ang)
}

/// Detect edges on a working raster.
pub fn detect(rgb: &Rgbf, p: &EdgeParams) -> Edges {
    let logged;
    let rgb = match p.log_epsilon {
        Some(eps) => {
            // Steep: near black a step of 1/100 becomes a step of about
            // 0.5, so shadowed tyres clear the usual thresholds (the gain
            // is the slope of ln(c + ε) at c = 0 relative to ln(1 + ε),
            // damped by |ln ε| / (1 + |ln ε|); measured on the evaluation
            // set's dark photo, see docs/detect.md).
            let le = eps.ln().abs();
            let k = le / (1.0 + le) / (1.0 + eps).ln();
            let mut l = rgb.clone();
            for px in l.pixels_mut() {
                for c in px.0.iter_mut() {
                    *c = ((*c + eps).ln() - eps.ln()) * k;
                }
            }
            logged = l;
            &logged
        }
        None => rgb,
    };
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    // The two scales are independent: one per core.
    let ((mut m1, a1), (mut m2, a2)) =
        rayon::join(|| gradient(rgb, p.sigmas[0]), || gradient(rgb, p.sigmas[1]));
    // Each scale's thresholds stand above its own noise: dividing its
    // magnitudes raises both thresholds alike.
    let floors = [noise_floor(&mut m1, p), noise_floor(&mut m2, p)];
    if std::env::var_os("RESTYLE_DETECT_TRACE").is_some() {
        eprintln!(
            "edge noise: fine {:.4} coarse {:.4} (threshold {})",
            floors[0], floors[1], p.high
        );
    }
    // Coarse scale only where it clearly beats the fine one, so sharp
    // edges keep their fine-scale position. Compared by each scale's
    // strongest response nearby (±3 px, the coarse blur), not pixel by
    // pixel: beside a sharp edge the fine response falls off faster, and
    // a per-pixel choice switched to the coarse scale 2 px off, a false
    // ridge along every sharp edge (a cut-out's outline came out doubled,
    // and the chains between the two ridges fell apart at junctions).
    let (n1, n2) = rayon::join(|| local_max(&m1, w, h, 3), || local_max(&m2, w, h, 3));
    let coarse: Vec<bool> = (0..w * h).map(|i| n2[i] > 1.25 * n1[i]).collect();
    let pick = |i: usize| {
        if coarse[i] {
            (m2[i], a2[i])
        } else {
            (m1[i], a1[i])
        }
    };
    let (mag, ang): (Vec<f32>, Vec<[f32; 2]>) = (0..w * h).map(pick).unzip();
    // Non-maximum suppression with interpolated neighbours across the
    // edge, each pixel against its own scale's neighbours.
    let sample = |field: &[f32], x: f32, y: f32| -> f32 {
        // floor by a biased truncation (x, y ≥ −1 here): `floor` is a libm
        // call on baseline x86-64, and NMS makes millions of these.
        let (x0, y0) = ((x + 2.0) as isize - 2, (y + 2.0) as isize - 2);
        let (fx, fy) = (x - x0 as f32, y - y0 as f32);
        let g = |xx: isize, yy: isize| {
            if xx < 0 || yy < 0 || xx as usize >= w || yy as usize >= h {
                0.0
            } else {
                field[yy as usize * w + xx as usize]
            }
        };
        g(x0, y0) * (1.0 - fx) * (1.0 - fy)
            + g(x0 + 1, y0) * fx * (1.0 - fy)
            + g(x0, y0 + 1) * (1.0 - fx) * fy
            + g(x0 + 1, y0 + 1) * fx * fy
    };
    let mut nms = vec![0.0f32; w * h];
    nms.par_chunks_mut(w.max(1))
        .enumerate()
        .filter(|(y, _)| *y >= 1 && *y + 1 < h)
        .for_each(|(y, row)| {
            let inner = w.saturating_sub(1);
            for (x, out) in row.iter_mut().enumerate().take(inner).skip(1) {
                let i = y * w + x;
                let m = mag[i];
                if m < p.low {
                    continue;
                }
                let [c, s] = ang[i];
                let (fx, fy) = (x as f32, y as f32);
                let field: &[f32] = if coarse[i] { &m2 } else { &m1 };
                if m >= sample(field, fx + c, fy + s) && m > sample(field, fx - c, fy - s) {
                    *out = m;
                }
            }
        });
    // Hysteresis: flood from strong pixels through weak ones.
    let mut edge = vec![false; w * h];
    let mut stack: Vec<usize> = (0..w * h).filter(|&i| nms[i] >= p.high).collect();
    for &i in &stack {
        edge[i] = true;
    }
    while let Some(i) = stack.pop() {
        let (x, y) = ((i % w) as isize, (i / w) as isize);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx as usize >= w || ny as usize >= h {
                    continue;
                }
                let j = ny as usize * w + nx as usize;
                if !edge[j] && nms[j] >= p.low {
                    edge[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    thin(&mut edge, w, h);
    Edges {
        width: w,
        height: h,
        magnitude: mag,
        direction: ang,
        edge,
    }
}

/// The noise in a gradient field: its median over the picture (most of
/// a picture is no edge, and there noise is all the gradient there is),
/// sampled on every 7th pixel. Where [`EdgeParams::noise_edge`] times it
/// is above the seed threshold, the field is divided by the ratio, so that noise
/// no longer seeds or extends edges (a dark photo whose log brightness
/// lifted sensor noise to a carpet of edges, and the tyre's circle lost to
/// rings of noise). Returns the median.
fn noise_floor(mag: &mut [f32], p: &EdgeParams) -> f32 {
    let mut sample: Vec<f32> = mag.iter().step_by(7).copied().collect();
    if sample.is_empty() {
        return 0.0;
    }
    let mid = sample.len() / 2;
    let median = *sample.select_nth_unstable_by(mid, f32::total_cmp).1;
    let ratio = p.noise_edge * median / p.high;
    if ratio > 1.0 {
        mag.par_iter_mut().for_each(|m| *m /= ratio);
    }
    median
}

/// The largest value within `r` pixels (a square window), separably.
fn local_max(v: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    let mut rows = vec![0.0f32; w * h];
    rows.par_chunks_mut(w.max(1))
        .enumerate()
        .for_each(|(y, out)| {
            let row = &v[y * w..(y + 1) * w];
            for (x, o) in out.iter_mut().enumerate() {
                let (a, b) = (x.saturating_sub(r), (x + r + 1).min(w));
                *o = row[a..b].iter().copied().fold(0.0, f32::max);
            }
        });
    let mut out = vec![0.0f32; w * h];
    out.par_chunks_mut(w.max(1)).enumerate().for_each(|(y, o)| {
        let (a, b) = (y.saturating_sub(r), (y + r + 1).min(h));
        for (x, cell) in o.iter_mut().enumerate() {
            *cell = (a..b).map(|yy| rows[yy * w + x]).fold(0.0, f32::max);
        }
    });
    out
}

/// Zhang–Suen thinning: non-maximum suppression leaves diagonal edges two
/// pixels thick in places (ties between interpolated neighbours, and the
/// seam between scales); chains need one-pixel lines.
fn thin(edge: &mut [bool], w: usize, h: usize) {
    loop {
        let mut changed = false;
        for pass in 0..2 {
            // Each pass decides on the state before it, so rows are
            // independent: scanned in parallel, removed afterwards.
            let grid: &[bool] = edge;
            let remove: Vec<usize> = (1..h.saturating_sub(1))
                .into_par_iter()
                .flat_map_iter(|y| {
                    (1..w.saturating_sub(1))
                        .map(move |x| y * w + x)
                        .filter(move |&i| grid[i] && removable(grid, w, i, pass))
                })
                .collect();
            for &i in &remove {
                edge[i] = false;
            }
            changed |= !remove.is_empty();
        }
        if !changed {
            break;
        }
    }
}

/// Zhang–Suen's test for edge pixel `i` (not on the border) in `pass`.
fn removable(edge: &[bool], w: usize, i: usize, pass: usize) -> bool {
    // P2..P9 clockwise from north.
    let n = [
        edge[i - w],
        edge[i - w + 1],
        edge[i + 1],
        edge[i + w + 1],
        edge[i + w],
        edge[i + w - 1],
        edge[i - 1],
        edge[i - w - 1],
    ];
    let b = n.iter().filter(|&&v| v).count();
    if !(2..=6).contains(&b) {
        return false;
    }
    let a = (0..8).filter(|&k| !n[k] && n[(k + 1) % 8]).count();
    if a != 1 {
        return false;
    }
    let (p2, p4, p6, p8) = (n[0], n[2], n[4], n[6]);
    if pass == 0 {
        !(p4 && p6 && (p2 || p8))
    } else {
        !(p2 && p8 && (p4 || p6))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_colour_boundary_of_equal_brightness_is_one_thin_edge() {
        // Red left, green right: the same grey level, different colours.
        let img = Rgbf::from_fn(60, 40, |x, _| {
            if x < 30 {
                image::Rgb([0.6, 0.2, 0.2])
            } else {
                image::Rgb([0.2, 0.47, 0.2])
            }
        });
        let e = detect(&img, &EdgeParams::default());
        for y in 8..32 {
            let cols: Vec<usize> = (0..60).filter(|&x| e.edge[y * 60 + x]).collect();
            assert_eq!(cols.len(), 1, "row {y}: {cols:?}");
            assert!((29..=30).contains(&cols[0]));
        }
    }

    #[test]
    fn noise_does_not_carpet_the_picture_with_edges() {
        // A disc on grey under strong pixel noise (a dark photo's sensor
        // noise after log brightness). Without the noise floor the noise
        // seeds edges over much of the picture, and the stronger the noise
        // the more; with it, their density stays put and the disc's
        // contour stays whole.
        let (w, h, r) = (200usize, 160usize, 40.0f32);
        let picture = |amplitude: f32| {
            let mut state = 12345u64;
            Rgbf::from_fn(w as u32, h as u32, |x, y| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let n = ((state >> 33) as f32 / (1u64 << 31) as f32 - 0.5) * amplitude;
                let d = (x as f32 + 0.5 - 100.0).hypot(y as f32 + 0.5 - 80.0);
                image::Rgb([if d < r { 0.8 } else { 0.3 } + n; 3])
            })
        };
        let far = |e: &Edges| {
            (0..w * h)
                .filter(|&i| {
                    let (x, y) = ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
                    e.edge[i] && ((x - 100.0).hypot(y - 80.0) - r).abs() > 6.0
                })
                .count()
        };
        let off = EdgeParams {
            noise_edge: 0.0,
            ..EdgeParams::default()
        };
        let mut counts = Vec::new();
        for amplitude in [0.8f32, 1.6, 3.2] {
            let img = picture(amplitude);
            let with = detect(&img, &EdgeParams::default());
            counts.push((far(&with), far(&detect(&img, &off))));
            let seen = (0..72)
                .filter(|k| {
                    let a = (*k as f32 * 5.0).to_radians();
                    (-3..=3).any(|dr| {
                        let rr = r + dr as f32;
                        with.is_edge((100.0 + rr * a.cos()) as i64, (80.0 + rr * a.sin()) as i64)
                    })
                })
                .count();
            // At 3.2 the noise (σ 0.9) outweighs the disc's step (0.5).
            assert!(
                amplitude > 2.0 || seen >= 68,
                "amplitude {amplitude}: contour at {seen} of 72 angles"
            );
        }
        // The floor holds the noise edges where the weakest noise put them
        // (the default's factor caps their density rather than clearing
        // it: see the constant); without it they grow with the noise.
        let [(a0, b0), (a1, b1), (a2, b2)] = counts[..] else {
            unreachable!()
        };
        assert!(a1.max(a2) * 10 <= a0 * 11, "with the floor: {counts:?}");
        assert!(b0 < b1 && b1 < b2 && a2 * 4 < b2 * 3, "{counts:?}");
    }

    #[test]
    fn a_sharp_step_is_one_edge_not_two() {
        // Where the coarse scale takes over beside a sharp edge, the mixed
        // magnitude steps up; a per-pixel choice of scale kept that step as
        // a second ridge 2 px off (an enlarged cut-out's outline doubled).
        for (angle, dark, light) in [
            (0.0f32, 0.0, 1.0),
            (32.0, 0.1, 0.7),
            (45.0, 0.3, 0.9),
            (60.0, 0.0, 1.0),
        ] {
            let (s, c) = angle.to_radians().sin_cos();
            // Signed distance from a line through (60, 40); the step ramps
            // over 2.5 px, as an enlarged picture's edges do.
            let img = Rgbf::from_fn(120, 80, |x, y| {
                let d = (x as f32 + 0.5 - 60.0) * s - (y as f32 + 0.5 - 40.0) * c;
                let t = (d / 2.5 + 0.5).clamp(0.0, 1.0);
                image::Rgb([dark + (light - dark) * t; 3])
            });
            let e = detect(&img, &EdgeParams::default());
            // Every edge pixel away from the border lies on the line …
            let mut on = Vec::new();
            for y in 10..70 {
                for x in 10..110 {
                    if e.is_edge(x, y) {
                        let d = (x as f32 + 0.5 - 60.0) * s - (y as f32 + 0.5 - 40.0) * c;
                        assert!(
                            d.abs() <= 1.2,
                            "{angle}°, {dark}–{light}: an edge {d:.1} px off at ({x}, {y})"
                        );
                        on.push((x, y));
                    }
                }
            }
            // … and the line is drawn without gaps.
            for k in -20i32..=20 {
                let (px, py) = (60.0 + k as f32 * c, 40.0 + k as f32 * s);
                let near = on
                    .iter()
                    .any(|&(x, y)| (x as f32 + 0.5 - px).hypot(y as f32 + 0.5 - py) < 1.6);
                assert!(near, "{angle}°, {dark}–{light}: a gap at {k}");
            }
        }
    }

    #[test]
    fn a_drawn_stroke_is_its_two_sides() {
        // A dark line: one edge each side, no more.
        for width in [2usize, 3, 5, 8] {
            let img = Rgbf::from_fn(80, 60, |_, y| {
                let inside = (28..28 + width).contains(&(y as usize));
                image::Rgb([if inside { 0.08 } else { 1.0 }; 3])
            });
            let e = detect(&img, &EdgeParams::default());
            for x in 8..72 {
                let rows: Vec<usize> = (0..60).filter(|&y| e.edge[y * 80 + x]).collect();
                assert_eq!(rows.len(), 2, "width {width}, column {x}: {rows:?}");
            }
        }
    }

    #[test]
    fn log_brightness_edges_see_a_step_in_the_shadows() {
        // 0.03 against 0.06: too faint for the plain thresholds.
        let img = Rgbf::from_fn(60, 40, |x, _| {
            image::Rgb([if x < 30 { 0.03 } else { 0.06 }; 3])
        });
        assert_eq!(detect(&img, &EdgeParams::default()).count(), 0);
        let logp = EdgeParams {
            log_epsilon: Some(0.1),
            ..EdgeParams::default()
        };
        let e = detect(&img, &logp);
        for y in 8..32 {
            assert!(e.edge[y * 60 + 29] || e.edge[y * 60 + 30], "row {y}");
        }
    }
}
