//! Per-pixel resampling through the inverse map (paper §3.4): for each
//! output pixel, interpolate the map bilinearly in its mesh cell, then read
//! the source image there (bilinear or bicubic), 8/16-bit and alpha kept.
//! Rows run in parallel. The bilinear path is integer arithmetic in
//! 1/65536 px (exact for 16-bit samples): the float version spent most of
//! its time converting between floats and integers.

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
    fn to_u64(self) -> u64;
    /// From a value known to lie in the type's range.
    fn from_u64(v: u64) -> Self;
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
    fn to_u64(self) -> u64 {
        self as u64
    }
    fn from_u64(v: u64) -> Self {
        v as u8
    }
}

impl Sample for u16 {
    fn to_f(self) -> f32 {
        self as f32
    }
    fn from_f(v: f32, max: f32) -> Self {
        (v.clamp(0.0, max) + 0.5) as u16
    }
    fn to_u64(self) -> u64 {
        self as u64
    }
    fn from_u64(v: u64) -> Self {
        v as u16
    }
}

/// Sub-pixel resolution of the bilinear path: positions in 1/65536 px.
/// The four weights are products of two 16-bit fractions and sum to
/// exactly 2³², so a 16-bit sample times a weight, summed over the four
/// taps, fits a u64 with room to spare, and a pixel that sits on a source
/// pixel centre is copied exactly.
const FRAC_BITS: u32 = 16;
const ONE: u64 = 1 << FRAC_BITS;
/// [`STILL`] in 1/65536 px.
const STILL_FIXED: i64 = (STILL * ONE as f64) as i64;

