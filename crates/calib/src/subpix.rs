//! Sub-pixel corner refinement, the method of OpenCV's `cornerSubPix` (Förstner): the corner is
//! the point `q` for which every image gradient `g(p)` in a window is orthogonal to `p − q`,
//! i.e. `Σ w g gᵀ (p − q) = 0`, solved iteratively with a Gaussian weight `w` over the window.
//! Same window semantics (half size), stopping rule (movement below `epsilon`) and fallback
//! (a corner that moves more than the half window keeps its start) as OpenCV, so with
//! `presmooth_sigma = 0` the corners match OpenCV's on the same start points.
//!
//! `presmooth_sigma > 0` first smooths the image around each corner with a Gaussian. The
//! estimator weighs every gradient in the window; on a sharp, aliased edge the bilinear
//! resampling of the window makes those gradients uneven and biases the corner (0.043 px on
//! the test pattern below, 0.08 px mean on a sharp render). Smoothing by σ = 1.5 px halves the
//! error against the renderer's truth under blur, motion blur, 60° tilt and uneven light
//! (`tests/chessboard_render.rs`), and on 20 rendered views it cuts the largest model error
//! over the image from 0.51 px (OpenCV's) to 0.11 px.

use nalgebra::Point2;
use serde::{Deserialize, Serialize};
use tagtrail_geometry::CameraModel;
use tagtrail_image::GrayImage;

use crate::bend::Bend;
use crate::xjunction::XFit;

/// Refinement parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubpixConfig {
    /// Half side of the search window, pixels: the window is `2h+1` square. Default 11, as in
    /// OpenCV's calibration sample (`winSize = (11, 11)`). Chessboard detection lowers it to
    /// fit the board's square size (see `ChessboardConfig`).
    pub half_window: usize,
    /// Most iterations (default 30, OpenCV's sample criteria).
    pub max_iterations: usize,
    /// Stop when the corner moves less than this, pixels (default 0.001).
    pub epsilon: f64,
    /// Gaussian smoothing of the image around each corner before refining, pixels (default 0:
    /// OpenCV's behaviour; chessboard and ChArUco detection use 1.5).
    #[serde(default)]
    pub presmooth_sigma: f64,
    /// How the corner is located (default [`SubpixMethod::Gradient`], OpenCV's).
    #[serde(default)]
    pub method: SubpixMethod,
}

/// Sub-pixel corner estimator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SubpixMethod {
    /// OpenCV's `cornerSubPix` iteration (on the pre-smoothed image if `presmooth_sigma > 0`).
    #[default]
    Gradient,
    /// A least-squares fit of a blurred X-junction to the raw pixels of a disc of radius
    /// `half_window + 0.5` (`xjunction.rs`), for half windows of at least 10 px; the gradient
    /// method where it does not apply or its fit is not accepted.
    XJunction,
}

impl Default for SubpixConfig {
    fn default() -> Self {
        SubpixConfig {
            half_window: 11,
            max_iterations: 30,
            epsilon: 0.001,
            presmooth_sigma: 0.0,
            method: SubpixMethod::Gradient,
        }
    }
}

/// Gaussian weight of OpenCV's mask: `exp(−(x/h)²) · exp(−(y/h)²)`.
fn mask(h: usize) -> Vec<f64> {
    let n = 2 * h + 1;
    let hf = h.max(1) as f64;
    let g: Vec<f64> = (0..n)
        .map(|i| {
            let x = (i as f64 - h as f64) / hf;
            (-x * x).exp()
        })
        .collect();
    let mut m = Vec::with_capacity(n * n);
    for gy in &g {
        for gx in &g {
            m.push(gy * gx);
        }
    }
    m
}

/// Integer-pixel access to the image, or to a smoothed copy of a region of it; coordinates
/// outside are clamped (border replicated).
enum Source<'a> {
    Raw(&'a GrayImage),
    Smoothed(Region),
}

/// A smoothed square region of the image, `side²` values from `(x0, y0)`.
struct Region {
    x0: i64,
    y0: i64,
    side: i64,
    data: Vec<f64>,
    /// Image size, for clamping like the raw image.
    w: i64,
    h: i64,
}

