//! Adaptive mean thresholding from one integral image of the border-replicated frame (as
//! OpenCV's `adaptiveThreshold` replicates borders), shared by every window size: the sums
//! cost about five operations a pixel once, each window's mask four lane-wise additions.

use tagtrail_image::GrayImage;

/// Integral image of the frame padded by `pad` replicated pixels on every side, in wrapping
/// `u32` arithmetic: a box sum is a difference of four entries, exact modulo 2³², and a box
/// holds far less than 2³² (a 4095² window of 255). Reused between frames.
#[derive(Default)]
pub struct BoxSums {
    sums: Vec<u32>,
    /// Row stride of `sums`: padded width + 1.
    stride: usize,
    pad: usize,
    width: usize,
    height: usize,
}

impl BoxSums {
    /// Builds the sums of `img` for windows of radius up to `pad`.
    pub fn build(&mut self, img: &GrayImage, pad: usize) {
        let (w, h) = (img.width(), img.height());
        let (pw, ph) = (w + 2 * pad, h + 2 * pad);
        let stride = pw + 1;
        *self = BoxSums {
            sums: std::mem::take(&mut self.sums),
            stride,
            pad,
            width: w,
            height: h,
        };
        // Rows are appended, not written into a zeroed buffer: a fresh buffer then costs no
        // memset.
        self.sums.clear();
        self.sums.reserve(stride * (ph + 1));
        self.sums.resize(stride, 0);
        if w == 0 || h == 0 {
            return;
        }
        let mut line = vec![0u8; pw];
        for py in 0..ph {
            let row = img.row(py.saturating_sub(pad).min(h - 1));
            line[..pad].fill(row[0]);
            line[pad..pad + w].copy_from_slice(&row[..w]);
            line[pad + w..].fill(row[w - 1]);
            // The row's prefix sums (serial) appended, then the row above added (lane-wise)
            // in place: no row buffer to copy.
            let mut acc = 0u32;
            self.sums.push(0);
            self.sums.extend(line.iter().map(|&v| {
                acc = acc.wrapping_add(v as u32);
                acc
            }));
            let (done, cur) = self.sums.split_at_mut((py + 1) * stride);
            let prev = &done[py * stride..];
            for (o, &p) in cur.iter_mut().zip(prev) {
                *o = o.wrapping_add(p);
            }
        }
    }
}

/// Marks pixels darker (or, with `bright`, brighter) than the mean of their `window`² box by
/// more than `offset`: `mask[i] = 1`. `sums` must be built on this image with a pad of at
/// least `window / 2`.
pub fn adaptive_threshold(
    img: &GrayImage,
    sums: &BoxSums,
    window: usize,
    offset: u8,
    bright: bool,
    mask: &mut Vec<u8>,
) {
    let (w, h) = (img.width(), img.height());
    assert!(
        sums.width == w && sums.height == h && sums.pad >= window / 2,
        "box sums built for another image or a smaller window"
    );
    // Every element is overwritten below: only the length must be right (no memset).
    mask.resize(w * h, 0);
    if w == 0 || h == 0 {
        return;
    }
    // Lane-wise u32 multiplies need SSE4.1 (baseline x86-64 has only SSE2): eight lanes
    // where the CPU has AVX2.
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe { threshold_rows_avx2(img, sums, window, offset, bright, mask) };
    }
    threshold_rows(img, sums, window, offset, bright, mask);
}

/// [`threshold_rows`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn threshold_rows_avx2(
    img: &GrayImage,
    sums: &BoxSums,
    window: usize,
    offset: u8,
    bright: bool,
    mask: &mut [u8],
) {
    threshold_rows(img, sums, window, offset, bright, mask);
}

