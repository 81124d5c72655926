//! The silhouette box: the anchor of box-anchored templates (bottles,
//! cylinders), what differs from the picture's border colour.

use crate::raster;

/// Bounding box of what differs from the background (the median colour
/// of the image border), ignoring rows and columns with only specks.
pub(crate) fn silhouette_box(rgb: &raster::Rgbf) -> Option<[f64; 4]> {
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let mut border: Vec<[f32; 3]> = Vec::new();
    for x in 0..w {
        border.push(rgb.get_pixel(x as u32, 0).0);
        border.push(rgb.get_pixel(x as u32, h as u32 - 1).0);
    }
    for y in 0..h {
        border.push(rgb.get_pixel(0, y as u32).0);
        border.push(rgb.get_pixel(w as u32 - 1, y as u32).0);
    }
    let mut bg = [0.0f32; 3];
    for (c, v) in bg.iter_mut().enumerate() {
        let mut ch: Vec<f32> = border.iter().map(|p| p[c]).collect();
        ch.sort_by(f32::total_cmp);
        *v = ch[ch.len() / 2];
    }
    let mut rows = vec![0usize; h];
    let mut cols = vec![0usize; w];
    for (x, y, p) in rgb.enumerate_pixels() {
        let d: f32 = (0..3).map(|c| (p.0[c] - bg[c]).abs()).sum();
        if d > 0.15 {
            rows[y as usize] += 1;
            cols[x as usize] += 1;
        }
    }
    let span = |v: &[usize], other: usize| {
        let min = (other / 100).max(2);
        let first = v.iter().position(|&n| n >= min)?;
        let last = v.iter().rposition(|&n| n >= min)?;
        (last > first + 4).then_some((first as f64, last as f64 + 1.0))
    };
    let (x0, x1) = span(&cols, h)?;
    let (y0, y1) = span(&rows, w)?;
    Some([x0, y0, x1, y1])
}
