//! A small marker's four edges fitted together, corners included.
//!
//! The per-side fits of [`crate::refine`] leave out each side's ends, because there the band
//! also sees the neighbouring side. On a small marker that leaves little: an acute corner of a
//! sheared 16 px marker, or the 7 px short side of one seen edge-on, is measured from a handful
//! of pixels, and its corner comes out 0.3–0.6 px off. Here the whole outline is one model: the
//! black fraction of a pixel is the product of the four blurred half-planes,
//! `k = Π (1 − R(n_i·p − ρ_i; σ_i))`, and `I = B + C·(1 − k)`. Away from the corners this is
//! the per-side model; at a right-angled corner it is exact for a Gaussian blur (the two
//! half-planes are independent along their normals), and for other angles it stays within the
//! blur of the tip, where the per-side fits had no model at all.

use nalgebra::{Point2, SMatrix, SVector, Vector2};
use tagtrail_image::GrayImage;

use crate::config::RefineConfig;
use crate::edge_model::ramp;
use crate::refine::{intersect, side_band};

/// Unknowns: `(φ_i, ρ_i, σ_i)` for the four sides, then the levels `B`, `C`.
const N: usize = 14;
type Normal = SMatrix<f64, N, N>;
type Params = SVector<f64, N>;

/// Markers whose shortest side is at least this (px), or whose longest side is, have enough
/// pixels along their sides for the per-side fits; the joint fit is for the small ones (and
/// its pixel loop stays a few thousand pixels). 60 and 120 px bought clean 1080p RMSE 0.026 px
/// instead of 0.028 for 7% of detection's instructions.
const MAX_SIDE_PX: f64 = 40.0;
const MAX_LONG_PX: f64 = 80.0;

/// Largest blur (in cells across the side) the outline model is trusted with.
const SIGMA_CELLS: f64 = 0.33;

/// The corners of `q` (clockwise on screen, already refined by the per-side fits) re-measured
/// by fitting the whole outline. `None` when the fit fails or moves a corner implausibly.
pub(crate) fn fit_outline(
    img: &GrayImage,
    q: &[Point2<f64>; 4],
    cells: usize,
    cfg: &RefineConfig,
) -> Option<[Point2<f64>; 4]> {
    let lens: [f64; 4] = std::array::from_fn(|i| (q[(i + 1) % 4] - q[i]).norm());
    let shortest = lens.iter().copied().fold(f64::MAX, f64::min);
    let longest = lens.iter().copied().fold(0.0, f64::max);
    if shortest >= MAX_SIDE_PX || longest >= MAX_LONG_PX {
        return None;
    }
    let c = crate::quad::centroid(q);
    let mut x = Params::zeros();
    let mut r_in = [0.0; 4];
    let mut cell_across = [0.0; 4];
    let mut r_out = [0.0; 4];
    let mut r_out_max: f64 = 0.0;
    for i in 0..4 {
        let d = (q[(i + 1) % 4] - q[i]).try_normalize(1e-9)?;
        let n_out = Vector2::new(d.y, -d.x);
        x[3 * i] = n_out.y.atan2(n_out.x);
        x[3 * i + 1] = n_out.dot(&(q[i] - c));
        x[3 * i + 2] = 0.6;
        // The per-side fits' bands, one per side.
        let band = side_band(q, i, d, lens[i], cells, cfg);
        cell_across[i] = band.cell;
        r_in[i] = band.r_in;
        r_out[i] = band.r_out;
        r_out_max = r_out_max.max(band.r_out);
    }
    let samples = outline_pixels(img, q, &x, c, &r_in, &r_out);
    if samples.len() < 40 {
        return None;
    }
    let (lo, hi) = crate::lm::levels(&samples)?;
    x[12] = lo;
    x[13] = hi - lo;
    let x0 = x;
    let x = crate::lm::minimise(
        x,
        |x| evaluate(&samples, x),
        |xn| {
            for i in 0..4 {
                xn[3 * i + 2] = xn[3 * i + 2].clamp(0.02, r_out_max.max(0.5));
            }
            xn[13] = xn[13].clamp(1.0, 2.0 * (hi - lo) + 20.0);
        },
        |step| (0..4).all(|i| step[3 * i + 1].abs() < 5e-3 && step[3 * i].abs() < 5e-5),
        15,
    );
    if !x.iter().all(|v| v.is_finite()) || x[13] <= 5.0 {
        return None;
    }
    // Each line must stay within its band of the per-side result. A blur of more than
    // a third of a cell mixes the inner cells into the border ring, which the model has not.
    for i in 0..4 {
        if x[3 * i + 2] > SIGMA_CELLS * cell_across[i] {
            return None;
        }
        if (x[3 * i + 1] - x0[3 * i + 1]).abs() > r_in[i] {
            return None;
        }
    }
    let line = |i: usize| {
        let n = Vector2::new(x[3 * i].cos(), x[3 * i].sin());
        (c + n * x[3 * i + 1], Vector2::new(-n.y, n.x))
    };
    let mut out = *q;
    for (i, corner) in out.iter_mut().enumerate() {
        *corner = intersect(line((i + 3) % 4), line(i))?;
    }
    // The outline only corrects what the per-side fits could not see: about a pixel.
    let limit = 1.0f64.max(0.5 * r_in.iter().copied().fold(0.0, f64::max));
    (0..4)
        .all(|i| (out[i] - q[i]).norm() <= limit)
        .then_some(out)
}