/// A coordinate in 1/65536 px, rounded to the nearest. The bias makes the
/// truncating conversion a floor for any coordinate above −2²⁴ px; below
/// that the pixel is clamped to the border anyway.
#[inline(always)]
fn fixed(v: f64) -> i64 {
    const BIAS: f64 = (1u64 << 40) as f64;
    ((v * ONE as f64 + (0.5 + BIAS)) as i64 - (1 << 40)).clamp(-(1 << 40), 1 << 40)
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
    // Per pixel column: its cell and the fraction across it, fixed point.
    let cx: Vec<(usize, i64)> = axis_cells(&map.grid.xs, w as u32)
        .into_iter()
        .map(|(i, t)| (i, (t * ONE as f64).round() as i64))
        .collect();
    let cy = axis_cells(&map.grid.ys, h as u32);
    let nx = map.grid.nx();
    let v = &map.values;
    let mut out = vec![T::from_f(0.0, max); w * h * CH];
    let (wi, hi) = (w as isize, h as isize);
    out.par_chunks_mut(w * CH)
        .zip(cy.par_iter())
        .enumerate()
        .for_each(|(y, (row, &(j, ty)))| {
            // The map along this pixel row at every grid column, once, in
            // fixed point and pixel-index coordinates (the centre of pixel
            // k is k + 0.5): each pixel is then one integer interpolation
            // between two of these, with no float-to-int conversion.
            let line: Vec<(i64, i64)> = (0..nx)
                .map(|i| {
                    let s = v[j * nx + i] * (1.0 - ty) + v[(j + 1) * nx + i] * ty;
                    (fixed(s.x - 0.5), fixed(s.y - 0.5))
                })
                .collect();
            for (x, (&(i, t), dst)) in cx.iter().zip(row.chunks_exact_mut(CH)).enumerate() {
                let (a, b) = (line[i], line[i + 1]);
                let qx = a.0 + (((b.0 - a.0) * t) >> FRAC_BITS);
                let qy = a.1 + (((b.1 - a.1) * t) >> FRAC_BITS);
                // A pixel that does not really move is copied bit-exactly,
                // not blurred by a sub-visible resampling.
                if (qx - ((x as i64) << FRAC_BITS)).abs() < STILL_FIXED
                    && (qy - ((y as i64) << FRAC_BITS)).abs() < STILL_FIXED
                {
                    let i = (y * w + x) * CH;
                    dst.copy_from_slice(&src[i..i + CH]);
                    continue;
                }
                match interp {
                    Interpolation::Bilinear => {
                        let (x0, y0) = ((qx >> FRAC_BITS) as isize, (qy >> FRAC_BITS) as isize);
                        let (ax, ay) = ((qx as u64) & (ONE - 1), (qy as u64) & (ONE - 1));
                        let wts = [
                            (ONE - ax) * (ONE - ay),
                            ax * (ONE - ay),
                            (ONE - ax) * ay,
                            ax * ay,
                        ];
                        let mut acc = [1u64 << (2 * FRAC_BITS - 1); CH];
                        if x0 >= 0 && y0 >= 0 && x0 + 1 < wi && y0 + 1 < hi {
                            // Fast path: all four taps inside, no clamping.
                            let i00 = (y0 as usize * w + x0 as usize) * CH;
                            let top = &src[i00..i00 + 2 * CH];
                            let bot = &src[i00 + w * CH..i00 + w * CH + 2 * CH];
                            for c in 0..CH {
                                acc[c] += wts[0] * top[c].to_u64()
                                    + wts[1] * top[CH + c].to_u64()
                                    + wts[2] * bot[c].to_u64()
                                    + wts[3] * bot[CH + c].to_u64();
                            }
                        } else {
                            let taps = [(x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1)];
                            for (&(xx, yy), &wt) in taps.iter().zip(&wts) {
                                let xx = xx.clamp(0, wi - 1) as usize;
                                let yy = yy.clamp(0, hi - 1) as usize;
                                let o = (yy * w + xx) * CH;
                                for c in 0..CH {
                                    acc[c] += wt * src[o + c].to_u64();
                                }
                            }
                        }
                        for c in 0..CH {
                            dst[c] = T::from_u64(acc[c] >> (2 * FRAC_BITS));
                        }
                    }
                    Interpolation::Bicubic => {
                        let (x0, y0) = ((qx >> FRAC_BITS) as isize, (qy >> FRAC_BITS) as isize);
                        let ax = (qx & (ONE as i64 - 1)) as f64 / ONE as f64;
                        let ay = (qy & (ONE as i64 - 1)) as f64 / ONE as f64;
                        let (wx, wy) = (catmull_rom(ax), catmull_rom(ay));
                        let mut acc = [0f32; CH];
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
                        for c in 0..CH {
                            dst[c] = T::from_f(acc[c], max);
                        }
                    }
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
    fn sub_pixel_shift_interpolates_exactly() {
        // v = 100·x + 1000·y read 0.25 px right and 0.5 px down: bilinear
        // interpolation of a linear ramp is exact, so the fixed-point path
        // must give v + 25 + 500 to the unit inside the image.
        let (w, h) = (17u32, 11u32);
        let px: Vec<u16> = (0..w * h)
            .map(|i| (100 * (i % w) + 1000 * (i / w)) as u16)
            .collect();
        let img = Image::new(w, h, ColorLayout::Gray, Pixels::U16(px)).unwrap();
        let mut map = NodeMap::identity(Grid::new(w as f64, h as f64, 4.0, &[], &[]));
        for v in &mut map.values {
            *v = *v + Point::new(0.25, 0.5);
        }
        let out = warp_image(&img, &map, Interpolation::Bilinear);
        let Pixels::U16(o) = out.pixels() else {
            panic!("16-bit")
        };
        for y in 0..h - 1 {
            for x in 0..w - 1 {
                let want = 100 * x + 1000 * y + 25 + 500;
                assert_eq!(o[(y * w + x) as usize] as u32, want, "pixel ({x}, {y})");
            }
        }
    }

    #[test]
    fn swapped_nodes_are_a_fold() {
        let mut map = NodeMap::identity(Grid::new(12.0, 12.0, 4.0, &[], &[]));
        let (a, b) = (map.grid.node(1, 1), map.grid.node(2, 1));
        map.values.swap(a, b);
        assert!(count_folds(&map).0 > 0);
    }
}
