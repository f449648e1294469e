//! Adaptive mean thresholding with separable running box sums (borders replicated, as
//! OpenCV's `adaptiveThreshold`): about four additions per pixel whatever the window size.

use tagtrail_image::GrayImage;

/// Reusable buffers, so a video loop allocates nothing per frame.
#[derive(Default)]
pub struct ThresholdBuffers {
    /// Horizontal window sums, one per pixel.
    hsum: Vec<u32>,
    /// Vertical running sums of `hsum`, one per column.
    vsum: Vec<u32>,
}

/// Marks pixels darker (or, with `bright`, brighter) than the mean of their `window`² box by
/// more than `offset`: `mask[i] = 1`.
pub fn adaptive_threshold(
    img: &GrayImage,
    window: usize,
    offset: u8,
    bright: bool,
    buf: &mut ThresholdBuffers,
    mask: &mut Vec<u8>,
) {
    let (w, h) = (img.width(), img.height());
    // Every element is overwritten below: only the length must be right (no memset).
    mask.resize(w * h, 0);
    if w == 0 || h == 0 {
        return;
    }
    let r = window / 2;
    buf.hsum.resize(w * h, 0);
    let clamp_x = |x: isize| x.clamp(0, w as isize - 1) as usize;
    for y in 0..h {
        let row = img.row(y);
        let out = &mut buf.hsum[y * w..(y + 1) * w];
        let mut acc: u32 = (-(r as isize)..=r as isize)
            .map(|k| row[clamp_x(k)] as u32)
            .sum();
        out[0] = acc;
        // Columns whose window needs no clamping run without bounds arithmetic.
        let lo = (r + 1).min(w);
        let hi = w.saturating_sub(r).max(lo);
        for x in 1..lo {
            acc += row[clamp_x((x + r) as isize)] as u32;
            acc -= row[0] as u32;
            out[x] = acc;
        }
        if hi > lo {
            let adds = &row[lo + r..hi + r];
            let subs = &row[lo - r - 1..hi - r - 1];
            for ((o, &a), &s) in out[lo..hi].iter_mut().zip(adds).zip(subs) {
                acc = acc + a as u32 - s as u32;
                *o = acc;
            }
        }
        for x in hi.max(1)..w {
            acc += row[w - 1] as u32;
            acc -= row[clamp_x(x as isize - r as isize - 1)] as u32;
            out[x] = acc;
        }
    }
    let clamp_y = |y: isize| y.clamp(0, h as isize - 1) as usize;
    buf.vsum.clear();
    buf.vsum.resize(w, 0);
    for k in -(r as isize)..=r as isize {
        let src = &buf.hsum[clamp_y(k) * w..(clamp_y(k) + 1) * w];
        for (v, s) in buf.vsum.iter_mut().zip(src) {
            *v += s;
        }
    }
    let n = (window * window) as u32;
    let off = offset as u32;
    for y in 0..h {
        if y > 0 {
            let add = clamp_y(y as isize + r as isize) * w;
            let sub = clamp_y(y as isize - r as isize - 1) * w;
            let (add, sub) = (&buf.hsum[add..add + w], &buf.hsum[sub..sub + w]);
            for ((v, a), s) in buf.vsum.iter_mut().zip(add).zip(sub) {
                *v = *v + a - s;
            }
        }
        let row = img.row(y);
        let out = &mut mask[y * w..(y + 1) * w];
        if bright {
            // v > mean + offset  ⇔  v·n > sum + offset·n
            for ((o, &v), &s) in out.iter_mut().zip(row).zip(&buf.vsum) {
                *o = (v as u32 * n > s + off * n) as u8;
            }
        } else {
            // v < mean − offset  ⇔  (v + offset)·n < sum
            for ((o, &v), &s) in out.iter_mut().zip(row).zip(&buf.vsum) {
                *o = ((v as u32 + off) * n < s) as u8;
            }
        }
    }
}