/// Pixels `(p − c, value)` within `r_out` outside the outline and within `r_in` of a side inside
/// it (the black border ring; the inner cells stay out).
fn outline_pixels(
    img: &GrayImage,
    q: &[Point2<f64>; 4],
    x: &Params,
    c: Point2<f64>,
    r_in: &[f64; 4],
    r_out: &[f64; 4],
) -> Vec<(Vector2<f64>, f64)> {
    let normals: [Vector2<f64>; 4] =
        std::array::from_fn(|i| Vector2::new(x[3 * i].cos(), x[3 * i].sin()));
    // The mitred outline reaches r_out / sin(θ/2) past a corner of angle θ; the box of the
    // corners grown by a few r_out covers corners down to ~20°.
    let grow = 3.0 * r_out.iter().copied().fold(0.0, f64::max) + 1.0;
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in q {
        x0 = x0.min(p.x - grow);
        y0 = y0.min(p.y - grow);
        x1 = x1.max(p.x + grow);
        y1 = y1.max(p.y + grow);
    }
    let (w, h) = (img.width() as f64, img.height() as f64);
    let (x0, y0) = (x0.max(0.0).ceil() as usize, y0.max(0.0).ceil() as usize);
    let (x1, y1) = (x1.min(w - 1.0).floor(), y1.min(h - 1.0).floor());
    if x1 < 0.0 || y1 < 0.0 {
        return Vec::new();
    }
    let (x1, y1) = (x1 as usize, y1 as usize);
    let mut out = Vec::new();
    for py in y0..=y1 {
        for px in x0..=x1 {
            let rel = Point2::new(px as f64, py as f64) - c;
            let mut inside_ring = false;
            let mut beyond = false;
            for i in 0..4 {
                let sd = normals[i].dot(&rel) - x[3 * i + 1];
                beyond |= sd > r_out[i];
                inside_ring |= sd >= -r_in[i];
            }
            if inside_ring && !beyond {
                out.push((rel, img.get(px, py) as f64));
            }
        }
    }
    out
}

/// Beyond this many blurs (past the pixel's half-width) a side's ramp is 0 or 1 to 1e-9.
const RAMP_REACH: f64 = 6.0;

