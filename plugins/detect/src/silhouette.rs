//! The silhouette: what differs from the picture's border colour. Its box
//! anchors box-anchored templates (bottles, cylinders); on wheels, how
//! far it rises above them tells a vehicle from a tall thing on two round
//! feet.

use crate::raster;

/// Bounding box of what differs from the background (the median colour
/// of the image border), ignoring rows and columns with only specks.
pub(crate) fn silhouette_box(rgb: &raster::Rgbf) -> Option<[f64; 4]> {
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let bg = border_colour(rgb);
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
/// silhouette threshold of that colour (a cut-out's backdrop, a plain
/// wall; not a street, nor a studio's graded wall and floor). Each border
/// pixel is compared by its 3×3 mean, as in [`rise_above`]: a noisy
/// backdrop is still plain. The bottom border is left out: a vehicle's
/// ground shadow often runs off the bottom of a tight crop (5 of the
/// synthetic sets' 63 plain backdrops failed for it).
fn plain_background(rgb: &raster::Rgbf) -> Option<[f32; 3]> {
    let (w, h) = (rgb.width() as i64, rgb.height() as i64);
    let border: Vec<[f32; 3]> = (0..w)
        .map(|x| (x, 0))
        .chain((0..h).flat_map(|y| [(0, y), (w - 1, y)]))
        .map(|(x, y)| mean3(rgb, x, y))
        .collect();
    let bg = median(&border);
    let near = border.iter().filter(|p| differs(p, &bg) <= DIFFERS).count();
    (near as f64 >= PLAIN_BORDER * border.len() as f64).then_some(bg)
}

/// The median colour of `pixels`, channel by channel.
fn median(pixels: &[[f32; 3]]) -> [f32; 3] {
    let mut bg = [0.0f32; 3];
    for (c, v) in bg.iter_mut().enumerate() {
        let mut ch: Vec<f32> = pixels.iter().map(|p| p[c]).collect();
        ch.sort_by(f32::total_cmp);
        *v = ch[ch.len() / 2];
    }
    bg
}

/// The median colour of the picture's border, channel by channel.
fn border_colour(rgb: &raster::Rgbf) -> [f32; 3] {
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
    median(&border)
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
/// in wheelbases, on a plain background (`None` on any other).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Rise {
    /// The rows above the wheels, between their centres, in which at
    /// least 3 % of the columns differ from the background, followed
    /// upward across gaps of at most a tenth of a wheelbase: anything as
    /// wide as a lamp post.
    pub(crate) object: f64,
    /// The same rows where their differing columns also span `span` of
    /// the wheelbase, from the first to the last: as wide as a roof,
    /// through side windows the colour of the backdrop (only their
    /// pillars differ), but not a pole behind the car.
    pub(crate) roof: f64,
}

/// The [`Rise`] of the object on wheels centred at `left` and `right`.
/// Each pixel is compared by the mean of its 3×3 neighbourhood: single
/// noisy pixels on a plain backdrop are not the object (at σ 12 of 255
/// about a quarter of them differ, and every row above a van counted as
/// the van).
pub(crate) fn rise_above(
    rgb: &raster::Rgbf,
    left: [f64; 2],
    right: [f64; 2],
    span: f64,
) -> Option<Rise> {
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
    let columns = (x1 - x0 + 1) as f64;
    let min = (columns * 0.03).ceil() as usize;
    let gap = (0.1 * wheelbase).ceil() as i64;
    let start = base.min(h - 1);
    // Object, then roof: the highest row that counts, and the rows since.
    let (mut top, mut empty) = ([start; 2], [0i64; 2]);
    let mut y = start;
    while y >= 0 && empty.iter().any(|&e| e <= gap) {
        let on: Vec<i64> = (x0..=x1)
            .filter(|&x| differs(&mean3(rgb, x, y), &bg) > DIFFERS)
            .collect();
        let wide = on.len() >= min;
        let spans = wide && (on[on.len() - 1] - on[0]) as f64 >= span * columns;
        for (k, counts) in [wide, spans].into_iter().enumerate() {
            if empty[k] > gap {
                continue;
            }
            if counts {
                top[k] = y;
                empty[k] = 0;
            } else {
                empty[k] += 1;
            }
        }
        y -= 1;
    }
    let [object, roof] = top.map(|t| (base - t) as f64 / wheelbase);
    Some(Rise { object, roof })
}

/// The mean colour of the 3×3 neighbourhood of (x, y), clipped to the
/// picture.
fn mean3(rgb: &raster::Rgbf, x: i64, y: i64) -> [f32; 3] {
    let (w, h) = (rgb.width() as i64, rgb.height() as i64);
    let mut m = [0.0f32; 3];
    let mut n = 0.0f32;
    for yy in (y - 1).max(0)..=(y + 1).min(h - 1) {
        for xx in (x - 1).max(0)..=(x + 1).min(w - 1) {
            let p = rgb.get_pixel(xx as u32, yy as u32).0;
            for c in 0..3 {
                m[c] += p[c];
            }
            n += 1.0;
        }
    }
    m.map(|v| v / n)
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
        let rise = |p: &raster::Rgbf| rise_above(p, l, r, 0.4).map(|r| r.object);
        let car = rise(&standing(50)).unwrap();
        assert!((car - 0.5).abs() < 0.02, "{car}");
        let lamp = rise(&standing(140)).unwrap();
        assert!((lamp - 1.4).abs() < 0.02, "{lamp}");
        // A gap of more than a tenth of a wheelbase ends the object: a
        // sign hung above a car is not the car.
        let mut sign = standing(50);
        for y in 20..60 {
            for x in 100..200 {
                sign.put_pixel(x, y, image::Rgb([0.0; 3]));
            }
        }
        assert!((rise(&sign).unwrap() - 0.5).abs() < 0.02);
        // A busy border is no plain background: nothing is said.
        let street = raster::Rgbf::from_fn(300, 400, |x, y| {
            image::Rgb([((x * 7 + y * 13) % 17) as f32 / 17.0; 3])
        });
        assert_eq!(rise(&street), None);
    }

    /// A roof is as wide as a good part of the wheelbase; a pole behind
    /// the car is not, and speckle noise on the backdrop is nothing.
    #[test]
    fn a_roof_rises_as_far_as_its_width_does() {
        let (l, r) = ([100.0, 150.0], [200.0, 150.0]);
        let mut car = standing(50);
        for y in 0..150 {
            for x in 140..146 {
                car.put_pixel(x, y, image::Rgb([0.2; 3]));
            }
        }
        let both = rise_above(&car, l, r, 0.4).unwrap();
        assert!((both.object - 1.5).abs() < 0.02, "{both:?}");
        assert!((both.roof - 0.5).abs() < 0.02, "{both:?}");
        // Side windows the colour of the backdrop, 0.3 wheelbases tall
        // (more than the gap), between pillars 4 px wide: the roof is
        // still the roof.
        let mut glass = standing(50);
        for y in 112..142 {
            for x in 60..240 {
                if !(100..104).contains(&x) && !(150..154).contains(&x) && !(196..200).contains(&x)
                {
                    glass.put_pixel(x, y, image::Rgb([1.0; 3]));
                }
            }
        }
        let through = rise_above(&glass, l, r, 0.4).unwrap();
        assert!((through.roof - 0.5).abs() < 0.02, "{through:?}");
        // One backdrop pixel in each 3×3 block off by 0.2 in each
        // channel: each one differs from the background, no 3×3 mean does.
        let mut noisy = standing(50);
        for (x, y, p) in noisy.enumerate_pixels_mut() {
            if x % 3 == 0 && y % 3 == 0 && p.0[0] > 0.9 {
                p.0 = [0.8; 3];
            }
        }
        let rise = rise_above(&noisy, l, r, 0.4).unwrap();
        assert!((rise.object - 0.5).abs() < 0.02, "{rise:?}");
        // A ground shadow running off the bottom of the picture leaves
        // the backdrop plain.
        let mut shadow = standing(50);
        for y in 380..400 {
            for x in 0..300 {
                shadow.put_pixel(x, y, image::Rgb([0.5; 3]));
            }
        }
        let rise = rise_above(&shadow, l, r, 0.4).expect("a plain backdrop");
        assert!((rise.roof - 0.5).abs() < 0.02, "{rise:?}");
    }
}
