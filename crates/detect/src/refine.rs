//! Sub-pixel corners as intersections of the four edge lines.
//!
//! Each side's edge is fitted to the raw pixels of a band around it (no interpolation, so no
//! interpolation bias): intensity `I = B + C·R(n·p − ρ; σ)`, where `R` is a step blurred by a
//! Gaussian of `σ` and averaged over a square pixel (see [`ramp`]), fitted by
//! Levenberg-Marquardt over the line `(φ, ρ)`, the levels `B`, `C` and the blur `σ`. The model
//! is what a camera sees of a straight edge, so `ρ` is unbiased even for sharp axis-aligned
//! edges, and the levels come from the same fit rather than from samples that the marker's
//! inner cells or a neighbour may brighten. Adjacent sides intersect at the corners.

use nalgebra::{Matrix5, Point2, Vector2, Vector5};
use tagtrail_image::GrayImage;

use crate::config::RefineConfig;

/// Refines a clockwise (on screen) quad of a marker with `cells` cells per side. `None` when
/// an edge cannot be measured or a corner would move implausibly far.
pub fn refine_corners(
    img: &GrayImage,
    quad: &[Point2<f64>; 4],
    cells: usize,
    cfg: &RefineConfig,
) -> Option<[Point2<f64>; 4]> {
    let mut q = *quad;
    let side_len = (0..4)
        .map(|i| (q[(i + 1) % 4] - q[i]).norm())
        .fold(f64::MAX, f64::min);
    let cell = side_len / cells as f64;
    // A contour can cut a blurred corner by a few pixels on a small marker (2.6 px on a 20 px
    // DICT_7X7_50 marker in the demo); the re-read and the pattern check guard the rest.
    let max_shift = (1.5 * cell).max(3.0);
    for round in 0..cfg.iterations.max(1) {
        let mut lines = [(Point2::origin(), Vector2::zeros()); 4];
        for i in 0..4 {
            lines[i] = fit_edge(img, q[i], q[(i + 1) % 4], cells, cfg, round == 0)?;
        }
        let mut next = q;
        for i in 0..4 {
            // Corner i joins the side ending at it (i-1) and the side starting at it (i).
            next[i] = intersect(lines[(i + 3) % 4], lines[i])?;
        }
        let moved = (0..4).map(|i| (next[i] - q[i]).norm()).fold(0.0, f64::max);
        q = next;
        // Bands re-centred by less than a tenth of a pixel would fit the same pixels.
        if moved < 0.1 {
            break;
        }
    }
    for i in 0..4 {
        if (q[i] - quad[i]).norm() > max_shift || !q[i].x.is_finite() || !q[i].y.is_finite() {
            return None;
        }
    }
    Some(q)
}

/// Moves each side of a quad to the steepest rise of its mean profile (a few hundred bilinear
/// samples per side, no fitting): cheap enough to try on every quad that failed to decode,
/// which is how blurred markers whose thresholded contour shrank get read.
pub fn snap_quad(
    img: &GrayImage,
    quad: &[Point2<f64>; 4],
    cells: usize,
) -> Option<[Point2<f64>; 4]> {
    let mut lines = [(Point2::origin(), Vector2::zeros()); 4];
    for i in 0..4 {
        let (a, b) = (quad[i], quad[(i + 1) % 4]);
        let ab = b - a;
        let len = ab.norm();
        if len < 3.0 {
            return None;
        }
        let d = ab / len;
        let n_out = Vector2::new(d.y, -d.x);
        let cell = len / cells as f64;
        let shift = coarse_edge_offset(img, a, ab, n_out, cell, 0.15);
        lines[i] = (a + n_out * shift, d);
    }
    let mut out = *quad;
    for i in 0..4 {
        out[i] = intersect(lines[(i + 3) % 4], lines[i])?;
    }
    Some(out)
}

/// Most pixels used per edge; longer edges are subsampled along their length.
const MAX_EDGE_SAMPLES: usize = 300;