/// Box-averages the image by an integer factor (for the downscaled segmentation pass).
pub fn downscale(img: &GrayImage, factor: usize) -> GrayImage {
    let (w, h) = (img.width() / factor, img.height() / factor);
    let mut data = vec![0u8; w * h];
    let n = (factor * factor) as u32;
    if factor == 2 {
        // The common case, written so that it vectorises.
        for (y, out) in data.chunks_exact_mut(w.max(1)).enumerate().take(h) {
            let r0 = &img.row(2 * y)[..2 * w];
            let r1 = &img.row(2 * y + 1)[..2 * w];
            for ((o, a), b) in out
                .iter_mut()
                .zip(r0.chunks_exact(2))
                .zip(r1.chunks_exact(2))
            {
                *o = ((a[0] as u16 + a[1] as u16 + b[0] as u16 + b[1] as u16 + 2) >> 2) as u8;
            }
        }
        return GrayImage::from_vec(w, h, data).expect("size matches");
    }
    let mut acc = vec![0u32; w];
    for (y, out) in data.chunks_exact_mut(w.max(1)).enumerate().take(h) {
        acc.iter_mut().for_each(|a| *a = 0);
        for dy in 0..factor {
            let row = &img.row(y * factor + dy)[..w * factor];
            for (a, px) in acc.iter_mut().zip(row.chunks_exact(factor)) {
                *a += px.iter().map(|&v| v as u32).sum::<u32>();
            }
        }
        for (o, &a) in out.iter_mut().zip(&acc) {
            *o = ((a + n / 2) / n) as u8;
        }
    }
    GrayImage::from_vec(w, h, data).expect("size matches")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dark_square_on_white_is_marked() {
        let mut img = GrayImage::filled(40, 40, 220);
        for y in 10..30 {
            for x in 10..30 {
                img.set_pixel(x, y, [30]);
            }
        }
        let mut buf = ThresholdBuffers::default();
        let mut mask = Vec::new();
        adaptive_threshold(&img, 15, 7, false, &mut buf, &mut mask);
        assert_eq!(mask[10 * 40 + 10], 1);
        assert_eq!(mask[5 * 40 + 5], 0);
        // The centre of a large uniform dark area is not darker than its surroundings.
        adaptive_threshold(&img, 3, 7, false, &mut buf, &mut mask);
        assert_eq!(mask[20 * 40 + 20], 0);
        assert_eq!(mask[10 * 40 + 10], 1);
        adaptive_threshold(&img, 15, 7, true, &mut buf, &mut mask);
        assert_eq!(
            mask[10 * 40 + 9],
            1,
            "white next to the dark square is bright"
        );
    }

    #[test]
    fn running_sums_equal_a_direct_box_mean() {
        let mut img = GrayImage::filled(23, 17, 0);
        for y in 0..17 {
            for x in 0..23 {
                img.set_pixel(x, y, [((x * 37 + y * 91) % 251) as u8]);
            }
        }
        let (mut buf, mut mask) = (ThresholdBuffers::default(), Vec::new());
        for window in [3usize, 7, 21, 51] {
            let r = (window / 2) as isize;
            adaptive_threshold(&img, window, 5, false, &mut buf, &mut mask);
            for y in 0..17usize {
                for x in 0..23usize {
                    let mut sum = 0u32;
                    for dy in -r..=r {
                        for dx in -r..=r {
                            let xx = (x as isize + dx).clamp(0, 22) as usize;
                            let yy = (y as isize + dy).clamp(0, 16) as usize;
                            sum += img.get(xx, yy) as u32;
                        }
                    }
                    let n = (window * window) as u32;
                    let want = ((img.get(x, y) as u32 + 5) * n < sum) as u8;
                    assert_eq!(mask[y * 23 + x], want, "window {window} at ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn downscale_averages() {
        let img = GrayImage::from_vec(4, 2, vec![0, 100, 200, 200, 100, 200, 0, 0]).unwrap();
        assert_eq!(downscale(&img, 2).as_bytes(), &[100, 100]);
    }
}