impl Source<'_> {
    #[inline]
    fn at(&self, x: i64, y: i64) -> f64 {
        match self {
            Source::Raw(img) => {
                let (w, h) = (img.width() as i64, img.height() as i64);
                let x = x.clamp(0, w - 1) as usize;
                let y = y.clamp(0, h - 1) as usize;
                img.as_bytes()[y * w as usize + x] as f64
            }
            Source::Smoothed(r) => {
                let x = x.clamp(0, r.w - 1).clamp(r.x0, r.x0 + r.side - 1) - r.x0;
                let y = y.clamp(0, r.h - 1).clamp(r.y0, r.y0 + r.side - 1) - r.y0;
                r.data[(y * r.side + x) as usize]
            }
        }
    }
}

/// Gaussian-smoothed copy of the `side²` region centred on pixel `(cx, cy)` (separable, the
/// image border replicated).
fn smoothed_region(img: &GrayImage, cx: i64, cy: i64, half: i64, sigma: f64) -> Region {
    let r = (3.0 * sigma).ceil() as i64;
    let k: Vec<f64> = (-r..=r)
        .map(|i| (-((i * i) as f64) / (2.0 * sigma * sigma)).exp())
        .collect();
    let ks: f64 = k.iter().sum();
    let k: Vec<f64> = k.iter().map(|v| v / ks).collect();
    let (w, h) = (img.width() as i64, img.height() as i64);
    let side = 2 * half + 1;
    let ext = side + 2 * r;
    let (x0, y0) = (cx - half, cy - half);
    let bytes = img.as_bytes();
    // The raw pixels of the region grown by r, clamped once per pixel.
    let mut raw = vec![0.0; (ext * ext) as usize];
    for yy in 0..ext {
        let y = (y0 - r + yy).clamp(0, h - 1);
        let row = &bytes[(y * w) as usize..((y + 1) * w) as usize];
        for xx in 0..ext {
            raw[(yy * ext + xx) as usize] = row[(x0 - r + xx).clamp(0, w - 1) as usize] as f64;
        }
    }
    let (ext, side, taps) = (ext as usize, side as usize, k.len());
    let mut tmp = vec![0.0; ext * side];
    for yy in 0..ext {
        let src = &raw[yy * ext..(yy + 1) * ext];
        let dst = &mut tmp[yy * side..(yy + 1) * side];
        for (xx, d) in dst.iter_mut().enumerate() {
            *d = src[xx..xx + taps].iter().zip(&k).map(|(a, b)| a * b).sum();
        }
    }
    let mut data = vec![0.0; side * side];
    for (i, kv) in k.iter().enumerate() {
        for yy in 0..side {
            let src = &tmp[(yy + i) * side..(yy + i + 1) * side];
            let dst = &mut data[yy * side..(yy + 1) * side];
            for (d, a) in dst.iter_mut().zip(src) {
                *d += kv * a;
            }
        }
    }
    Region {
        x0,
        y0,
        side: side as i64,
        data,
        w,
        h,
    }
}

/// A `(2h+3)²` bilinear patch centred on `c`, border replicated (OpenCV's `getRectSubPix`).
fn patch(src: &Source, c: Point2<f64>, h: usize, out: &mut Vec<f64>) {
    let n = 2 * h + 3;
    out.clear();
    let x0 = c.x - (h + 1) as f64;
    let y0 = c.y - (h + 1) as f64;
    let ix = x0.floor();
    let iy = y0.floor();
    let fx = x0 - ix;
    let fy = y0 - iy;
    let (ix, iy) = (ix as i64, iy as i64);
    let at = |x: i64, y: i64| src.at(x, y);
    let (w00, w01, w10, w11) = (
        (1.0 - fx) * (1.0 - fy),
        fx * (1.0 - fy),
        (1.0 - fx) * fy,
        fx * fy,
    );
    // Fast path: the patch lies inside the smoothed region (the usual case), so no clamping.
    if let Source::Smoothed(reg) = src {
        let (lx, ly) = (ix - reg.x0, iy - reg.y0);
        let inside = lx >= 0
            && ly >= 0
            && lx + (n as i64) < reg.side
            && ly + (n as i64) < reg.side
            && ix >= 0
            && iy >= 0
            && ix + (n as i64) < reg.w
            && iy + (n as i64) < reg.h;
        if inside {
            let side = reg.side as usize;
            for r in 0..n {
                let top = &reg.data[(ly as usize + r) * side + lx as usize..][..n + 1];
                let bottom = &reg.data[(ly as usize + r + 1) * side + lx as usize..][..n + 1];
                for k in 0..n {
                    out.push(
                        w00 * top[k] + w01 * top[k + 1] + w10 * bottom[k] + w11 * bottom[k + 1],
                    );
                }
            }
            return;
        }
    }
    for r in 0..n as i64 {
        for k in 0..n as i64 {
            let (x, y) = (ix + k, iy + r);
            out.push(
                w00 * at(x, y) + w01 * at(x + 1, y) + w10 * at(x, y + 1) + w11 * at(x + 1, y + 1),
            );
        }
    }
}