/// Cost, JᵀJ and Jᵀr of the outline model at `x`. A pixel depends only on the sides whose ramp
/// it lies on (one along a side, two at a corner), so only those enter its Jacobian: a pixel
/// fully outside one side is plain white, one deep inside all four plain black.
fn evaluate(samples: &[(Vector2<f64>, f64)], x: &Params) -> (f64, Normal, Params) {
    let (b, cc) = (x[12], x[13]);
    let trig: [(f64, f64); 4] = std::array::from_fn(|i| x[3 * i].sin_cos());
    let inv: [f64; 4] = std::array::from_fn(|i| 1.0 / x[3 * i + 2]);
    let mut jtj = Normal::zeros();
    let mut jtr = Params::zeros();
    let mut cost = 0.0;
    // Upper triangles (15 entries) and Jᵀr of the pixels that see one side only, by side.
    let mut single = [[0.0f64; 15]; 4];
    let mut single_r = [[0.0f64; 5]; 4];
    'pixels: for (p, v) in samples {
        // Active sides: (side, 1 − R, ∂R/∂s, ∂R/∂σ, ∂s/∂φ).
        let mut act = [(0usize, 0.0, 0.0, 0.0, 0.0); 4];
        let mut na = 0;
        for i in 0..4 {
            let (sin, cos) = trig[i];
            let sd = cos * p.x + sin * p.y - x[3 * i + 1];
            if (sd + 0.5) * inv[i] < -RAMP_REACH {
                continue;
            }
            if (sd - 0.5) * inv[i] > RAMP_REACH {
                // White: only the levels see this pixel.
                let res = b + cc - v;
                jtj[(12, 12)] += 1.0;
                jtj[(12, 13)] += 1.0;
                jtj[(13, 13)] += 1.0;
                jtr[12] += res;
                jtr[13] += res;
                cost += res * res;
                continue 'pixels;
            }
            let (r, dr_ds, dr_dsigma) = ramp(sd, x[3 * i + 2], inv[i]);
            act[na] = (i, 1.0 - r, dr_ds, dr_dsigma, cos * p.y - sin * p.x);
            na += 1;
        }
        let k: f64 = act[..na].iter().map(|a| a.1).product();
        let res = b + cc * (1.0 - k) - v;
        if na == 1 {
            // Most pixels see one side: its (φ, ρ, σ) and B, C, summed in that side's own
            // dense block (no indexed updates of the 14×14 matrix).
            let (i, _, dr, ds, dphi) = act[0];
            let g = cc * dr;
            let val = [g * dphi, -g, cc * ds, 1.0, 1.0 - k];
            let mut t = 0;
            for a in 0..5 {
                for c in a..5 {
                    single[i][t] += val[a] * val[c];
                    t += 1;
                }
                single_r[i][a] += val[a] * res;
            }
            cost += res * res;
            continue;
        }
        // Sparse Jacobian, indices ascending: the active sides' (φ, ρ, σ), then B, C.
        let mut idx = [0usize; 14];
        let mut val = [0.0; 14];
        let mut m = 0;
        for (a, &(i, _, dr, ds, dphi)) in act[..na].iter().enumerate() {
            // The other active sides' black fractions (the inactive ones are 1).
            let others: f64 = act[..na]
                .iter()
                .enumerate()
                .filter(|&(b, _)| b != a)
                .map(|(_, o)| o.1)
                .product();
            let g = cc * dr * others;
            idx[m..m + 3].copy_from_slice(&[3 * i, 3 * i + 1, 3 * i + 2]);
            val[m..m + 3].copy_from_slice(&[g * dphi, -g, cc * ds * others]);
            m += 3;
        }
        idx[m] = 12;
        val[m] = 1.0;
        idx[m + 1] = 13;
        val[m + 1] = 1.0 - k;
        m += 2;
        for a in 0..m {
            for c in a..m {
                jtj[(idx[a], idx[c])] += val[a] * val[c];
            }
            jtr[idx[a]] += val[a] * res;
        }
        cost += res * res;
    }
    for i in 0..4 {
        let ix = [3 * i, 3 * i + 1, 3 * i + 2, 12, 13];
        let mut t = 0;
        for a in 0..5 {
            for c in a..5 {
                jtj[(ix[a], ix[c])] += single[i][t];
                t += 1;
            }
            jtr[ix[a]] += single_r[i][a];
        }
    }
    for a in 0..N {
        for c in 0..a {
            jtj[(a, c)] = jtj[(c, a)];
        }
    }
    (cost, jtj, jtr)
}
