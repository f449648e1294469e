//! The four pixels around sub-pixel positions, four positions at a time (AVX2 gathers), for
//! the bilinear samplers of the decoder and the edge profiles.

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2 {
    use std::arch::x86_64::*;

    use tagtrail_image::GrayImage;

    /// An image as the gathers read it.
    pub(crate) struct Pixels {
        base: *const i32,
        w: i32,
        /// Largest x and y whose cell the gathers may read: w − 4 and h − 2 (four bytes from
        /// a cell's top-left and from the row below).
        x_max: f64,
        y_max: f64,
    }

    impl Pixels {
        /// `None` for images the 32-bit indices cannot address or too small to gather in.
        pub(crate) fn new(img: &GrayImage) -> Option<Self> {
            let (w, h) = (img.width(), img.height());
            (w >= 4 && h >= 2 && w * h < i32::MAX as usize).then(|| Pixels {
                base: img.as_bytes().as_ptr() as *const i32,
                w: w as i32,
                x_max: (w - 4) as f64,
                y_max: (h - 2) as f64,
            })
        }

        /// Whether every lane of `(x, y)` may be gathered (NaN lanes may not).
        #[inline]
        #[target_feature(enable = "avx2")]
        pub(crate) fn holds(&self, x: __m256d, y: __m256d) -> bool {
            let zero = _mm256_setzero_pd();
            let ok = _mm256_and_pd(
                _mm256_and_pd(
                    _mm256_cmp_pd::<_CMP_GE_OQ>(x, zero),
                    _mm256_cmp_pd::<_CMP_LE_OQ>(x, _mm256_set1_pd(self.x_max)),
                ),
                _mm256_and_pd(
                    _mm256_cmp_pd::<_CMP_GE_OQ>(y, zero),
                    _mm256_cmp_pd::<_CMP_LE_OQ>(y, _mm256_set1_pd(self.y_max)),
                ),
            );
            _mm256_movemask_pd(ok) == 0b1111
        }

        /// The pixels `(x0, y0)`, `(x0 + 1, y0)`, `(x0, y0 + 1)`, `(x0 + 1, y0 + 1)` of each
        /// lane's cell (`x0 = ⌊x⌋`, `y0 = ⌊y⌋`) and the fractions `x − x0`, `y − y0`.
        ///
        /// # Safety
        /// [`Pixels::holds`] must be true of `(x, y)`.
        #[inline]
        #[target_feature(enable = "avx2")]
        pub(crate) unsafe fn cell(&self, x: __m256d, y: __m256d) -> [__m256d; 6] {
            // x, y ≥ 0: truncation is the floor.
            let (x0, y0) = (_mm256_cvttpd_epi32(x), _mm256_cvttpd_epi32(y));
            let fx = _mm256_sub_pd(x, _mm256_cvtepi32_pd(x0));
            let fy = _mm256_sub_pd(y, _mm256_cvtepi32_pd(y0));
            let w = _mm_set1_epi32(self.w);
            let idx = _mm_add_epi32(_mm_mullo_epi32(y0, w), x0);
            // SAFETY: idx + 3 and idx + w + 3 lie in the image (the caller's `holds`).
            let (top, bottom) = unsafe {
                (
                    _mm_i32gather_epi32::<1>(self.base, idx),
                    _mm_i32gather_epi32::<1>(self.base, _mm_add_epi32(idx, w)),
                )
            };
            let byte = _mm_set1_epi32(0xff);
            let px = |v: __m128i| _mm256_cvtepi32_pd(_mm_and_si128(v, byte));
            [
                px(top),
                px(_mm_srli_epi32::<8>(top)),
                px(bottom),
                px(_mm_srli_epi32::<8>(bottom)),
                fx,
                fy,
            ]
        }
    }
}
