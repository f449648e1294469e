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
        let mut next = vec![0u32; stride];
        #[cfg(target_arch = "x86_64")]
        let avx2 = std::arch::is_x86_feature_detected!("avx2");
        for py in 0..ph {
            let row = img.row(py.saturating_sub(pad).min(h - 1));
            line[..pad].fill(row[0]);
            line[pad..pad + w].copy_from_slice(&row[..w]);
            line[pad + w..].fill(row[w - 1]);
            let prev = &self.sums[py * stride..(py + 1) * stride];
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: the CPU supports AVX2, checked above.
                unsafe { row_sums_avx2(&line, prev, &mut next) };
                self.sums.extend_from_slice(&next);
                continue;
            }
            row_sums(&line, prev, &mut next, 0);
            self.sums.extend_from_slice(&next);
        }
    }
}

/// One row of the integral image: `out[0] = prev[0]`, `out[i + 1] = prev[i + 1] + Σ line[..=i]`
/// (wrapping, as every sum of the table), from `line[from..]` on (`out[..=from]` already
/// set: the lane-wise version leaves the last few pixels to this).
#[inline(always)]
fn row_sums(line: &[u8], prev: &[u32], out: &mut [u32], from: usize) {
    if from == 0 {
        out[0] = prev[0];
    }
    let mut acc = out[from].wrapping_sub(prev[from]);
    for i in from..line.len() {
        acc = acc.wrapping_add(line[i] as u32);
        out[i + 1] = acc.wrapping_add(prev[i + 1]);
    }
}

/// [`row_sums`] eight pixels at a time: the prefix sum of eight widened pixels in three
/// shifted adds (two within each 128-bit half, one across), plus the running total and the
/// row above. Integer sums, so the same values as the serial loop.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn row_sums_avx2(line: &[u8], prev: &[u32], out: &mut [u32]) {
    use std::arch::x86_64::*;
    let n = line.len();
    assert!(prev.len() == n + 1 && out.len() == n + 1);
    out[0] = prev[0];
    let mut carry = _mm256_setzero_si256();
    let last = _mm256_set1_epi32(7);
    let mut i = 0;
    while i + 8 <= n {
        // SAFETY: i + 8 <= n bytes of `line`; i + 1 + 8 <= n + 1 words of `prev` and `out`.
        unsafe {
            let px = _mm_loadl_epi64(line.as_ptr().add(i) as *const __m128i);
            let mut x = _mm256_cvtepu8_epi32(px);
            x = _mm256_add_epi32(x, _mm256_slli_si256::<4>(x));
            x = _mm256_add_epi32(x, _mm256_slli_si256::<8>(x));
            // The low half's total into every lane of the high half.
            let low = _mm256_shuffle_epi32::<0xFF>(_mm256_permute2x128_si256::<0x08>(x, x));
            x = _mm256_add_epi32(_mm256_add_epi32(x, low), carry);
            carry = _mm256_permutevar8x32_epi32(x, last);
            let p = _mm256_loadu_si256(prev.as_ptr().add(i + 1) as *const __m256i);
            _mm256_storeu_si256(
                out.as_mut_ptr().add(i + 1) as *mut __m256i,
                _mm256_add_epi32(x, p),
            );
        }
        i += 8;
    }
    row_sums(line, prev, out, i);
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
    fn lane_wise_row_sums_equal_the_serial_ones() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            let mut state = 7u32;
            for n in [0usize, 1, 7, 8, 9, 16, 61, 1000] {
                let line: Vec<u8> = (0..n)
                    .map(|_| {
                        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                        (state >> 24) as u8
                    })
                    .collect();
                // Near u32::MAX, so the sums wrap as the table's do on huge images.
                let prev: Vec<u32> = (0..=n as u32).map(|i| u32::MAX - 300 + 97 * i).collect();
                let (mut serial, mut lanes) = (vec![0u32; n + 1], vec![0u32; n + 1]);
                row_sums(&line, &prev, &mut serial, 0);
                // SAFETY: AVX2 checked above.
                unsafe { row_sums_avx2(&line, &prev, &mut lanes) };
                assert_eq!(serial, lanes, "{n} pixels");
            }
        }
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