/// The edge line of side `a → b` as (point, unit direction).
fn fit_edge(
    img: &GrayImage,
    a: Point2<f64>,
    b: Point2<f64>,
    cells: usize,
    cfg: &RefineConfig,
    coarse: bool,
) -> Option<(Point2<f64>, Vector2<f64>)> {
    let ab = b - a;
    let len = ab.norm();
    if len < 3.0 {
        return None;
    }
    let d = ab / len;
    // Clockwise on screen: the marker is to the right of a → b; n_out points away from it.
    let n_out = Vector2::new(d.y, -d.x);
    let cell = len / cells as f64;
    // The band reaches into the black border ring (less than half a cell, so the inner white
    // cells stay out) and further out into the white quiet zone, so that both levels are seen
    // even for markers a few pixels per cell.
    let r_in = (0.45 * cell).clamp(1.0, cfg.max_profile_px);
    let r_out = (cfg.outer_band_cells * cell)
        .clamp(1.5, cfg.max_profile_px)
        .max(r_in);
    let r = r_out;
    let t0 = ((1.5 * r + 1.0) / len).clamp(0.05, 0.3);
    // Blur shrinks the thresholded contour; first move the side to the steepest rise of its
    // mean profile so the band is centred on the edge.
    let shift = if coarse {
        coarse_edge_offset(img, a, ab, n_out, cell, t0)
    } else {
        0.0
    };
    let a = a + n_out * shift;
    // Pixels of the band, walked line by line across the edge (rows for a mostly horizontal
    // edge, columns for a vertical one) so that the cost follows the band, not its bounding box.
    let mut samples = band_pixels(img, a, ab, n_out, t0, r_in, r_out);
    if samples.len() < 8 {
        return None;
    }
    // Coordinates relative to the side's midpoint keep φ and ρ decoupled.
    let mid = a + ab * 0.5;
    for s in &mut samples {
        s.0 = Point2::from(s.0 - mid);
    }
    let phi0 = n_out.y.atan2(n_out.x);
    let (phi, rho) = fit_edge_model(&samples, phi0, r_in, r_out)?;
    let n = Vector2::new(phi.cos(), phi.sin());
    let mut dir = Vector2::new(-n.y, n.x);
    if dir.dot(&d) < 0.0 {
        dir = -dir;
    }
    Some((mid + n * rho, dir))
}

/// Raw pixels `(centre, value)` of the band `t ∈ [t0, 1−t0]`, `s ∈ [−r_in, r_out]` around the
/// side `a + t·ab`, at most about `MAX_EDGE_SAMPLES` of them (lines are skipped evenly).
fn band_pixels(
    img: &GrayImage,
    a: Point2<f64>,
    ab: Vector2<f64>,
    n_out: Vector2<f64>,
    t0: f64,
    r_in: f64,
    r_out: f64,
) -> Vec<(Point2<f64>, f64)> {
    let len = ab.norm();
    let d = ab / len;
    let horizontal = d.x.abs() >= d.y.abs();
    // Walk the major axis (u) line by line; the minor axis (v) spans the band on each line.
    let (ua, va, du, dv, nv, w_u, w_v) = if horizontal {
        (a.x, a.y, d.x, d.y, n_out.y, img.width(), img.height())
    } else {
        (a.y, a.x, d.y, d.x, n_out.x, img.height(), img.width())
    };
    let (u_start, u_end) = {
        let (p, q) = (ua + du * len * t0, ua + du * len * (1.0 - t0));
        (p.min(q), p.max(q))
    };
    let lines = (u_end - u_start).max(0.0) as usize + 1;
    // On a line the band is (r_in + r_out) / |n_v| pixels tall.
    let per_line = ((r_in + r_out) / nv.abs().max(0.3)).ceil() as usize + 2;
    let stride = (lines * per_line / MAX_EDGE_SAMPLES).max(1);
    let mut out = Vec::with_capacity((lines / stride + 1) * per_line);
    let lo_u = u_start.ceil().max(0.0) as usize;
    let hi_u = (u_end.floor().max(-1.0) as isize).min(w_u as isize - 1);
    let mut u = lo_u as isize;
    while u <= hi_u {
        // Where the side crosses this line, and the band's extent along v.
        let v_line = va + (u as f64 - ua) * dv / du;
        let half = (r_in.max(r_out)) / nv.abs().max(0.3) + 1.0;
        let v0 = (v_line - half).floor().max(0.0) as usize;
        let v1 = ((v_line + half).ceil() as isize).min(w_v as isize - 1);
        for v in v0 as isize..=v1 {
            let (x, y) = if horizontal {
                (u as usize, v as usize)
            } else {
                (v as usize, u as usize)
            };
            let p = Point2::new(x as f64, y as f64);
            let rel = p - a;
            let t = rel.dot(&d) / len;
            let sd = rel.dot(&n_out);
            if t >= t0 && t <= 1.0 - t0 && sd >= -r_in && sd <= r_out {
                out.push((p, img.get(x, y) as f64));
            }
        }
        u += stride as isize;
    }
    out
}

