//! Step 1: the working raster. The full-resolution image is averaged down to about
//! `px_per_cm` (an integer factor, box filter), then thresholded (Otsu, or a fixed level) into
//! the mask of dark (line) pixels.

use tagtrail_image::GrayImage;

/// A gray raster of floats (0 black .. 255 white) at the working resolution.
#[derive(Debug, Clone)]
pub(crate) struct Raster {
    pub w: usize,
    pub h: usize,
    pub v: Vec<f32>,
}

/// Box-averages `img` by `factor` (the last partial row and column are averaged over what
/// they hold).
pub(crate) fn downsample(img: &GrayImage, factor: usize) -> Raster {
    let f = factor.max(1);
    let (w, h) = (img.width().div_ceil(f), img.height().div_ceil(f));
    let mut sum = vec![0u32; w * h];
    let mut cnt = vec![0u32; w * h];
    for y in 0..img.height() {
        let row = img.row(y);
        let base = (y / f) * w;
        for (x, &p) in row.iter().enumerate() {
            sum[base + x / f] += p as u32;
            cnt[base + x / f] += 1;
        }
    }
    let v = sum
        .iter()
        .zip(&cnt)
        .map(|(&s, &c)| if c > 0 { s as f32 / c as f32 } else { 255.0 })
        .collect();
    Raster { w, h, v }
}

/// Otsu's threshold of a gray raster (the level that best splits it in two classes).
pub(crate) fn otsu(r: &Raster) -> f32 {
    let mut hist = [0u64; 256];
    for &v in &r.v {
        hist[(v.round() as usize).min(255)] += 1;
    }
    let total: u64 = hist.iter().sum();
    let sum_all: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, &c)| i as f64 * c as f64)
        .sum();
    let (mut w0, mut sum0) = (0u64, 0.0f64);
    let (mut best, mut level) = (-1.0f64, 128usize);
    for (t, &c) in hist.iter().enumerate() {
        w0 += c;
        sum0 += t as f64 * c as f64;
        let w1 = total - w0;
        if w0 == 0 || w1 == 0 {
            continue;
        }
        let m0 = sum0 / w0 as f64;
        let m1 = (sum_all - sum0) / w1 as f64;
        let between = w0 as f64 * w1 as f64 * (m0 - m1).powi(2);
        if between > best {
            best = between;
            level = t;
        }
    }
    level as f32 + 0.5
}

/// Mean gray levels of the pixels below and above `t` (the ink and the paper).
pub(crate) fn levels(r: &Raster, t: f32) -> (f32, f32) {
    let (mut d, mut nd, mut l, mut nl) = (0.0f64, 0u64, 0.0f64, 0u64);
    for &v in &r.v {
        if v < t {
            d += v as f64;
            nd += 1;
        } else {
            l += v as f64;
            nl += 1;
        }
    }
    ((d / nd.max(1) as f64) as f32, (l / nl.max(1) as f64) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_and_splits() {
        let mut data = vec![250u8; 8 * 4];
        for y in 0..4 {
            for x in 0..4 {
                data[y * 8 + x] = 10;
            }
        }
        let img = GrayImage::from_vec(8, 4, data).unwrap();
        let r = downsample(&img, 2);
        assert_eq!((r.w, r.h), (4, 2));
        assert_eq!(r.v[0], 10.0);
        assert_eq!(r.v[3], 250.0);
        let t = otsu(&r);
        assert!(t > 10.0 && t < 250.0, "{t}");
        assert_eq!(levels(&r, t), (10.0, 250.0));
    }
}