#[inline(always)]
fn threshold_rows(
    img: &GrayImage,
    sums: &BoxSums,
    window: usize,
    offset: u8,
    bright: bool,
    mask: &mut [u8],
) {
    let (w, h) = (img.width(), img.height());
    let r = window / 2;
    let (pad, stride) = (sums.pad, sums.stride);
    // Padded column of the box's left edge and one past its right edge, for pixel x = 0.
    let (c0, c1) = (pad - r, pad + r + 1);
    let n = (window * window) as u32;
    let off = offset as u32;
    for y in 0..h {
        let top = &sums.sums[(y + pad - r) * stride..][..stride];
        let bottom = &sums.sums[(y + pad + r + 1) * stride..][..stride];
        let row = img.row(y);
        let out = &mut mask[y * w..(y + 1) * w];
        // Equal-length slices, indexed: no bounds checks, so the loops run lane-wise.
        let (a, b) = (&bottom[c1..c1 + w], &top[c1..c1 + w]);
        let (c, d) = (&bottom[c0..c0 + w], &top[c0..c0 + w]);
        let row = &row[..w];
        let sum = |x: usize| {
            a[x].wrapping_sub(b[x])
                .wrapping_sub(c[x])
                .wrapping_add(d[x])
        };
        if bright {
            // v > mean + offset  ⇔  v·n > sum + offset·n
            for x in 0..w {
                out[x] = (row[x] as u32 * n > sum(x) + off * n) as u8;
            }
        } else {
            // v < mean − offset  ⇔  (v + offset)·n < sum
            for x in 0..w {
                out[x] = ((row[x] as u32 + off) * n < sum(x)) as u8;
            }
        }
    }
}

/// Box-averages the image by an integer factor (for the downscaled segmentation pass).
pub fn downscale(img: &GrayImage, factor: usize) -> GrayImage {
    downscale_into(img, factor, Vec::new())
}

/// [`downscale`] into `data`'s allocation (reused from frame to frame).
pub fn downscale_into(img: &GrayImage, factor: usize, mut data: Vec<u8>) -> GrayImage {
    let (w, h) = (img.width() / factor, img.height() / factor);
    // Every element is overwritten below: only the length must be right.
    data.resize(w * h, 0);
    let n = (factor * factor) as u32;
    if factor == 2 {
        // The common case, written so that it vectorises; the pairwise shuffles are cheaper
        // in AVX2's wider lanes.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { halve_avx2(img, w, h, &mut data) };
            return GrayImage::from_vec(w, h, data).expect("size matches");
        }
        halve(img, w, h, &mut data);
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

/// 2×2 box average of `img` into the `w × h` buffer `data`.
#[inline(always)]
fn halve(img: &GrayImage, w: usize, h: usize, data: &mut [u8]) {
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
}

/// [`halve`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn halve_avx2(img: &GrayImage, w: usize, h: usize, data: &mut [u8]) {
    halve(img, w, h, data);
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
        let mut sums = BoxSums::default();
        sums.build(&img, 7);
        let mut mask = Vec::new();
        adaptive_threshold(&img, &sums, 15, 7, false, &mut mask);
        assert_eq!(mask[10 * 40 + 10], 1);
        assert_eq!(mask[5 * 40 + 5], 0);
        // The centre of a large uniform dark area is not darker than its surroundings.
        adaptive_threshold(&img, &sums, 3, 7, false, &mut mask);
        assert_eq!(mask[20 * 40 + 20], 0);
        assert_eq!(mask[10 * 40 + 10], 1);
        adaptive_threshold(&img, &sums, 15, 7, true, &mut mask);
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
        let (mut sums, mut mask) = (BoxSums::default(), Vec::new());
        sums.build(&img, 25);
        for window in [3usize, 7, 21, 51] {
            let r = (window / 2) as isize;
            adaptive_threshold(&img, &sums, window, 5, false, &mut mask);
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
    fn reused_buffers_give_what_fresh_ones_give() {
        let img = |w: usize, h: usize, seed: usize| {
            let mut im = GrayImage::filled(w, h, 0);
            for y in 0..h {
                for x in 0..w {
                    im.set_pixel(x, y, [((x * 37 + y * 91 + seed) % 251) as u8]);
                }
            }
            im
        };
        let (mut sums, mut mask) = (BoxSums::default(), Vec::new());
        for (w, h, pad, window) in [(90, 70, 11, 23), (23, 17, 4, 9), (40, 41, 25, 51)] {
            let im = img(w, h, w * h);
            sums.build(&im, pad);
            adaptive_threshold(&im, &sums, window, 5, false, &mut mask);
            let (mut fresh, mut want) = (BoxSums::default(), Vec::new());
            fresh.build(&im, pad);
            adaptive_threshold(&im, &fresh, window, 5, false, &mut want);
            assert_eq!(mask, want, "{w}x{h}");
            let small = downscale_into(&im, 2, downscale(&img(w + 10, h + 10, 1), 2).into_vec());
            assert_eq!(small, downscale(&im, 2));
        }
    }

    #[test]
    fn downscale_averages() {
        let img = GrayImage::from_vec(4, 2, vec![0, 100, 200, 200, 100, 200, 0, 0]).unwrap();
        assert_eq!(downscale(&img, 2).as_bytes(), &[100, 100]);
    }
}
