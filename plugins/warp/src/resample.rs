//! Per-pixel resampling through the inverse map (paper §3.4): for each
//! output pixel, interpolate the map bilinearly in its mesh cell, then read
//! the source image there (bilinear or bicubic), 8/16-bit and alpha kept.
//! Rows run in parallel.

use rayon::prelude::*;
use restyle_sdk::{Image, Pixels, Point};

use crate::mesh::Grid;
use crate::solve::NodeMap;

/// How source pixels are read between samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// 2×2 neighbourhood.
    Bilinear,
    /// 4×4 Catmull-Rom.
    Bicubic,
}

/// Displacement (px) below which a pixel counts as not moved.
const STILL: f64 = 1e-3;

/// `x.floor()` as an integer without the libm call baseline x86-64 makes
/// of `floor` (no SSE4.1), which dominated the per-pixel loop.
fn floor(x: f64) -> isize {
    let t = x as isize;
    if (t as f64) > x { t - 1 } else { t }
}

/// Cell index and fraction for each pixel centre along one axis.
fn axis_cells(lines: &[f64], n: u32) -> Vec<(usize, f64)> {
    (0..n)
        .map(|i| Grid::locate(lines, i as f64 + 0.5))
        .collect()
}

/// The source position of every output pixel centre, row by row.
pub fn source_positions(map: &NodeMap, width: u32, height: u32) -> Vec<Point> {
    let cx = axis_cells(&map.grid.xs, width);
    let cy = axis_cells(&map.grid.ys, height);
    let nx = map.grid.nx();
    let v = &map.values;
    let mut out = vec![Point::default(); width as usize * height as usize];
    out.par_chunks_mut(width as usize)
        .zip(cy.par_iter())
        .for_each(|(row, &(j, ty))| {
            for (p, &(i, tx)) in row.iter_mut().zip(&cx) {
                let n = j * nx + i;
                let top = v[n] * (1.0 - tx) + v[n + 1] * tx;
                let bot = v[n + nx] * (1.0 - tx) + v[n + nx + 1] * tx;
                *p = top * (1.0 - ty) + bot * ty;
            }
        });
    out
}

fn catmull_rom(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        -0.5 * t3 + t2 - 0.5 * t,
        1.5 * t3 - 2.5 * t2 + 1.0,
        -1.5 * t3 + 2.0 * t2 + 0.5 * t,
        0.5 * t3 - 0.5 * t2,
    ]
}

trait Sample: Copy + Send + Sync {
    fn to_f(self) -> f32;
    fn from_f(v: f32, max: f32) -> Self;
}

// `+ 0.5` then truncation rounds the non-negative clamped value: cheaper
// than `round()` in the per-sample loop.
impl Sample for u8 {
    fn to_f(self) -> f32 {
        self as f32
    }
    fn from_f(v: f32, max: f32) -> Self {
        (v.clamp(0.0, max) + 0.5) as u8
    }
}

impl Sample for u16 {
    fn to_f(self) -> f32 {
        self as f32
    }
    fn from_f(v: f32, max: f32) -> Self {
        (v.clamp(0.0, max) + 0.5) as u16
    }
}

/// Resample every row; `CH` samples per pixel, fixed at compile time so the
/// per-channel loops unroll.
fn warp_buffer<T: Sample, const CH: usize>(
    src: &[T],
    (w, h): (usize, usize),
    map: &NodeMap,
    interp: Interpolation,
    max: f32,
) -> Vec<T> {
    let cx = axis_cells(&map.grid.xs, w as u32);
    let cy = axis_cells(&map.grid.ys, h as u32);
    let nx = map.grid.nx();
    let v = &map.values;
    let mut out = vec![T::from_f(0.0, max); w * h * CH];
    let (wi, hi) = (w as isize, h as isize);
    out.par_chunks_mut(w * CH)
        .zip(cy.par_iter())
        .enumerate()
        .for_each(|(y, (row, &(j, ty)))| {
            // The map along this pixel row at every grid column, once; each
            // pixel is then one interpolation between two of these.
            let line: Vec<Point> = (0..nx)
                .map(|i| v[j * nx + i] * (1.0 - ty) + v[(j + 1) * nx + i] * ty)
                .collect();
            for (x, &(i, tx)) in cx.iter().enumerate() {
                let s = line[i] * (1.0 - tx) + line[i + 1] * tx;
                // Pixel-index coordinates: the centre of pixel k is k + 0.5.
                let (fx, fy) = (s.x - 0.5, s.y - 0.5);
                let o = x * CH;
                let dst = &mut row[o..o + CH];
                // A pixel that does not really move is copied bit-exactly,
                // not blurred by a sub-visible resampling.
                if (fx - x as f64).abs() < STILL && (fy - y as f64).abs() < STILL {
                    let i = (y * w + x) * CH;
                    dst.copy_from_slice(&src[i..i + CH]);
                    continue;
                }
                let (x0, y0) = (floor(fx), floor(fy));
                let (ax, ay) = ((fx - x0 as f64) as f32, (fy - y0 as f64) as f32);
                let mut acc = [0f32; CH];
                match interp {
                    Interpolation::Bilinear if x0 >= 0 && y0 >= 0 && x0 + 1 < wi && y0 + 1 < hi => {
                        // Fast path: all four taps inside, no clamping.
                        let i00 = (y0 as usize * w + x0 as usize) * CH;
                        let i10 = i00 + CH;
                        let i01 = i00 + w * CH;
                        let i11 = i01 + CH;
                        let (w00, w10) = ((1.0 - ax) * (1.0 - ay), ax * (1.0 - ay));
                        let (w01, w11) = ((1.0 - ax) * ay, ax * ay);
                        for c in 0..CH {
                            acc[c] = w00 * src[i00 + c].to_f()
                                + w10 * src[i10 + c].to_f()
                                + w01 * src[i01 + c].to_f()
                                + w11 * src[i11 + c].to_f();
                        }
                    }
                    Interpolation::Bilinear => {
                        let mut tap = |xx: isize, yy: isize, wgt: f32| {
                            let xx = xx.clamp(0, wi - 1) as usize;
                            let yy = yy.clamp(0, hi - 1) as usize;
                            let o = (yy * w + xx) * CH;
                            for c in 0..CH {
                                acc[c] += wgt * src[o + c].to_f();
                            }
                        };
                        tap(x0, y0, (1.0 - ax) * (1.0 - ay));
                        tap(x0 + 1, y0, ax * (1.0 - ay));
                        tap(x0, y0 + 1, (1.0 - ax) * ay);
                        tap(x0 + 1, y0 + 1, ax * ay);
                    }
                    Interpolation::Bicubic => {
                        let (wx, wy) = (catmull_rom(ax as f64), catmull_rom(ay as f64));
                        for (dy, wyv) in wy.iter().enumerate() {
                            let yy = (y0 + dy as isize - 1).clamp(0, hi - 1) as usize;
                            for (dx, wxv) in wx.iter().enumerate() {
                                let xx = (x0 + dx as isize - 1).clamp(0, wi - 1) as usize;
                                let o = (yy * w + xx) * CH;
                                let wgt = (wxv * wyv) as f32;
                                for c in 0..CH {
                                    acc[c] += wgt * src[o + c].to_f();
                                }
                            }
                        }
                    }
                }
                for c in 0..CH {
                    dst[c] = T::from_f(acc[c], max);
                }
            }
        });
    out
}