/// Refines each corner in place with half window `half_window` (overriding the config's).
pub fn refine_corners(img: &GrayImage, corners: &mut [Point2<f64>], config: &SubpixConfig) {
    if img.width() == 0 || img.height() == 0 {
        return;
    }
    let h = config.half_window.max(1);
    let mut gradient = Gradient::new(h);
    let mut xfit = XFit::default();
    for corner in corners.iter_mut() {
        let start = *corner;
        if !(start.x.is_finite() && start.y.is_finite()) {
            continue;
        }
        if config.method == SubpixMethod::XJunction
            && let Some(f) = xfit.fit(img, start, h as f64 + 0.5, XFIT_ITERATIONS, None)
        {
            *corner = f;
            continue;
        }
        *corner = gradient.refine(img, start, config);
    }
}

/// Fits each corner again, from its current position, as the crossing of the arcs that `lens`
/// (a camera estimate) makes of straight edges (`bend.rs`): the second pass of a calibration.
/// Only the X-junction fit models the bend, so a corner it refuses (or any corner, under the
/// gradient method) keeps its position.
pub fn refine_corners_through(
    img: &GrayImage,
    corners: &mut [Point2<f64>],
    config: &SubpixConfig,
    lens: &CameraModel,
) {
    if config.method != SubpixMethod::XJunction || img.width() == 0 || img.height() == 0 {
        return;
    }
    let r = config.half_window.max(1) as f64 + 0.5;
    let mut xfit = XFit::default();
    for corner in corners.iter_mut() {
        let Some(bend) = Bend::of_lens(lens, *corner) else {
            continue;
        };
        if let Some(f) = xfit.fit(img, *corner, r, XFIT_ITERATIONS, Some(&bend)) {
            *corner = f;
        }
    }
}

/// Most Gauss-Newton steps of the X-junction fit: from its start it settles (step under
/// 0.01 px) in two or three; one that needs more is not trusted.
const XFIT_ITERATIONS: usize = 4;

/// The `cornerSubPix` iteration for one half window, with its mask and patch buffer.
struct Gradient {
    h: usize,
    mask: Vec<f64>,
    buf: Vec<f64>,
}

impl Gradient {
    fn new(h: usize) -> Self {
        let np = 2 * h + 3;
        Gradient {
            h,
            mask: mask(h),
            buf: Vec::with_capacity(np * np),
        }
    }

