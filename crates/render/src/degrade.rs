//! What a real camera does to the signal, in the order it happens: optical blur (Gaussian),
//! motion blur (a line kernel), sensor noise (read noise plus shot noise), 8-bit quantisation,
//! and optionally JPEG compression. Noise is drawn from `Rng::fork(frame_seed, row)`, so an
//! image is the same whether its rows run on one thread or many.

use serde::{Deserialize, Serialize};
use tagtrail_geometry::Rng;
use tagtrail_image::GrayImage;

use crate::Fidelity;
use crate::buffer::{FloatImage, each_row};
use crate::error::{RenderError, non_negative, within};
use crate::ziggurat;

/// Degradations after lighting; all off by default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Degradations {
    /// Standard deviation of the Gaussian lens/defocus blur, pixels (0 = none).
    #[serde(default)]
    pub blur_sigma: f64,
    /// Length of the motion-blur streak, pixels (0 = none).
    #[serde(default)]
    pub motion_length: f64,
    /// Direction of the streak, radians from the image's +x towards +y.
    #[serde(default)]
    pub motion_angle: f64,
    /// Standard deviation of the signal-independent (read) noise, DN.
    #[serde(default)]
    pub noise_sigma: f64,
    /// Shot noise: the variance added per DN of signal (`σ² = noise_sigma² + shot_noise·DN`;
    /// the inverse of the electrons per DN).
    #[serde(default)]
    pub shot_noise: f64,
    /// JPEG quality 1..=100 of a compression round trip (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jpeg_quality: Option<u8>,
}

/// Largest blur accepted, pixels: kernels beyond this are not a camera any more.
const MAX_BLUR: f64 = 100.0;

impl Degradations {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), RenderError> {
        within("degradations.blur_sigma", self.blur_sigma, 0.0, MAX_BLUR)?;
        within(
            "degradations.motion_length",
            self.motion_length,
            0.0,
            MAX_BLUR,
        )?;
        if !self.motion_angle.is_finite() {
            return Err(RenderError::invalid(
                "degradations.motion_angle",
                "finite",
                self.motion_angle,
            ));
        }
        non_negative("degradations.noise_sigma", self.noise_sigma)?;
        non_negative("degradations.shot_noise", self.shot_noise)?;
        if let Some(q) = self.jpeg_quality
            && !(1..=100).contains(&q)
        {
            return Err(RenderError::invalid(
                "degradations.jpeg_quality",
                "in 1..=100",
                q,
            ));
        }
        Ok(())
    }

    /// Applies everything to a linear signal (DN) and returns the 8-bit image.
    pub fn apply(
        &self,
        img: FloatImage,
        frame_seed: u64,
        parallel: bool,
    ) -> Result<GrayImage, RenderError> {
        self.apply_with(img, frame_seed, parallel, Fidelity::Reference)
    }

    /// As [`apply`](Self::apply); with [`Fidelity::Fast`] the motion blur is one precomputed
    /// kernel (the same streak, to f32 rounding) and the noise is drawn by a Ziggurat (the
    /// same distribution, other draws).
    pub fn apply_with(
        &self,
        img: FloatImage,
        frame_seed: u64,
        parallel: bool,
        fidelity: Fidelity,
    ) -> Result<GrayImage, RenderError> {
        self.apply_binned(img, 1, frame_seed, parallel, fidelity)
    }

    /// As [`apply_with`](Self::apply_with), for an image whose pixels each bin `b×b` pixels
    /// of the camera these degradations are given in (`b = 1`: that camera's own pixels,
    /// the same image as `apply_with`). Each blur kernel is built for the camera's pixels
    /// and binned with them (a kernel of a pixel or two would lose most of its spread if
    /// drawn anew at `1/b` the length), and the noise is that of the mean of `b²`
    /// independent pixels: read noise `1/b`, shot noise variance `1/b²`. This is binning
    /// the full image, up to where the signal varies inside a binned pixel (which the
    /// binned kernel takes as its mean) and the 8-bit rounding of each pixel before the
    /// mean. A JPEG round trip, if any, is applied to the binned image.
    pub fn apply_binned(
        &self,
        img: FloatImage,
        b: usize,
        frame_seed: u64,
        parallel: bool,
        fidelity: Fidelity,
    ) -> Result<GrayImage, RenderError> {
        let fast = fidelity == Fidelity::Fast;
        let b = b.max(1);
        let mut img = img;
        if self.blur_sigma > 0.0 {
            img = if b == 1 {
                gaussian_blur(&img, self.blur_sigma, parallel)
            } else {
                let k = bin_kernel_1d(&gaussian_kernel(self.blur_sigma), b);
                separable_blur(&img, &k, parallel)
            };
        }
        if self.motion_length > 0.0 {
            img = if b > 1 {
                let taps = bin_taps(&motion_kernel(self.motion_length, self.motion_angle), b);
                convolve_taps(&img, &taps, parallel)
            } else if fast {
                motion_blur_kernel(&img, self.motion_length, self.motion_angle, parallel)
            } else {
                motion_blur(&img, self.motion_length, self.motion_angle, parallel)
            };
        }
        if self.noise_sigma > 0.0 || self.shot_noise > 0.0 {
            let noise = if fast { add_noise_fast } else { add_noise };
            let bf = b as f64;
            noise(
                &mut img,
                self.noise_sigma / bf,
                self.shot_noise / (bf * bf),
                frame_seed,
                parallel,
            );
        }
        let gray = if fast {
            img.to_gray_fast()
        } else {
            img.to_gray()
        };
        match self.jpeg_quality {
            Some(q) => jpeg_round_trip(&gray, q),
            None => Ok(gray),
        }
    }
}

