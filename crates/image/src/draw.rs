//! Overlays for pictures people look at: anti-aliased lines, dots and a 5x7 digit/letter font.
//! Coordinates follow the pixel-centre convention (integer = centre).

use crate::RgbImage;

/// Blends `color` into pixel `(x, y)` with weight `a` (0..1); outside pixels are ignored.
fn blend(img: &mut RgbImage, x: i64, y: i64, color: [u8; 3], a: f64) {
    if x < 0 || y < 0 || x as usize >= img.width() || y as usize >= img.height() || a <= 0.0 {
        return;
    }
    let (x, y) = (x as usize, y as usize);
    let p = img.pixel(x, y);
    let a = a.min(1.0);
    let mix = |o: u8, c: u8| (o as f64 * (1.0 - a) + c as f64 * a).round() as u8;
    img.set_pixel(
        x,
        y,
        [
            mix(p[0], color[0]),
            mix(p[1], color[1]),
            mix(p[2], color[2]),
        ],
    );
}

/// A line of the given width (px), anti-aliased by distance to the segment.
pub fn line(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), width: f64, color: [u8; 3]) {
    if ![a.0, a.1, b.0, b.1, width].iter().all(|v| v.is_finite()) {
        return;
    }
    let h = width / 2.0 + 1.0;
    let (x0, x1) = (
        (a.0.min(b.0) - h).floor() as i64,
        (a.0.max(b.0) + h).ceil() as i64,
    );
    let (y0, y1) = (
        (a.1.min(b.1) - h).floor() as i64,
        (a.1.max(b.1) + h).ceil() as i64,
    );
    // Clip the scan box to the image so a wild coordinate cannot make a huge loop.
    let (x0, x1) = (x0.max(0), x1.min(img.width() as i64 - 1));
    let (y0, y1) = (y0.max(0), y1.min(img.height() as i64 - 1));
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (px, py) = (x as f64 - a.0, y as f64 - a.1);
            let t = if len2 > 0.0 {
                ((px * dx + py * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d = ((px - t * dx).powi(2) + (py - t * dy).powi(2)).sqrt();
            blend(img, x, y, color, width / 2.0 + 0.5 - d);
        }
    }
}

/// A filled dot of radius `r` px.
pub fn dot(img: &mut RgbImage, c: (f64, f64), r: f64, color: [u8; 3]) {
    line(img, c, c, 2.0 * r, color);
}

/// 5x7 glyphs for digits, a few letters and punctuation; rows top to bottom, bit 4 = left.
fn glyph(ch: char) -> Option<[u8; 7]> {
    Some(match ch.to_ascii_uppercase() {
        '0' => [14, 17, 19, 21, 25, 17, 14],
        '1' => [4, 12, 4, 4, 4, 4, 14],
        '2' => [14, 17, 1, 2, 4, 8, 31],
        '3' => [31, 2, 4, 2, 1, 17, 14],
        '4' => [2, 6, 10, 18, 31, 2, 2],
        '5' => [31, 16, 30, 1, 1, 17, 14],
        '6' => [6, 8, 16, 30, 17, 17, 14],
        '7' => [31, 1, 2, 4, 8, 8, 8],
        '8' => [14, 17, 17, 14, 17, 17, 14],
        '9' => [14, 17, 17, 15, 1, 2, 12],
        '-' => [0, 0, 0, 31, 0, 0, 0],
        '.' => [0, 0, 0, 0, 0, 12, 12],
        ':' => [0, 12, 12, 0, 12, 12, 0],
        ' ' => [0; 7],
        'X' => [17, 17, 10, 4, 10, 17, 17],
        'Y' => [17, 17, 10, 4, 4, 4, 4],
        'D' => [28, 18, 17, 17, 17, 18, 28],
        'I' => [14, 4, 4, 4, 4, 4, 14],
        'M' => [17, 27, 21, 21, 17, 17, 17],
        'C' => [14, 17, 16, 16, 16, 17, 14],
        _ => return None,
    })
}

/// Draws text with its top-left at `(x, y)`, each font pixel `scale` image pixels, with a
/// dark outline so it reads on any background. Unknown characters draw as blanks.
pub fn text(img: &mut RgbImage, x: f64, y: f64, scale: usize, s: &str, color: [u8; 3]) {
    let scale = scale.max(1) as i64;
    let (x, y) = (x.round() as i64, y.round() as i64);
    for pass in 0..2 {
        for (i, ch) in s.chars().enumerate() {
            let Some(g) = glyph(ch) else { continue };
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits >> (4 - col) & 1 == 0 {
                        continue;
                    }
                    let gx = x + (i as i64 * 6 + col) * scale;
                    let gy = y + row as i64 * scale;
                    for dy in -1..=scale {
                        for dx in -1..=scale {
                            let inner = (0..scale).contains(&dx) && (0..scale).contains(&dy);
                            match (pass, inner) {
                                (0, false) => blend(img, gx + dx, gy + dy, [0, 0, 0], 0.8),
                                (1, true) => blend(img, gx + dx, gy + dy, color, 1.0),
                                _ => {}
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_colours_the_pixels_it_crosses_and_ignores_nan() {
        let mut img = RgbImage::filled(20, 10, 0);
        line(&mut img, (2.0, 5.0), (17.0, 5.0), 1.0, [255, 0, 0]);
        assert_eq!(img.pixel(10, 5), [255, 0, 0]);
        assert_eq!(img.pixel(10, 8), [0, 0, 0]);
        line(&mut img, (f64::NAN, 0.0), (1e300, 5.0), 1.0, [0, 255, 0]);
        text(&mut img, 1.0, 1.0, 1, "12", [255, 255, 255]);
        assert_eq!(img.pixel(3, 1), [255, 255, 255], "top bar of the 1");
    }
}