fn warp_samples<T: Sample>(
    src: &[T],
    dims: (usize, usize, usize),
    map: &NodeMap,
    interp: Interpolation,
    max: f32,
) -> Vec<T> {
    let (w, h, ch) = dims;
    match ch {
        1 => warp_buffer::<T, 1>(src, (w, h), map, interp, max),
        2 => warp_buffer::<T, 2>(src, (w, h), map, interp, max),
        3 => warp_buffer::<T, 3>(src, (w, h), map, interp, max),
        _ => warp_buffer::<T, 4>(src, (w, h), map, interp, max),
    }
}

/// Warp an image through the inverse map (output pixel → source point).
pub fn warp_image(src: &Image, map: &NodeMap, interp: Interpolation) -> Image {
    let dims = (
        src.width() as usize,
        src.height() as usize,
        src.layout().channels(),
    );
    let max = src.max_value() as f32;
    let pixels = match src.pixels() {
        Pixels::U8(v) => Pixels::U8(warp_samples(v, dims, map, interp, max)),
        Pixels::U16(v) => Pixels::U16(warp_samples(v, dims, map, interp, max)),
    };
    Image::new(src.width(), src.height(), src.layout(), pixels).expect("same size as the source")
}

/// Cells where the map folds over (a corner with a non-positive Jacobian),
/// and the pixel area they cover.
pub fn count_folds(map: &NodeMap) -> (usize, f64) {
    let g = &map.grid;
    let v = &map.values;
    let cross = |a: Point, b: Point| a.x * b.y - a.y * b.x;
    let (mut cells, mut area) = (0, 0.0);
    for j in 0..g.ny() - 1 {
        for i in 0..g.nx() - 1 {
            let c = [
                v[g.node(i, j)],
                v[g.node(i + 1, j)],
                v[g.node(i + 1, j + 1)],
                v[g.node(i, j + 1)],
            ];
            let folded = (0..4).any(|k| {
                let (prev, cur, next) = (c[(k + 3) % 4], c[k], c[(k + 1) % 4]);
                cross(next - cur, prev - cur) <= 0.0
            });
            if folded {
                cells += 1;
                area += (g.xs[i + 1] - g.xs[i]) * (g.ys[j + 1] - g.ys[j]);
            }
        }
    }
    (cells, area)
}

#[cfg(test)]
mod tests {
    use super::*;
    use restyle_sdk::ColorLayout;

    #[test]
    fn identity_map_reproduces_the_image_exactly() {
        let n = 13 * 9 * 4;
        let img = Image::new(
            13,
            9,
            ColorLayout::Rgba,
            Pixels::U16((0..n).map(|i| (i * 97 % 65536) as u16).collect()),
        )
        .unwrap();
        let map = NodeMap::identity(Grid::new(13.0, 9.0, 4.0, &[], &[]));
        for interp in [Interpolation::Bilinear, Interpolation::Bicubic] {
            assert_eq!(warp_image(&img, &map, interp), img);
        }
        assert_eq!(count_folds(&map).0, 0);
    }

    #[test]
    fn swapped_nodes_are_a_fold() {
        let mut map = NodeMap::identity(Grid::new(12.0, 12.0, 4.0, &[], &[]));
        let (a, b) = (map.grid.node(1, 1), map.grid.node(2, 1));
        map.values.swap(a, b);
        assert!(count_folds(&map).0 > 0);
    }
}