/// Normalised Gaussian weights for offsets `-r..=r`, `r = ⌈3σ⌉`.
fn gaussian_kernel(sigma: f64) -> Vec<f32> {
    let r = (3.0 * sigma).ceil().max(1.0) as i64;
    let w: Vec<f64> = (-r..=r)
        .map(|k| (-(k * k) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f64 = w.iter().sum();
    w.iter().map(|v| (v / sum) as f32).collect()
}

/// The kernel `k` (offsets `-r..=r` in pixels) as seen by pixels binning `b` of them, for
/// a signal constant inside each binned pixel: binned neighbour `m` gets the weight of the
/// taps that land in it, averaged over the `b` source pixels of the binned one.
fn bin_kernel_1d(k: &[f32], b: usize) -> Vec<f32> {
    let taps: Vec<(i64, i64, f32)> = k
        .iter()
        .enumerate()
        .map(|(j, &w)| (j as i64 - (k.len() / 2) as i64, 0, w))
        .collect();
    let binned = bin_taps_along(&taps, b, false);
    let r = binned.iter().map(|t| t.0.abs()).max().unwrap_or(0);
    let mut out = vec![0.0f32; 2 * r as usize + 1];
    for (dx, _, w) in binned {
        out[(dx + r) as usize] += w;
    }
    out
}

/// 2-D taps `(dx, dy, w)` binned `b×b` (see [`bin_kernel_1d`]).
fn bin_taps(taps: &[(i64, i64, f32)], b: usize) -> Vec<(i64, i64, f32)> {
    bin_taps_along(taps, b, true)
}

fn bin_taps_along(taps: &[(i64, i64, f32)], b: usize, two_d: bool) -> Vec<(i64, i64, f32)> {
    let bi = b as i64;
    let rows = if two_d { bi } else { 1 };
    let share = 1.0 / (bi * rows) as f64;
    let mut out: std::collections::BTreeMap<(i64, i64), f64> = Default::default();
    for ty in 0..rows {
        for tx in 0..bi {
            for &(dx, dy, w) in taps {
                let m = ((tx + dx).div_euclid(bi), (ty + dy).div_euclid(bi));
                let m = if two_d { m } else { (m.0, 0) };
                *out.entry((m.1, m.0)).or_default() += w as f64 * share;
            }
        }
    }
    out.into_iter()
        .map(|((dy, dx), w)| (dx, dy, w as f32))
        .collect()
}

/// Separable Gaussian blur, edges clamped.
pub(crate) fn gaussian_blur(img: &FloatImage, sigma: f64, parallel: bool) -> FloatImage {
    separable_blur(img, &gaussian_kernel(sigma), parallel)
}

/// Separable blur by the symmetric kernel `k` (offsets `-r..=r`) along x then y, edges
/// clamped.
fn separable_blur(img: &FloatImage, k: &[f32], parallel: bool) -> FloatImage {
    let r = (k.len() / 2) as i64;
    let (w, h) = (img.width, img.height);
    let mut tmp = FloatImage::filled(w, h, 0.0);
    each_row(&mut tmp.data, w, parallel, |y, row| {
        let src = &img.data[y * w..(y + 1) * w];
        let clamped = |x: usize| {
            let mut acc = 0.0f32;
            for (j, wk) in k.iter().enumerate() {
                let sx = (x as i64 + j as i64 - r).clamp(0, w as i64 - 1) as usize;
                acc += wk * src[sx];
            }
            acc
        };
        // Away from the edges no tap is clamped: there the row is summed tap by tap over
        // shifted slices (the lanes of one multiply-add are neighbouring pixels). Each pixel
        // still adds the same products in the same order from the row's 0.0, so the result is
        // bit-identical to summing it pixel by pixel.
        let r = r as usize;
        let inner = r..w.saturating_sub(r).max(r);
        let n = inner.len();
        for (j, wk) in k.iter().enumerate().filter(|_| n > 0) {
            let shifted = &src[inner.start - r + j..inner.start - r + j + n];
            for (out, s) in row[inner.clone()].iter_mut().zip(shifted) {
                *out += wk * s;
            }
        }
        for x in (0..inner.start.min(w)).chain(inner.end.min(w)..w) {
            row[x] = clamped(x);
        }
    });
    let mut out = FloatImage::filled(w, h, 0.0);
    each_row(&mut out.data, w, parallel, |y, row| {
        for (j, wk) in k.iter().enumerate() {
            let sy = (y as i64 + j as i64 - r).clamp(0, h as i64 - 1) as usize;
            let src = &tmp.data[sy * w..(sy + 1) * w];
            for (o, s) in row.iter_mut().zip(src) {
                *o += wk * s;
            }
        }
    });
    out
}

/// The mean along a streak of `length` px through each pixel, sampled every half pixel
/// with bilinear interpolation (edges clamped).
pub(crate) fn motion_blur(img: &FloatImage, length: f64, angle: f64, parallel: bool) -> FloatImage {
    let steps = (2.0 * length).ceil().max(1.0) as usize + 1;
    let (s, c) = angle.sin_cos();
    let offsets: Vec<(f64, f64)> = (0..steps)
        .map(|k| {
            let t = (k as f64 / (steps - 1) as f64 - 0.5) * length;
            (t * c, t * s)
        })
        .collect();
    let (w, h) = (img.width, img.height);
    let sample = |x: f64, y: f64| -> f32 {
        let x = x.clamp(0.0, (w - 1) as f64);
        let y = y.clamp(0.0, (h - 1) as f64);
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
        let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let g = |x: usize, y: usize| img.data[y * w + x];
        let top = g(x0, y0) * (1.0 - fx) + g(x1, y0) * fx;
        let bottom = g(x0, y1) * (1.0 - fx) + g(x1, y1) * fx;
        top * (1.0 - fy) + bottom * fy
    };
    let mut out = FloatImage::filled(w, h, 0.0);
    let norm = 1.0 / steps as f32;
    each_row(&mut out.data, w, parallel, |y, row| {
        for (x, o) in row.iter_mut().enumerate() {
            let acc: f32 = offsets
                .iter()
                .map(|&(dx, dy)| sample(x as f64 + dx, y as f64 + dy))
                .sum();
            *o = acc * norm;
        }
    });
    out
}

/// Gaussian read noise plus signal-dependent shot noise (Gaussian approximation of Poisson).
fn add_noise(img: &mut FloatImage, sigma: f64, shot: f64, frame_seed: u64, parallel: bool) {
    let w = img.width;
    each_row(&mut img.data, w, parallel, |y, row| {
        let mut rng = Rng::fork(frame_seed, y as u64);
        for v in row.iter_mut() {
            let var = sigma * sigma + shot * (*v as f64).max(0.0);
            *v += (var.sqrt() * rng.normal()) as f32;
        }
    });
}

/// A streak's kernel: `(dx, dy, weight)` on whole-pixel offsets. Every bilinear sample of
/// [`motion_blur`] sits at the same fractional offset from every pixel, so its four weights
/// are the same everywhere and the streak is one convolution (clamping each tap's
/// coordinate is clamping the sample's, as the bilinear weights of a clamped sample all land
/// on the edge pixel).
fn motion_kernel(length: f64, angle: f64) -> Vec<(i64, i64, f32)> {
    let steps = (2.0 * length).ceil().max(1.0) as usize + 1;
    let (s, c) = angle.sin_cos();
    let mut taps: std::collections::BTreeMap<(i64, i64), f64> = Default::default();
    for k in 0..steps {
        let t = (k as f64 / (steps - 1) as f64 - 0.5) * length;
        let (dx, dy) = (t * c, t * s);
        let (ix, iy) = (dx.floor(), dy.floor());
        let (fx, fy) = (dx - ix, dy - iy);
        let (ix, iy) = (ix as i64, iy as i64);
        for (ox, oy, wt) in [
            (0, 0, (1.0 - fx) * (1.0 - fy)),
            (1, 0, fx * (1.0 - fy)),
            (0, 1, (1.0 - fx) * fy),
            (1, 1, fx * fy),
        ] {
            if wt > 0.0 {
                *taps.entry((iy + oy, ix + ox)).or_default() += wt / steps as f64;
            }
        }
    }
    taps.into_iter()
        .map(|((dy, dx), wt)| (dx, dy, wt as f32))
        .collect()
}

/// [`motion_blur`] as the convolution with its [`motion_kernel`]: a few multiply-adds per
/// pixel instead of a bilinear sample every half pixel of the streak.
pub(crate) fn motion_blur_kernel(
    img: &FloatImage,
    length: f64,
    angle: f64,
    parallel: bool,
) -> FloatImage {
    convolve_taps(img, &motion_kernel(length, angle), parallel)
}

/// The image convolved with `taps` (`(dx, dy, w)`: output `(x, y)` adds `w · in(x + dx,
/// y + dy)`), edges clamped.
fn convolve_taps(img: &FloatImage, taps: &[(i64, i64, f32)], parallel: bool) -> FloatImage {
    let (w, h) = (img.width, img.height);
    let mut out = FloatImage::filled(w, h, 0.0);
    each_row(&mut out.data, w, parallel, |y, row| {
        for &(dx, dy, wt) in taps {
            let sy = (y as i64 + dy).clamp(0, h as i64 - 1) as usize;
            let src = &img.data[sy * w..(sy + 1) * w];
            // Columns whose tap x + dx lies inside the row, then the clamped ends.
            let lo = (-dx).clamp(0, w as i64) as usize;
            let hi = (w as i64 - dx).clamp(lo as i64, w as i64) as usize;
            for (x, o) in row.iter_mut().enumerate().take(lo) {
                *o += wt * src[(x as i64 + dx).clamp(0, w as i64 - 1) as usize];
            }
            let shifted = &src[(lo as i64 + dx) as usize..(hi as i64 + dx) as usize];
            for (o, s) in row[lo..hi].iter_mut().zip(shifted) {
                *o += wt * s;
            }
            for (x, o) in row.iter_mut().enumerate().skip(hi) {
                *o += wt * src[(x as i64 + dx).clamp(0, w as i64 - 1) as usize];
            }
        }
    });
    out
}

/// [`add_noise`] with the normal deviates drawn by [`ziggurat::normal`]: the same
/// distribution for a fraction of Box–Muller's logarithm, root and sine per pixel.
fn add_noise_fast(img: &mut FloatImage, sigma: f64, shot: f64, frame_seed: u64, parallel: bool) {
    let w = img.width;
    let (var0, shot) = ((sigma * sigma) as f32, shot as f32);
    each_row(&mut img.data, w, parallel, |y, row| {
        let mut rng = Rng::fork(frame_seed, y as u64);
        let tables = ziggurat::tables();
        for v in row.iter_mut() {
            let var = var0 + shot * v.max(0.0);
            *v += var.sqrt() * ziggurat::normal_with(tables, &mut rng) as f32;
        }
    });
}

/// Encodes and decodes the image as a baseline JPEG in memory.
pub(crate) fn jpeg_round_trip(img: &GrayImage, quality: u8) -> Result<GrayImage, RenderError> {
    let mut bytes = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality)
        .encode(
            img.as_bytes(),
            img.width() as u32,
            img.height() as u32,
            image::ExtendedColorType::L8,
        )
        .map_err(|e| RenderError::Jpeg(e.to_string()))?;
    let decoded = image::load_from_memory_with_format(&bytes, image::ImageFormat::Jpeg)
        .map_err(|e| RenderError::Jpeg(e.to_string()))?
        .into_luma8();
    let (w, h) = decoded.dimensions();
    GrayImage::from_vec(w as usize, h as usize, decoded.into_raw())
        .map_err(|e| RenderError::Jpeg(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(w: usize, h: usize) -> FloatImage {
        let mut img = FloatImage::filled(w, h, 50.0);
        for y in 0..h {
            for x in w / 2..w {
                img.data[y * w + x] = 200.0;
            }
        }
        img
    }

    #[test]
    fn blur_keeps_the_mean_and_spreads_the_step_by_sigma() {
        let img = step(64, 8);
        let b = gaussian_blur(&img, 2.0, false);
        let mean =
            |i: &FloatImage| i.data.iter().map(|&v| v as f64).sum::<f64>() / i.data.len() as f64;
        assert!((mean(&b) - mean(&img)).abs() < 1e-3);
        // The step's 16%/84% points are one sigma either side of the edge at x = 31.5.
        let row: Vec<f32> = (0..64).map(|x| b.get(x, 4)).collect();
        let frac = |v: f32| (v - 50.0) / 150.0;
        assert!((frac(row[30]) - 0.2266).abs() < 0.01, "{}", frac(row[30]));
        assert!((frac(row[33]) - 0.7734).abs() < 0.01);
        assert_eq!(
            gaussian_blur(&img, 2.0, true),
            b,
            "threads do not change the result"
        );
    }

    #[test]
    fn blur_rows_by_slices_are_the_pixel_by_pixel_sums() {
        let mut rng = Rng::new(9);
        for (w, h, sigma) in [
            (1, 3, 0.6),
            (2, 2, 0.6),
            (3, 2, 0.6),
            (4, 2, 0.6),
            (3, 4, 1.0),
            (5, 5, 0.6),
            (37, 6, 0.6),
            (64, 3, 2.0),
        ] {
            let mut img = FloatImage::filled(w, h, 0.0);
            for v in img.data.iter_mut() {
                *v = 255.0 * rng.uniform() as f32;
            }
            let k = gaussian_kernel(sigma);
            let r = (k.len() / 2) as i64;
            let mut tmp = FloatImage::filled(w, h, 0.0);
            for y in 0..h {
                for x in 0..w {
                    let mut acc = 0.0f32;
                    for (j, wk) in k.iter().enumerate() {
                        let sx = (x as i64 + j as i64 - r).clamp(0, w as i64 - 1) as usize;
                        acc += wk * img.data[y * w + sx];
                    }
                    tmp.data[y * w + x] = acc;
                }
            }
            let mut want = FloatImage::filled(w, h, 0.0);
            for y in 0..h {
                for (j, wk) in k.iter().enumerate() {
                    let sy = (y as i64 + j as i64 - r).clamp(0, h as i64 - 1) as usize;
                    for x in 0..w {
                        want.data[y * w + x] += wk * tmp.data[sy * w + x];
                    }
                }
            }
            let got = gaussian_blur(&img, sigma, false);
            let same = got
                .data
                .iter()
                .zip(&want.data)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "{w}x{h} sigma {sigma}");
        }
    }

    #[test]
    fn motion_blur_smears_along_its_direction_only() {
        let img = step(64, 16);
        let horizontal = motion_blur(&img, 8.0, 0.0, false);
        let vertical = motion_blur(&img, 8.0, std::f64::consts::FRAC_PI_2, false);
        assert!((horizontal.get(31, 8) - 125.0).abs() < 10.0);
        assert_eq!(vertical.get(31, 8), 50.0);
        assert_eq!(vertical.get(32, 8), 200.0);
    }

    #[test]
    fn binned_kernels_are_the_kernels_seen_by_binned_pixels() {
        // A signal constant inside each 2×2 (and 3×3) block: blurring it at full resolution
        // and binning gives what the binned kernel does to the binned signal.
        let mut rng = Rng::new(9);
        for b in [2usize, 3] {
            let (bw, bh) = (13, 9);
            let coarse: Vec<f32> = (0..bw * bh).map(|_| 255.0 * rng.uniform() as f32).collect();
            let mut fine = FloatImage::filled(bw * b, bh * b, 0.0);
            for y in 0..bh * b {
                for x in 0..bw * b {
                    fine.data[y * bw * b + x] = coarse[(y / b) * bw + x / b];
                }
            }
            let binned = FloatImage {
                width: bw,
                height: bh,
                data: coarse.clone(),
            };
            // The full-resolution result, binned, against the binned one, `edge` binned
            // pixels away from the clamped edges.
            let agree = |fine_out: &FloatImage, got: &FloatImage, edge: usize, what: &str| {
                let mut want = vec![0.0f32; bw * bh];
                for y in 0..bh * b {
                    for x in 0..bw * b {
                        want[(y / b) * bw + x / b] +=
                            fine_out.data[y * bw * b + x] / (b * b) as f32;
                    }
                }
                for y in edge..bh - edge {
                    for x in edge..bw - edge {
                        let (a, c) = (want[y * bw + x], got.data[y * bw + x]);
                        assert!((a - c).abs() < 1e-2, "b {b} {what} at {x},{y}: {a} {c}");
                    }
                }
            };
            for sigma in [0.4, 0.6, 1.7] {
                let k = bin_kernel_1d(&gaussian_kernel(sigma), b);
                assert!((k.iter().sum::<f32>() - 1.0).abs() < 1e-5);
                agree(
                    &gaussian_blur(&fine, sigma, false),
                    &separable_blur(&binned, &k, false),
                    2,
                    &format!("sigma {sigma}"),
                );
            }
            for (length, angle) in [(1.8, 0.0), (5.3, 0.0), (3.0, 0.6)] {
                let taps = bin_taps(&motion_kernel(length, angle), b);
                assert!((taps.iter().map(|t| t.2).sum::<f32>() - 1.0).abs() < 1e-5);
                agree(
                    &motion_blur_kernel(&fine, length, angle, false),
                    &convolve_taps(&binned, &taps, false),
                    3,
                    &format!("streak {length}"),
                );
            }
        }
        // Binning by 1 keeps a kernel as it is.
        let k = gaussian_kernel(0.8);
        assert_eq!(bin_kernel_1d(&k, 1), k);
    }

    #[test]
    fn motion_kernel_is_the_sampled_streak() {
        // A random image, so that any misplaced tap shows.
        let mut rng = Rng::new(4);
        let mut img = FloatImage::filled(37, 23, 0.0);
        for v in img.data.iter_mut() {
            *v = 255.0 * rng.uniform() as f32;
        }
        for (length, angle) in [(0.3, 0.0), (2.2, 0.0), (7.5, 0.0), (3.1, 0.7), (4.0, -2.0)] {
            let a = motion_blur(&img, length, angle, false);
            let b = motion_blur_kernel(&img, length, angle, false);
            let worst = a
                .data
                .iter()
                .zip(&b.data)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0f32, f32::max);
            assert!(worst < 1e-3, "length {length} angle {angle}: {worst}");
        }
    }

    #[test]
    fn jpeg_changes_a_sharp_image_a_little() {
        // An edge off the 8x8 block grid, which JPEG cannot code exactly.
        let mut f = step(64, 64);
        for y in 0..64 {
            f.data[y * 64 + 29] = 200.0;
        }
        let g = f.to_gray();
        let j = jpeg_round_trip(&g, 50).unwrap();
        assert_eq!((j.width(), j.height()), (64, 64));
        let diff: u32 = g
            .as_bytes()
            .iter()
            .zip(j.as_bytes())
            .map(|(a, b)| a.abs_diff(*b) as u32)
            .sum();
        assert!(diff > 0 && diff < 64 * 64 * 10, "{diff}");
        assert!(
            Degradations {
                jpeg_quality: Some(0),
                ..Default::default()
            }
            .validate()
            .is_err()
        );
    }
}
