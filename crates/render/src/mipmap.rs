//! Area filtering of image textures: a mip-map pyramid (2×2 box reductions) sampled
//! trilinearly, with up to [`MAX_ANISOTROPY`] probes along the long axis of the pixel's
//! footprint. An image texture is often much finer than the pixels that see it (the e-Yantra
//! artwork has ≈14 texels per pixel across a 1080p view), and a point sample of it would
//! alias; the pyramid averages the texels a pixel covers.

use std::sync::Arc;

use nalgebra::{Point2, Vector2};
use tagtrail_image::GrayImage;

/// Most probes taken along an elongated footprint; beyond this ratio the footprint is
/// blurred along its short axis (as GPUs do at 16x; 8 keeps grazing views affordable).
pub const MAX_ANISOTROPY: usize = 8;

/// An image and its successive halvings down to 1×1.
#[derive(Debug, Clone)]
pub struct MipMap {
    base: Arc<GrayImage>,
    reduced: Vec<GrayImage>,
}

impl MipMap {
    /// Builds the pyramid of `base` (which must not be empty).
    pub fn new(base: Arc<GrayImage>) -> Self {
        let mut reduced: Vec<GrayImage> = Vec::new();
        loop {
            let last = reduced.last().unwrap_or(&base);
            if last.width() <= 1 && last.height() <= 1 {
                break;
            }
            let next = halve(last);
            reduced.push(next);
        }
        MipMap { base, reduced }
    }

    /// Number of levels, the full image included.
    pub fn levels(&self) -> usize {
        1 + self.reduced.len()
    }

    /// Level `k` (0 = the full image).
    pub fn level(&self, k: usize) -> &GrayImage {
        if k == 0 {
            &self.base
        } else {
            &self.reduced[k - 1]
        }
    }

    /// Full-resolution width and height.
    pub fn size(&self) -> (usize, usize) {
        (self.base.width(), self.base.height())
    }

    /// The mean texel value (0..255) over a footprint centred at `centre` and spanned by the
    /// edge vectors `du`, `dv` (level-0 texel coordinates, integer = texel centre).
    pub fn filtered(&self, centre: Point2<f64>, du: Vector2<f64>, dv: Vector2<f64>) -> f64 {
        let (lu, lv) = (du.norm(), dv.norm());
        let (major, major_len, minor_len) = if lu >= lv { (du, lu, lv) } else { (dv, lv, lu) };
        if !(major_len.is_finite() && minor_len.is_finite()) {
            return self.bilinear(0, centre);
        }
        let probes = ((major_len / minor_len.max(1e-12)).ceil() as usize).clamp(1, MAX_ANISOTROPY);
        let probe_size = minor_len.max(major_len / probes as f64);
        let lod = probe_size.max(1.0).log2().min((self.levels() - 1) as f64);
        let mut sum = 0.0;
        for i in 0..probes {
            let t = (i as f64 + 0.5) / probes as f64 - 0.5;
            sum += self.trilinear(centre + major * t, lod);
        }
        sum / probes as f64
    }

    fn trilinear(&self, p: Point2<f64>, lod: f64) -> f64 {
        let k = lod.floor() as usize;
        let f = lod - k as f64;
        let a = self.bilinear(k, p);
        if f <= 0.0 || k + 1 >= self.levels() {
            a
        } else {
            a * (1.0 - f) + self.bilinear(k + 1, p) * f
        }
    }

    /// Bilinear sample of level `k` at a level-0 position: a texel centre of level 0 at `x`
    /// lies at `(x + 0.5)·w_k/w_0 − 0.5` in level `k`.
    fn bilinear(&self, k: usize, p: Point2<f64>) -> f64 {
        let img = self.level(k);
        let sx = img.width() as f64 / self.base.width() as f64;
        let sy = img.height() as f64 / self.base.height() as f64;
        img.sample_bilinear((p.x + 0.5) * sx - 0.5, (p.y + 0.5) * sy - 0.5)
    }
}

/// 2×2 box reduction; an odd last row or column is averaged with itself.
fn halve(img: &GrayImage) -> GrayImage {
    let (w, h) = (img.width(), img.height());
    let (nw, nh) = (w.div_ceil(2), h.div_ceil(2));
    let src = img.as_bytes();
    let mut out = vec![0u8; nw * nh];
    for y in 0..nh {
        let r0 = &src[(2 * y) * w..(2 * y + 1) * w];
        let r1 = &src[(2 * y + 1).min(h - 1) * w..((2 * y + 1).min(h - 1) + 1) * w];
        let row = &mut out[y * nw..(y + 1) * nw];
        for (x, o) in row.iter_mut().enumerate() {
            let (x0, x1) = (2 * x, (2 * x + 1).min(w - 1));
            let s = r0[x0] as u32 + r0[x1] as u32 + r1[x0] as u32 + r1[x1] as u32;
            *o = ((s + 2) / 4) as u8;
        }
    }
    GrayImage::from_vec(nw, nh, out).expect("length is nw·nh")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(n: usize) -> Arc<GrayImage> {
        let data = (0..n * n)
            .map(|i| {
                if (i % n + i / n).is_multiple_of(2) {
                    0
                } else {
                    255
                }
            })
            .collect();
        Arc::new(GrayImage::from_vec(n, n, data).unwrap())
    }

    #[test]
    fn pyramid_goes_down_to_one_texel_and_keeps_the_mean() {
        let m = MipMap::new(checker(64));
        assert_eq!(m.levels(), 7);
        assert_eq!(m.level(6).width(), 1);
        assert!((m.level(6).get(0, 0) as i32 - 128).abs() <= 1);
        let odd = MipMap::new(Arc::new(GrayImage::filled(5, 3, 200)));
        assert_eq!((odd.level(1).width(), odd.level(1).height()), (3, 2));
        assert_eq!(odd.level(odd.levels() - 1).get(0, 0), 200);
    }

    #[test]
    fn a_large_footprint_averages_and_a_small_one_resolves() {
        let m = MipMap::new(checker(64));
        // 8x8 texels of a 1-texel checker: mean gray.
        let v = m.filtered(
            Point2::new(31.5, 31.5),
            Vector2::new(8.0, 0.0),
            Vector2::new(0.0, 8.0),
        );
        assert!((v - 127.5).abs() < 2.0, "{v}");
        // Sub-texel footprint on a texel centre gives that texel.
        let v = m.filtered(
            Point2::new(3.0, 4.0),
            Vector2::new(0.5, 0.0),
            Vector2::new(0.0, 0.5),
        );
        assert_eq!(v, 255.0);
        // A long thin footprint (16 x 1 texels) along a row still averages the row.
        let v = m.filtered(
            Point2::new(31.5, 10.0),
            Vector2::new(16.0, 0.0),
            Vector2::new(0.0, 1.0),
        );
        assert!((v - 127.5).abs() < 2.0, "{v}");
    }
}
