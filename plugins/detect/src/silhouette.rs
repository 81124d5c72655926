//! The silhouette: what differs from the picture's border colour. Its box
//! anchors box-anchored templates (bottles, cylinders); on wheels, how
//! far it rises above them tells a vehicle from a tall thing on two round
//! feet.

use crate::raster;

/// Bounding box of what differs from the background (the median colour
/// of the image border), ignoring rows and columns with only specks.
pub(crate) fn silhouette_box(rgb: &raster::Rgbf) -> Option<[f64; 4]> {
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let (bg, _) = border_colour(rgb);
    let mut rows = vec![0usize; h];
    let mut cols = vec![0usize; w];
    for (x, y, p) in rgb.enumerate_pixels() {
        if differs(&p.0, &bg) > DIFFERS {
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

/// The background colour (the median of the border) and whether the
/// border is plain: at least [`PLAIN_BORDER`] of its pixels within the
/// silhouette threshold of that colour (a cut-out's backdrop, a studio
/// wall; not a street).
fn plain_background(rgb: &raster::Rgbf) -> Option<[f32; 3]> {
    let (bg, border) = border_colour(rgb);
    let near = border.iter().filter(|p| differs(p, &bg) <= DIFFERS).count();
    (near as f64 >= PLAIN_BORDER * border.len() as f64).then_some(bg)
}

/// The median colour of the picture's border, channel by channel, and
/// the border's pixels.
fn border_colour(rgb: &raster::Rgbf) -> ([f32; 3], Vec<[f32; 3]>) {
    let (w, h) = (rgb.width(), rgb.height());
    let mut border: Vec<[f32; 3]> = Vec::new();
    for x in 0..w {
        border.push(rgb.get_pixel(x, 0).0);
        border.push(rgb.get_pixel(x, h - 1).0);
    }
    for y in 0..h {
        border.push(rgb.get_pixel(0, y).0);
        border.push(rgb.get_pixel(w - 1, y).0);
    }
    let mut bg = [0.0f32; 3];
    for (c, v) in bg.iter_mut().enumerate() {
        let mut ch: Vec<f32> = border.iter().map(|p| p[c]).collect();
        ch.sort_by(f32::total_cmp);
        *v = ch[ch.len() / 2];
    }
    (bg, border)
}

/// Summed absolute channel difference above which a pixel is the
/// object's, not the background's.
const DIFFERS: f32 = 0.15;

/// Share of border pixels at the background colour for the background to
/// count as plain. Not tuned: most of the border, leaving room for an
/// object cut tight at one side.
const PLAIN_BORDER: f64 = 0.85;

fn differs(p: &[f32; 3], bg: &[f32; 3]) -> f32 {
    (0..3).map(|c| (p[c] - bg[c]).abs()).sum()
}

/// How far the object standing on two wheels rises above their centres,
/// in wheelbases, on a plain background (`None` on any other): the rows
/// above the wheels, between their centres, in which at least 3 % of the
/// columns differ from the background, followed upward across gaps of at
/// most a tenth of a wheelbase.
pub(crate) fn rise_above(rgb: &raster::Rgbf, left: [f64; 2], right: [f64; 2]) -> Option<f64> {
    let bg = plain_background(rgb)?;
    let (w, h) = (rgb.width() as i64, rgb.height() as i64);
    let wheelbase = (right[0] - left[0]).hypot(right[1] - left[1]);
    let (x0, x1) = (
        (left[0].min(right[0]).round() as i64).clamp(0, w - 1),
        (left[0].max(right[0]).round() as i64).clamp(0, w - 1),
    );
    let base = (0.5 * (left[1] + right[1])).round() as i64;
    if x1 <= x0 || wheelbase < 1.0 || base <= 0 {
        return None;
    }
    let min = ((x1 - x0 + 1) as f64 * 0.03).ceil() as usize;
    let gap = (0.1 * wheelbase).ceil() as i64;
    let (mut top, mut empty) = (base.min(h - 1), 0);
    let mut y = base.min(h - 1);
    while y >= 0 && empty <= gap {
        let on = (x0..=x1)
            .filter(|&x| differs(&rgb.get_pixel(x as u32, y as u32).0, &bg) > DIFFERS)
            .count();
        if on >= min {
            top = y;
            empty = 0;
        } else {
            empty += 1;
        }
        y -= 1;
    }
    Some((base - top) as f64 / wheelbase)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A white picture with a grey block standing between two wheel
    /// centres 100 px apart at y = 150, rising `rise` px above them.
    fn standing(rise: u32) -> raster::Rgbf {
        raster::Rgbf::from_fn(300, 400, |x, y| {
            let block = (60..240).contains(&x) && y + rise >= 150 && y < 170;
            image::Rgb(if block { [0.4; 3] } else { [1.0; 3] })
        })
    }

    #[test]
    fn a_tall_thing_rises_further_than_a_car() {
        let (l, r) = ([100.0, 150.0], [200.0, 150.0]);
        let car = rise_above(&standing(50), l, r).unwrap();
        assert!((car - 0.5).abs() < 0.02, "{car}");
        let lamp = rise_above(&standing(140), l, r).unwrap();
        assert!((lamp - 1.4).abs() < 0.02, "{lamp}");
        // A gap of more than a tenth of a wheelbase ends the object: a
        // sign hung above a car is not the car.
        let mut sign = standing(50);
        for y in 20..60 {
            for x in 100..200 {
                sign.put_pixel(x, y, image::Rgb([0.0; 3]));
            }
        }
        assert!((rise_above(&sign, l, r).unwrap() - 0.5).abs() < 0.02);
        // A busy border is no plain background: nothing is said.
        let street = raster::Rgbf::from_fn(300, 400, |x, y| {
            image::Rgb([((x * 7 + y * 13) % 17) as f32 / 17.0; 3])
        });
        assert_eq!(rise_above(&street, l, r), None);
    }
}