/// Offset along `n_out` (px) of the steepest dark-to-light rise of the side's profile averaged
/// along it, searched from half a cell inside to one cell outside.
fn coarse_edge_offset(
    img: &GrayImage,
    a: Point2<f64>,
    ab: Vector2<f64>,
    n_out: Vector2<f64>,
    cell: f64,
    t0: f64,
) -> f64 {
    const STEP: f64 = 0.25;
    const ALONG: usize = 10;
    // Blur moves a thresholded contour by a few pixels at most, whatever the marker size.
    let lo = -(0.5 * cell).min(3.0) - 1.0;
    let hi = cell.min(4.0) + 1.0;
    let n = ((hi - lo) / STEP) as usize + 1;
    let profile: Vec<f64> = (0..n)
        .map(|i| {
            let s = lo + i as f64 * STEP;
            (0..ALONG)
                .map(|j| {
                    let t = t0 + (1.0 - 2.0 * t0) * (j as f64 + 0.5) / ALONG as f64;
                    let p = a + ab * t + n_out * s;
                    img.sample_bilinear(p.x, p.y)
                })
                .sum::<f64>()
                / ALONG as f64
        })
        .collect();
    // Central difference over ±0.5 px.
    let k = 2;
    let grad: Vec<f64> = (k..n - k)
        .map(|i| profile[i + k] - profile[i - k])
        .collect();
    let Some((imax, gmax)) = grad.iter().enumerate().max_by(|x, y| x.1.total_cmp(y.1)) else {
        return 0.0;
    };
    if *gmax < 5.0 {
        return 0.0;
    }
    // Parabolic peak.
    let frac = if imax > 0 && imax + 1 < grad.len() {
        let (l, c, r) = (grad[imax - 1], grad[imax], grad[imax + 1]);
        let den = l - 2.0 * c + r;
        if den.abs() > 1e-12 {
            (0.5 * (l - r) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        }
    } else {
        0.0
    };
    lo + (imax + k) as f64 * STEP + frac * STEP
}

/// The profile of a straight edge seen by square pixels: a unit step blurred by a Gaussian
/// of `sigma` and averaged over a pixel, `R(s) = ∫ Φ((s+u)/σ) du` for `u ∈ [−½, ½]`, which is
/// `σ·(G(a) − G(b))` with `a = (s+½)/σ`, `b = (s−½)/σ` and `G(z) = z·Φ(z) + φ(z)`. Returns
/// `(R, ∂R/∂s, ∂R/∂σ)`; the last two are `Φ(a) − Φ(b)` and `φ(a) − φ(b)`. Unlike a logistic,
/// this fits an axis-aligned sharp edge (one intermediate pixel per row) without bias.
/// `inv_sigma` is `1/σ` (one division per fit evaluation rather than two per sample).
#[inline]
fn ramp(s: f64, sigma: f64, inv_sigma: f64) -> (f64, f64, f64) {
    let a = (s + 0.5) * inv_sigma;
    let b = (s - 0.5) * inv_sigma;
    let (ca, pa) = norm_cdf_pdf(a);
    let (cb, pb) = norm_cdf_pdf(b);
    let g = |z: f64, c: f64, p: f64| z * c + p;
    (sigma * (g(a, ca, pa) - g(b, cb, pb)), ca - cb, pa - pb)
}

/// Standard normal CDF and PDF from one exponential: Abramowitz & Stegun 7.1.26 for erf
/// (absolute error below 1.5e-7) shares `exp(−z²/2)` with the density.
#[inline]
fn norm_cdf_pdf(z: f64) -> (f64, f64) {
    const P: f64 = 0.327_591_1;
    const A: [f64; 5] = [
        0.254_829_592,
        -0.284_496_736,
        1.421_413_741,
        -1.453_152_027,
        1.061_405_429,
    ];
    let x = z.abs() * std::f64::consts::FRAC_1_SQRT_2;
    let e = (-0.5 * z * z).exp();
    let t = 1.0 / (1.0 + P * x);
    let poly = t * (A[0] + t * (A[1] + t * (A[2] + t * (A[3] + t * A[4]))));
    let half_erfc = 0.5 * poly * e;
    let cdf = if z >= 0.0 { 1.0 - half_erfc } else { half_erfc };
    (cdf, 0.398_942_280_401_432_7 * e)
}

/// Levenberg-Marquardt on `I = B + C·R(n(φ)·p − ρ; σ)`; returns `(φ, ρ)`.
fn fit_edge_model(
    samples: &[(Point2<f64>, f64)],
    phi0: f64,
    r_in: f64,
    r_out: f64,
) -> Option<(f64, f64)> {
    let mut vals: Vec<f64> = samples.iter().map(|s| s.1).collect();
    let n = vals.len();
    let lo = *vals.select_nth_unstable_by(n / 10, f64::total_cmp).1;
    let hi = *vals.select_nth_unstable_by(n * 9 / 10, f64::total_cmp).1;
    if hi - lo < 10.0 {
        return None;
    }
    // x = [φ, ρ, B, C, σ]
    let mut x = Vector5::new(phi0, 0.0, lo, hi - lo, 0.5);
    // One pass gives the cost and the normal equations at x. J's third entry is 1, and JᵀJ
    // is summed on its upper triangle only: this loop is most of the refinement's time.
    let eval = |x: &Vector5<f64>| -> (f64, Matrix5<f64>, Vector5<f64>) {
        let (sin, cos) = x[0].sin_cos();
        let inv_sigma = 1.0 / x[4];
        let mut u = [0.0f64; 15];
        let mut jtr = Vector5::<f64>::zeros();
        let mut cost = 0.0;
        for (p, v) in samples {
            let (px, py) = (p.x, p.y);
            let sd = cos * px + sin * py - x[1];
            let (r, dr_ds, dr_dsigma) = ramp(sd, x[4], inv_sigma);
            let res = x[2] + x[3] * r - v;
            let g = x[3] * dr_ds;
            let j = [g * (cos * py - sin * px), -g, 1.0, r, x[3] * dr_dsigma];
            u[0] += j[0] * j[0];
            u[1] += j[0] * j[1];
            u[2] += j[0];
            u[3] += j[0] * j[3];
            u[4] += j[0] * j[4];
            u[5] += j[1] * j[1];
            u[6] += j[1];
            u[7] += j[1] * j[3];
            u[8] += j[1] * j[4];
            u[9] += 1.0;
            u[10] += j[3];
            u[11] += j[3] * j[4];
            u[12] += j[3] * j[3];
            u[13] += j[4] * j[4];
            u[14] += j[4];
            for k in 0..5 {
                jtr[k] += j[k] * res;
            }
            cost += res * res;
        }
        #[rustfmt::skip]
        let jtj = Matrix5::new(
            u[0], u[1], u[2], u[3], u[4],
            u[1], u[5], u[6], u[7], u[8],
            u[2], u[6], u[9], u[10], u[14],
            u[3], u[7], u[10], u[12], u[11],
            u[4], u[8], u[14], u[11], u[13],
        );
        (cost, jtj, jtr)
    };
    let (mut cost, mut jtj, mut jtr) = eval(&x);
    let mut lambda = 1e-3;
    for _ in 0..12 {
        let mut a = jtj;
        for i in 0..5 {
            a[(i, i)] = a[(i, i)] * (1.0 + lambda) + 1e-12;
        }
        let Some(step) = a.lu().solve(&jtr) else {
            break;
        };
        let mut xn = x - step;
        // σ → 0 is the bare pixel ramp; the lower bound only keeps the model smooth.
        xn[4] = xn[4].clamp(0.02, r_out.max(0.5));
        xn[3] = xn[3].clamp(1.0, 2.0 * (hi - lo) + 20.0);
        let (cn, jn, rn) = eval(&xn);
        if cn < cost {
            // Near the minimum each step squares the error: once a step moves the line by
            // under 0.005 px (and turns it by under 5e-5 rad, 0.001 px at 20 px from the
            // middle), what is left is far below that.
            let small = step[1].abs() < 5e-3 && step[0].abs() < 5e-5;
            x = xn;
            (cost, jtj, jtr) = (cn, jn, rn);
            lambda = (lambda * 0.3).max(1e-9);
            if small {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e6 {
                break;
            }
        }
    }
    valid(&x, r_in, r_out)
}

fn valid(x: &Vector5<f64>, r_in: f64, r_out: f64) -> Option<(f64, f64)> {
    // The edge must stay inside the band, with black inside and white outside.
    (x.iter().all(|v| v.is_finite()) && x[1] >= -r_in && x[1] <= r_out && x[3] > 5.0)
        .then_some((x[0], x[1]))
}

fn intersect(
    (p, u): (Point2<f64>, Vector2<f64>),
    (q, v): (Point2<f64>, Vector2<f64>),
) -> Option<Point2<f64>> {
    let den = u.x * v.y - u.y * v.x;
    if den.abs() < 1e-9 {
        return None;
    }
    let w = q - p;
    let t = (w.x * v.y - w.y * v.x) / den;
    Some(p + u * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A black square with exact area-coverage anti-aliasing on white.
    fn render_square(w: usize, corners: [Point2<f64>; 4], ss: usize) -> GrayImage {
        let inside = |x: f64, y: f64| {
            (0..4).all(|i| {
                let (a, b) = (corners[i], corners[(i + 1) % 4]);
                (b - a).x * (y - a.y) - (b - a).y * (x - a.x) >= 0.0
            })
        };
        let mut data = vec![0u8; w * w];
        for py in 0..w {
            for px in 0..w {
                let mut cover = 0usize;
                for sy in 0..ss {
                    for sx in 0..ss {
                        let x = px as f64 - 0.5 + (sx as f64 + 0.5) / ss as f64;
                        let y = py as f64 - 0.5 + (sy as f64 + 0.5) / ss as f64;
                        cover += inside(x, y) as usize;
                    }
                }
                let f = cover as f64 / (ss * ss) as f64;
                data[py * w + px] = (230.0 - f * 210.0).round() as u8;
            }
        }
        GrayImage::from_vec(w, w, data).unwrap()
    }

    #[test]
    fn corners_of_a_rotated_square_are_found_to_a_few_hundredths() {
        // A square with no interior cells: 1 "cell" per side makes the whole quad black.
        let c = Point2::new(40.3, 39.8);
        let ang: f64 = 0.3;
        let h = 18.0;
        let corners: [Point2<f64>; 4] = std::array::from_fn(|i| {
            let a = ang + std::f64::consts::FRAC_PI_2 * i as f64;
            let v = Vector2::new(-h, -h);
            let r = Vector2::new(v.x * a.cos() - v.y * a.sin(), v.x * a.sin() + v.y * a.cos());
            c + r
        });
        let img = render_square(80, corners, 16);
        let noisy: [Point2<f64>; 4] = std::array::from_fn(|i| corners[i] + Vector2::new(0.7, -0.6));
        let cfg = RefineConfig {
            max_profile_px: 3.0,
            ..RefineConfig::default()
        };
        let got = refine_corners(&img, &noisy, 1, &cfg).unwrap();
        for i in 0..4 {
            let err = (got[i] - corners[i]).norm();
            assert!(
                err < 0.05,
                "corner {i}: error {err:.3} px ({:?} vs {:?})",
                got[i],
                corners[i]
            );
        }
    }
}
