//! A side's mean intensity profile across its edge: bilinear samples on lines parallel to the
//! side, averaged along it. Every quad that fails to decode has its sides snapped with it, so
//! it is a good part of a frame's cost; where the CPU has AVX2 four offsets are sampled at a
//! time with gathers, in the same arithmetic as [`GrayImage::sample_bilinear`] (same bits;
//! samples too near the image border for a gather take the scalar path).

use nalgebra::{Point2, Vector2};
use tagtrail_image::GrayImage;

/// The mean over `along` positions `t_j = t0 + (1 − 2·t0)·(j + ½)/along` of the bilinear
/// samples at `a + ab·t_j + n_out·s_i`, for the offsets `s_i = lo + i·step`, `i < n`.
pub(crate) fn side_profile(
    img: &GrayImage,
    a: Point2<f64>,
    ab: Vector2<f64>,
    n_out: Vector2<f64>,
    (lo, step, n): (f64, f64, usize),
    t0: f64,
    along: usize,
) -> Vec<f64> {
    let t = |j: usize| t0 + (1.0 - 2.0 * t0) * (j as f64 + 0.5) / along as f64;
    let offset = |i: usize| lo + i as f64 * step;
    let mut out = vec![0.0; n];
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2")
        && let Some(px) = crate::bilinear::avx2::Pixels::new(img)
    {
        // SAFETY: AVX2 checked above.
        done = unsafe { avx2::profile(&px, a, ab, n_out, (lo, step, n), t0, along, &mut out) };
    }
    for (i, o) in out.iter_mut().enumerate().skip(done) {
        let s = offset(i);
        *o = (0..along)
            .map(|j| {
                let p = a + ab * t(j) + n_out * s;
                img.sample_bilinear(p.x, p.y)
            })
            .sum::<f64>()
            / along as f64;
    }
    out
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use nalgebra::{Point2, Vector2};

    use crate::bilinear::avx2::Pixels;

    /// [`super::side_profile`] for the leading offsets, in blocks of four, while every sample
    /// of a block can be gathered; returns how many offsets it filled.
    #[allow(clippy::too_many_arguments)]
    #[target_feature(enable = "avx2")]
    pub(super) fn profile(
        px: &Pixels,
        a: Point2<f64>,
        ab: Vector2<f64>,
        n_out: Vector2<f64>,
        (lo, step, n): (f64, f64, usize),
        t0: f64,
        along: usize,
        out: &mut [f64],
    ) -> usize {
        let set = _mm256_set1_pd;
        let one = set(1.0);
        for b in 0..n / 4 {
            let i = 4 * b;
            // s = lo + i·step, lane by lane as the scalar code computes it.
            let s = _mm256_set_pd(
                lo + (i + 3) as f64 * step,
                lo + (i + 2) as f64 * step,
                lo + (i + 1) as f64 * step,
                lo + i as f64 * step,
            );
            let (sx, sy) = (
                _mm256_mul_pd(set(n_out.x), s),
                _mm256_mul_pd(set(n_out.y), s),
            );
            let mut acc = _mm256_setzero_pd();
            for j in 0..along {
                let t = t0 + (1.0 - 2.0 * t0) * (j as f64 + 0.5) / along as f64;
                let x = _mm256_add_pd(set(a.x + ab.x * t), sx);
                let y = _mm256_add_pd(set(a.y + ab.y * t), sy);
                if !px.holds(x, y) {
                    return i;
                }
                // SAFETY: `holds` just checked.
                let [p00, p10, p01, p11, fx, fy] = unsafe { px.cell(x, y) };
                // As `GrayImage::sample_bilinear`.
                let gx = _mm256_sub_pd(one, fx);
                let upper = _mm256_add_pd(_mm256_mul_pd(p00, gx), _mm256_mul_pd(p10, fx));
                let lower = _mm256_add_pd(_mm256_mul_pd(p01, gx), _mm256_mul_pd(p11, fx));
                let v = _mm256_add_pd(
                    _mm256_mul_pd(upper, _mm256_sub_pd(one, fy)),
                    _mm256_mul_pd(lower, fy),
                );
                acc = _mm256_add_pd(acc, v);
            }
            let mean = _mm256_div_pd(acc, set(along as f64));
            out[i..i + 4].copy_from_slice(&to_array(mean));
        }
        4 * (n / 4)
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn to_array(v: __m256d) -> [f64; 4] {
        let mut o = [0.0; 4];
        // SAFETY: `o` holds four f64.
        unsafe { _mm256_storeu_pd(o.as_mut_ptr(), v) };
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gathered profile equals the scalar one bit for bit, inside and at the border.
    #[test]
    fn profile_matches_bilinear_sampling() {
        let (w, h) = (61, 47);
        let data: Vec<u8> = (0..w * h).map(|k| ((k * 37 + k / 7) % 251) as u8).collect();
        let img = GrayImage::from_vec(w, h, data).unwrap();
        for (a, ab, n_out) in [
            (
                Point2::new(10.3, 12.7),
                Vector2::new(30.1, 4.2),
                Vector2::new(0.138, -0.99),
            ),
            (
                Point2::new(50.9, 40.2),
                Vector2::new(-20.0, -30.5),
                Vector2::new(-0.836, 0.548),
            ),
            // Reaches outside: the clamped scalar path.
            (
                Point2::new(1.0, 1.0),
                Vector2::new(50.0, 0.0),
                Vector2::new(0.0, -1.0),
            ),
        ] {
            let n = 37;
            let got = side_profile(&img, a, ab, n_out, (-4.0, 0.25, n), 0.1, 10);
            for (i, g) in got.iter().enumerate() {
                let s = -4.0 + i as f64 * 0.25;
                let want = (0..10)
                    .map(|j| {
                        let t = 0.1 + 0.8 * (j as f64 + 0.5) / 10.0;
                        let p = a + ab * t + n_out * s;
                        img.sample_bilinear(p.x, p.y)
                    })
                    .sum::<f64>()
                    / 10.0;
                assert_eq!(g.to_bits(), want.to_bits(), "offset {i}: {g} vs {want}");
            }
        }
    }
}