    fn refine(
        &mut self,
        img: &GrayImage,
        start: Point2<f64>,
        config: &SubpixConfig,
    ) -> Point2<f64> {
        let h = self.h;
        let n = 2 * h + 1;
        let np = n + 2;
        let eps2 = config.epsilon.max(0.0).powi(2);
        let (m, buf) = (&self.mask, &mut self.buf);
        let mut c = start;
        // The smoothed region covers the window plus this much movement of the corner; it is
        // cut again around the corner if the corner goes further.
        const SLACK: i64 = 3;
        let sigma = config.presmooth_sigma;
        let make = |c: Point2<f64>| {
            if sigma > 0.0 {
                Source::Smoothed(smoothed_region(
                    img,
                    c.x.round() as i64,
                    c.y.round() as i64,
                    h as i64 + 2 + SLACK,
                    sigma,
                ))
            } else {
                Source::Raw(img)
            }
        };
        let mut centre = c;
        let mut src = make(c);
        for _ in 0..config.max_iterations.max(1) {
            if sigma > 0.0
                && ((c.x - centre.x).abs() > SLACK as f64 || (c.y - centre.y).abs() > SLACK as f64)
            {
                centre = c;
                src = make(c);
            }
            patch(&src, c, h, buf);
            let (mut a, mut b, mut cc, mut bb1, mut bb2) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for i in 0..n {
                let py = i as f64 - h as f64;
                let row = (i + 1) * np;
                for j in 0..n {
                    let k = row + j + 1;
                    let wgt = m[i * n + j];
                    let gx = buf[k + 1] - buf[k - 1];
                    let gy = buf[k + np] - buf[k - np];
                    let (gxx, gxy, gyy) = (gx * gx * wgt, gx * gy * wgt, gy * gy * wgt);
                    let px = j as f64 - h as f64;
                    a += gxx;
                    b += gxy;
                    cc += gyy;
                    bb1 += gxx * px + gxy * py;
                    bb2 += gxy * px + gyy * py;
                }
            }
            let det = a * cc - b * b;
            if det.abs() <= f64::EPSILON * f64::EPSILON {
                break;
            }
            let s = 1.0 / det;
            let next = Point2::new(
                c.x + cc * s * bb1 - b * s * bb2,
                c.y - b * s * bb1 + a * s * bb2,
            );
            let moved = (next - c).norm_squared();
            c = next;
            if c.x < 0.0 || c.y < 0.0 || c.x >= img.width() as f64 || c.y >= img.height() as f64 {
                break;
            }
            if moved <= eps2 {
                break;
            }
        }
        // Poor convergence (left the window): keep the start, as OpenCV does.
        if (c.x - start.x).abs() > h as f64 || (c.y - start.y).abs() > h as f64 || !c.x.is_finite()
        {
            c = start;
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An anti-aliased X-corner at a known sub-pixel position: the result is OpenCV 5.1's
    /// `cornerSubPix` on the same image, `(31.41268, 30.805183)`, which is 0.043 px from the
    /// truth (the method's bias on a perfectly sharp edge).
    #[test]
    fn finds_a_synthetic_x_corner() {
        let (w, h) = (64usize, 64usize);
        let truth = Point2::new(31.37, 30.81);
        let (ca, sa) = (0.3f64.cos(), 0.3f64.sin());
        let mut data = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                // 8x8 supersampling of a rotated checker quadrant pattern.
                let mut acc = 0.0f64;
                for sy in 0..8 {
                    for sx in 0..8 {
                        let px = x as f64 - 0.5 + (sx as f64 + 0.5) / 8.0 - truth.x;
                        let py = y as f64 - 0.5 + (sy as f64 + 0.5) / 8.0 - truth.y;
                        let (u, v) = (ca * px + sa * py, -sa * px + ca * py);
                        acc += if (u > 0.0) == (v > 0.0) { 220.0 } else { 30.0 };
                    }
                }
                data[y * w + x] = (acc / 64.0).round() as u8;
            }
        }
        let img = GrayImage::from_vec(w, h, data).unwrap();
        let mut c = [Point2::new(30.0, 32.0)];
        refine_corners(
            &img,
            &mut c,
            &SubpixConfig {
                half_window: 5,
                ..Default::default()
            },
        );
        assert!(
            (c[0] - Point2::new(31.41268, 30.805183)).norm() < 1e-4,
            "{:?}",
            c[0]
        );
        assert!((c[0] - truth).norm() < 0.05);
    }

    #[test]
    fn flat_image_keeps_the_start() {
        let img = GrayImage::filled(20, 20, 128);
        let mut c = [Point2::new(10.0, 10.0), Point2::new(f64::NAN, 1.0)];
        refine_corners(&img, &mut c, &SubpixConfig::default());
        assert_eq!(c[0], Point2::new(10.0, 10.0));
    }
}
