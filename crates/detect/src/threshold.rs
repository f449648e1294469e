//! Adaptive mean thresholding from one integral image shared by every window size.

use tagtrail_image::GrayImage;

/// Summed-area table with one extra row and column of zeros.
pub struct Integral {
    width: usize,
    height: usize,
    /// `(width+1)·(height+1)` sums; u64 so any image size is exact.
    sums: Vec<u64>,
}

impl Integral {
    /// Builds the table in one pass.
    pub fn new(img: &GrayImage) -> Self {
        let (w, h) = (img.width(), img.height());
        let stride = w + 1;
        let mut sums = vec![0u64; stride * (h + 1)];
        for y in 0..h {
            let row = img.row(y);
            let mut acc = 0u64;
            let (above, cur) = sums.split_at_mut((y + 1) * stride);
            let above = &above[y * stride..];
            let cur = &mut cur[..stride];
            for x in 0..w {
                acc += row[x] as u64;
                cur[x + 1] = above[x + 1] + acc;
            }
        }
        Integral {
            width: w,
            height: h,
            sums,
        }
    }

    /// Sum and pixel count of the box `[x0, x1) × [y0, y1)`.
    #[inline]
    fn box_sum(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> (u64, u64) {
        let s = self.width + 1;
        let v = self.sums[y1 * s + x1] + self.sums[y0 * s + x0]
            - self.sums[y0 * s + x1]
            - self.sums[y1 * s + x0];
        (v, ((x1 - x0) * (y1 - y0)) as u64)
    }
}

/// Marks pixels darker (or, with `bright`, brighter) than the mean of their `window`² box by
/// more than `offset`: `mask[i] = 1`. Boxes are clipped at the image border.
pub fn adaptive_threshold(
    img: &GrayImage,
    integral: &Integral,
    window: usize,
    offset: u8,
    bright: bool,
    mask: &mut Vec<u8>,
) {
    let (w, h) = (img.width(), img.height());
    mask.clear();
    mask.resize(w * h, 0);
    let r = window / 2;
    let off = offset as u64;
    for y in 0..h {
        let y0 = y.saturating_sub(r);
        let y1 = (y + r + 1).min(h);
        let row = img.row(y);
        let out = &mut mask[y * w..(y + 1) * w];
        // Interior columns use a fixed box width; only the borders need clipping.
        for x in 0..w {
            let x0 = x.saturating_sub(r);
            let x1 = (x + r + 1).min(w);
            let (sum, n) = integral.box_sum(x0, y0, x1, y1);
            let v = row[x] as u64;
            out[x] = if bright {
                // v > mean + offset  ⇔  (v - offset)·n > sum
                (v >= off && (v - off) * n > sum) as u8
            } else {
                // v < mean - offset  ⇔  (v + offset)·n < sum
                ((v + off) * n < sum) as u8
            };
        }
    }
    debug_assert_eq!(integral.height, h);
}

/// Box-averages the image by an integer factor (for the downscaled segmentation pass).
pub fn downscale(img: &GrayImage, factor: usize) -> GrayImage {
    let (w, h) = (img.width() / factor, img.height() / factor);
    let mut data = Vec::with_capacity(w * h);
    let n = (factor * factor) as u32;
    for y in 0..h {
        for x in 0..w {
            let mut acc = 0u32;
            for dy in 0..factor {
                let row = img.row(y * factor + dy);
                for dx in 0..factor {
                    acc += row[x * factor + dx] as u32;
                }
            }
            data.push(((acc + n / 2) / n) as u8);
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
        let integral = Integral::new(&img);
        let mut mask = Vec::new();
        adaptive_threshold(&img, &integral, 15, 7, false, &mut mask);
        assert_eq!(mask[10 * 40 + 10], 1);
        assert_eq!(mask[5 * 40 + 5], 0);
        // The centre of a large uniform dark area is not darker than its surroundings.
        adaptive_threshold(&img, &integral, 3, 7, false, &mut mask);
        assert_eq!(mask[20 * 40 + 20], 0);
        assert_eq!(mask[10 * 40 + 10], 1);
        adaptive_threshold(&img, &integral, 15, 7, true, &mut mask);
        assert_eq!(
            mask[10 * 40 + 9],
            1,
            "white next to the dark square is bright"
        );
    }

    #[test]
    fn downscale_averages() {
        let img = GrayImage::from_vec(4, 2, vec![0, 100, 200, 200, 100, 200, 0, 0]).unwrap();
        assert_eq!(downscale(&img, 2).as_bytes(), &[100, 100]);
    }
}
