//! Sub-pixel X-corner position by fitting a blurred X-junction to the raw pixels.
//!
//! Near an inner chessboard corner the image is two straight edges crossing at the corner `c`,
//! blurred by the lens and the pixel. With `dᵢ = nᵢ·(p − c)` the signed distance from line `i`
//! (normal angle `θᵢ`) and `E` a blurred unit step, the model is
//!
//! ```text
//! I(p) = A(p) + B(p)·E(κd₁)·E(κd₂),   A, B linear in p (uneven light), κ = 1/σ
//! ```
//!
//! with 11 unknowns (c, θ₁, θ₂, κ and the six coefficients of A and B), fitted by Gauss-Newton
//! over the pixels of a disc. Where the model is not exact (slanted edges, motion blur, the
//! pixel's box, the blur's profile, one blur for both edges) the mismatch is point-symmetric
//! about the corner, as the pattern is, so on a disc centred on the corner it does not move
//! the corner; the disc is therefore re-centred on the fit at every step. Least squares on the
//! raw pixels weighs every pixel's evidence once, where the gradient method (`subpix.rs`)
//! needs pre-smoothing against aliasing, which also spreads the noise.
//!
//! Cost, the reason for the choices below: `E` is the step blurred by the biweight kernel
//! `(1 − (t/T)²)²` of unit variance (`T = √7`; it matches a Gaussian to within 1% of the
//! contrast), a polynomial that is exactly flat beyond `±T`, so every pixel is the same
//! arithmetic, done eight pixels at a time in f32; the normal equations are sums of products
//! of the stored Jacobian columns. The start (corner and edge angles) comes from one pass over
//! the window's gradients (Förstner's closed form on the pixel grid and the gradient
//! orientation moments), so two or three Gauss-Newton steps reach the stopping step.

use nalgebra::{Point2, SMatrix, SVector, Vector2};
use tagtrail_image::GrayImage;

use crate::bend::Bend;

/// Unknowns: cx, cy, θ₁, θ₂, κ, A₀, Aₓ, A_y, B₀, Bₓ, B_y.
const NP: usize = 11;
type Mat = SMatrix<f64, NP, NP>;
type Vect = SVector<f64, NP>;

/// Half support of the unit-variance biweight kernel, `√7`.
const T: f32 = 2.645_751_3;

/// The blurred step `E(t)` (from −1 to 1) and its derivative.
#[inline(always)]
fn step(t: f32) -> (f32, f32) {
    let x = (t * (1.0 / T)).clamp(-1.0, 1.0);
    let x2 = x * x;
    let q = 1.0 - x2;
    (
        x * (15.0 - 10.0 * x2 + 3.0 * x2 * x2) * 0.125,
        (15.0 / (8.0 * T)) * q * q,
    )
}

/// Pixels per lane-wise block (two SSE registers of f32).
const LANES: usize = 8;

/// Smallest disc radius fitted, pixels: on the 60° tilt render (`tests/chessboard_render.rs`)
/// discs of 8 px fitted worse than the gradient method.
pub const MIN_RADIUS: f64 = 10.0;

/// The fit, with its buffers (reused from corner to corner).
#[derive(Default)]
pub struct XFit {
    /// Pixel offsets from the start and values, padded to a multiple of LANES with pixels
    /// outside every disc.
    u: Vec<f32>,
    v: Vec<f32>,
    i: Vec<f32>,
    /// `√W·[J | r]` by column, `cols[k·n + pixel]`.
    cols: Vec<f32>,
}

impl XFit {
    /// The fitted corner near `start` on a disc of radius `radius`, or `None` when the window
    /// holds no X-junction the model fits (flat, one edge, blur outside the validated range,
    /// or a fit that does not settle); the caller then uses another method. With `bend` (the
    /// lens's, from a camera estimate) the edges are fitted as the arcs the lens makes of
    /// straight lines (`bend.rs`).
    pub fn fit(
        &mut self,
        img: &GrayImage,
        start: Point2<f64>,
        radius: f64,
        max_iterations: usize,
        bend: Option<&Bend>,
    ) -> Option<Point2<f64>> {
        let r = radius;
        if !(r >= MIN_RADIUS && start.x.is_finite() && start.y.is_finite()) {
            return None;
        }
        let (w, h) = (img.width() as i64, img.height() as i64);
        let bytes = img.as_bytes();
        let at = |x: i64, y: i64| bytes[(y * w + x) as usize] as f64;
        // Pixels within `reach` of `c`, or None at the image border.
        let span = |c: Point2<f64>, reach: f64| {
            let (x0, x1) = ((c.x - reach).floor() as i64, (c.x + reach).ceil() as i64);
            let (y0, y1) = ((c.y - reach).floor() as i64, (c.y + reach).ceil() as i64);
            (x0 >= 1 && y0 >= 1 && x1 < w - 1 && y1 < h - 1).then_some((x0, x1, y0, y1))
        };
        // The start: Förstner's closed form (Σ g gᵀ q = Σ g gᵀ p) on the disc's pixel
        // gradients, exact for straight edges wherever the disc is, and the orientation
        // moments of the gradient (|g|²·e^{2iψ}, |g|²·e^{4iψ}) for the angles.
        let (x0, x1, y0, y1) = span(start, r)?;
        let (mut m2, mut m4, mut m0) = ([0.0f64; 2], [0.0f64; 2], 0.0);
        let (mut a, mut b, mut c, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let r2 = r * r;
        for y in y0..=y1 {
            let v = y as f64 - start.y;
            for x in x0..=x1 {
                let u = x as f64 - start.x;
                if u * u + v * v > r2 {
                    continue;
                }
                let gx = at(x + 1, y) - at(x - 1, y);
                let gy = at(x, y + 1) - at(x, y - 1);
                let (gxx, gxy, gyy) = (gx * gx, gx * gy, gy * gy);
                let g2 = gxx + gyy;
                if g2 > 0.0 {
                    a += gxx;
                    b += gxy;
                    c += gyy;
                    b1 += gxx * u + gxy * v;
                    b2 += gxy * u + gyy * v;
                    let (c2, s2) = (gxx - gyy, 2.0 * gxy);
                    m0 += g2;
                    m2[0] += c2;
                    m2[1] += s2;
                    m4[0] += (c2 * c2 - s2 * s2) / g2;
                    m4[1] += 2.0 * c2 * s2 / g2;
                }
            }
        }
        let det = a * c - b * b;
        if !(m0 > 0.0 && det > 1e-9 * (a + c) * (a + c)) {
            return None;
        }
        let centre =
            start + nalgebra::Vector2::new((c * b1 - b * b2) / det, (a * b2 - b * b1) / det);
        if (centre - start).norm() > MAX_START_SHIFT {
            return None;
        }
        // The fit's pixels, around the Förstner corner: all the disc can cover in MAX_SHIFT.
        let (x0, x1, y0, y1) = span(centre, r + 0.5 + MAX_SHIFT)?;
        self.u.clear();
        self.v.clear();
        self.i.clear();
        let reach2 = (r + 0.5 + MAX_SHIFT).powi(2);
        for y in y0..=y1 {
            let v = y as f64 - centre.y;
            for x in x0..=x1 {
                let u = x as f64 - centre.x;
                if u * u + v * v <= reach2 {
                    let w = match bend {
                        Some(b) => b.straighten(Vector2::new(u, v)),
                        None => Vector2::new(u, v),
                    };
                    self.u.push(w.x as f32);
                    self.v.push(w.y as f32);
                    self.i.push(at(x, y) as f32);
                }
            }
        }
        while !self.u.len().is_multiple_of(LANES) {
            self.u.push(FAR);
            self.v.push(FAR);
            self.i.push(0.0);
        }
        let mut p = Vect::zeros();
        let (theta1, theta2) = edge_normals(m2, m4, m0);
        p[2] = theta1;
        p[3] = theta2;
        p[4] = 1.0;
        self.start_levels(&mut p, r)?;
        let converged = self.gauss_newton(&mut p, r, max_iterations)?;
        let ok = converged
            && (1.0 / SIGMA_MAX..=1.0 / SIGMA_MIN).contains(&p[4])
            && (p[2] - p[3]).sin().abs() > 0.3
            && p[8].abs() > 2.0;
        let w = Vector2::new(p[0], p[1]);
        ok.then(|| centre + bend.map_or(w, |b| b.unstraighten(w)))
    }

    /// Starts A and B as constants, the least-squares `A₀ + B₀·E₁E₂` for the geometry of `p`
    /// on the disc at its corner: the first Gauss-Newton step needs B for the edges'
    /// Jacobian, and sets the linear terms itself.
    fn start_levels(&self, p: &mut Vect, r: f64) -> Option<()> {
        let g = Geometry::new(p, r);
        let (mut sw, mut ss, mut sss, mut si, mut ssi) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for ((&u, &v), &val) in self.u.iter().zip(&self.v).zip(&self.i) {
            let (du, dv) = (u - g.cx, v - g.cy);
            let wt = (g.rim - (du * du + dv * dv).sqrt()).clamp(0.0, 1.0) as f64;
            let s = (step(g.k * (g.n1.0 * du + g.n1.1 * dv)).0
                * step(g.k * (g.n2.0 * du + g.n2.1 * dv)).0) as f64;
            let val = val as f64;
            sw += wt;
            ss += wt * s;
            sss += wt * s * s;
            si += wt * val;
            ssi += wt * s * val;
        }
        let det = sw * sss - ss * ss;
        if det.is_nan() || det <= 1e-9 * sw * sw {
            return None;
        }
        p.fixed_rows_mut::<6>(5).fill(0.0);
        p[5] = (sss * si - ss * ssi) / det;
        p[8] = (sw * ssi - ss * si) / det;
        Some(())
    }

    /// Gauss-Newton (slightly damped) on the disc of radius `r` centred on the current corner
    /// (see the module note); `Some(converged)`, or `None` when it fails or runs off.
    fn gauss_newton(&mut self, p: &mut Vect, r: f64, iterations: usize) -> Option<bool> {
        for _ in 0..iterations {
            let (jtj, jtr) = self.normal_equations(p, r);
            let mut a = jtj;
            for k in 0..NP {
                a[(k, k)] += DAMPING * jtj[(k, k)].max(1e-12);
            }
            let step = a.cholesky()?.solve(&jtr);
            *p += step;
            p[4] = p[4].clamp(K_MIN, K_MAX);
            if !p.iter().all(|v| v.is_finite()) || p[0].hypot(p[1]) > MAX_SHIFT {
                return None;
            }
            if step[0].hypot(step[1]) < TOLERANCE {
                return Some(true);
            }
        }
        Some(false)
    }

    /// Gauss-Newton normal equations `JᵀWJ`, `JᵀWr` at `p`, on the disc centred on `p`'s
    /// corner: the rows of `√W·[J | r]`, eight pixels at a time, stored by column, then the
    /// column products (sums that vectorise, where a per-pixel outer product would keep 66
    /// sums in memory). f32 suffices: the fixed point, `Jᵀr = 0`, moves by ~1e-6 px under its
    /// rounding.
    fn normal_equations(&mut self, p: &Vect, r: f64) -> (Mat, Vect) {
        let g = Geometry::new(p, r);
        let n = self.u.len();
        self.cols.resize((NP + 1) * n, 0.0);
        let (a0, ax, ay) = (p[5] as f32, p[6] as f32, p[7] as f32);
        let (b0, bx, by) = (p[8] as f32, p[9] as f32, p[10] as f32);
        for o in (0..n).step_by(LANES) {
            let u: &[f32; LANES] = self.u[o..o + LANES].try_into().unwrap();
            let v: &[f32; LANES] = self.v[o..o + LANES].try_into().unwrap();
            let val: &[f32; LANES] = self.i[o..o + LANES].try_into().unwrap();
            let mut out = [[0.0f32; LANES]; NP + 1];
            for l in 0..LANES {
                let (du, dv) = (u[l] - g.cx, v[l] - g.cy);
                let sw = (g.rim - (du * du + dv * dv).sqrt()).clamp(0.0, 1.0).sqrt();
                let (d1, d2) = (g.n1.0 * du + g.n1.1 * dv, g.n2.0 * du + g.n2.1 * dv);
                let (e1, de1) = step(g.k * d1);
                let (e2, de2) = step(g.k * d2);
                let s = e1 * e2;
                let bb = sw * (b0 + bx * u[l] + by * v[l]);
                let g1 = bb * de1 * e2;
                let g2 = bb * e1 * de2;
                let (ws, wu, wv) = (sw * s, sw * u[l], sw * v[l]);
                out[0][l] = -g.k * (g1 * g.n1.0 + g2 * g.n2.0);
                out[1][l] = -g.k * (g1 * g.n1.1 + g2 * g.n2.1);
                out[2][l] = g1 * g.k * (g.n1.0 * dv - g.n1.1 * du);
                out[3][l] = g2 * g.k * (g.n2.0 * dv - g.n2.1 * du);
                out[4][l] = g1 * d1 + g2 * d2;
                out[5][l] = sw;
                out[6][l] = wu;
                out[7][l] = wv;
                out[8][l] = ws;
                out[9][l] = ws * u[l];
                out[10][l] = ws * v[l];
                out[NP][l] = sw * val[l] - (a0 * sw + ax * wu + ay * wv) - bb * s;
            }
            for (k, col) in out.iter().enumerate() {
                self.cols[k * n + o..k * n + o + LANES].copy_from_slice(col);
            }
        }
        let col = |k: usize| &self.cols[k * n..(k + 1) * n];
        let mut jtj = Mat::zeros();
        let mut jtr = Vect::zeros();
        for a in 0..NP {
            for b in a..NP {
                let d = dot(col(a), col(b));
                jtj[(a, b)] = d;
                jtj[(b, a)] = d;
            }
            jtr[a] = dot(col(a), col(NP));
        }
        (jtj, jtr)
    }
}

/// Offset of the padding pixels: outside every disc, so of weight 0.
const FAR: f32 = 1e3;

/// `Σ aᵢbᵢ` over slices whose length is a multiple of [`LANES`], in LANES partial sums so
/// that it vectorises.
#[inline(always)]
fn dot(a: &[f32], b: &[f32]) -> f64 {
    let mut acc = [0.0f32; LANES];
    for (x, y) in a.chunks_exact(LANES).zip(b.chunks_exact(LANES)) {
        for l in 0..LANES {
            acc[l] += x[l] * y[l];
        }
    }
    acc.iter().map(|&v| v as f64).sum()
}

/// The corner step that ends the fit, pixels. On the 20-view renders (seeds 7 and 9) stopping
/// at 0.02 instead of 0.01 or 0.003 px changes the mean corner error by under 0.0001 px and
/// saves a sixth of the steps.
const TOLERANCE: f64 = 0.02;

/// Range of the edge sharpness κ = 1/σ: blur from 0.2 to 5 px.
const K_MIN: f64 = 0.2;
const K_MAX: f64 = 5.0;

/// Where the fit is used (elsewhere the caller keeps the gradient method): a fitted blur of
/// 0.5-1.5 px (sharper, the pixel's square makes the edge profile a ramp; blurrier, the
/// blurred crossing fills much of the window).
const SIGMA_MIN: f64 = 0.5;
/// Largest fitted blur, pixels (see above).
const SIGMA_MAX: f64 = 1.5;

/// Marquardt damping of the Gauss-Newton steps (relative to the diagonal).
const DAMPING: f64 = 1e-3;
/// Farthest the fit may move the corner from the Förstner corner, pixels (from a start within
/// 0.1-0.3 px it moves by less; farther, it has run off).
const MAX_SHIFT: f64 = 1.0;
/// Farthest the Förstner corner may be from the start, pixels: the detector's starts come
/// from quarter resolution on large images, up to ~2 px off.
const MAX_START_SHIFT: f64 = 3.0;

/// The two edge normals from the gradient orientation moments: for two directions ψ₁, ψ₂ of
/// equal weight, `zᵢ = e^{2iψᵢ}` are the roots of `z² − s z + q` with `s = 2 m₂/m₀` and
/// `q = (s² − 2 m₄/m₀)/2` (exact for an ideal X, close enough to start from otherwise).
fn edge_normals(m2: [f64; 2], m4: [f64; 2], m0: f64) -> (f64, f64) {
    let s = (2.0 * m2[0] / m0, 2.0 * m2[1] / m0);
    let s2 = (s.0 * s.0 - s.1 * s.1, 2.0 * s.0 * s.1);
    let q = (
        (s2.0 - 2.0 * m4[0] / m0) / 2.0,
        (s2.1 - 2.0 * m4[1] / m0) / 2.0,
    );
    // Discriminant s² − 4q and its complex square root.
    let d = (s2.0 - 4.0 * q.0, s2.1 - 4.0 * q.1);
    let (dm, da) = ((d.0 * d.0 + d.1 * d.1).sqrt().sqrt(), 0.5 * d.1.atan2(d.0));
    let sq = (dm * da.cos(), dm * da.sin());
    let z1 = ((s.0 + sq.0) / 2.0, (s.1 + sq.1) / 2.0);
    let z2 = ((s.0 - sq.0) / 2.0, (s.1 - sq.1) / 2.0);
    (0.5 * z1.1.atan2(z1.0), 0.5 * z2.1.atan2(z2.0))
}

/// The geometry of `p` in the form the per-pixel evaluation wants (f32).
struct Geometry {
    cx: f32,
    cy: f32,
    n1: (f32, f32),
    n2: (f32, f32),
    k: f32,
    /// Disc radius + 0.5: the weight `clamp(rim − ρ, 0, 1)` is 1 inside, a one-pixel ramp at
    /// the rim (so the fit is continuous in the disc position), 0 outside.
    rim: f32,
}

impl Geometry {
    fn new(p: &Vect, r: f64) -> Self {
        Geometry {
            cx: p[0] as f32,
            cy: p[1] as f32,
            n1: (p[2].cos() as f32, p[2].sin() as f32),
            n2: (p[3].cos() as f32, p[3].sin() as f32),
            k: p[4] as f32,
            rim: (r + 0.5) as f32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::subpix::{SubpixConfig, refine_corners};

    /// A blurred X-junction at `truth`: edges at normal angles 0.3 and 1.75 rad (not
    /// orthogonal, as under perspective), 8x8 supersampled, blurred by σ 0.7 px, a light
    /// gradient across the window (contrast 150 → 90 DN) and ±1 DN of pseudo-random noise.
    fn render(truth: Point2<f64>) -> GrayImage {
        let n = 64usize;
        let (n1, n2) = ((0.3f64.cos(), 0.3f64.sin()), (1.75f64.cos(), 1.75f64.sin()));
        let mut sharp = vec![0.0f64; n * n];
        for y in 0..n {
            for x in 0..n {
                let mut acc = 0.0;
                for sy in 0..8 {
                    for sx in 0..8 {
                        let px = x as f64 - 0.5 + (sx as f64 + 0.5) / 8.0 - truth.x;
                        let py = y as f64 - 0.5 + (sy as f64 + 0.5) / 8.0 - truth.y;
                        let d1 = n1.0 * px + n1.1 * py;
                        let d2 = n2.0 * px + n2.1 * py;
                        acc += if (d1 > 0.0) == (d2 > 0.0) { 1.0 } else { -1.0 };
                    }
                }
                sharp[y * n + x] = acc / 64.0;
            }
        }
        let k: Vec<f64> = (-3i32..=3)
            .map(|i| (-(i * i) as f64 / (2.0 * 0.49)).exp())
            .collect();
        let ks: f64 = k.iter().sum();
        let blur = |src: &[f64], dx: usize, dy: usize| {
            let mut out = vec![0.0; n * n];
            for y in 3..n - 3 {
                for x in 3..n - 3 {
                    out[y * n + x] = (0..7)
                        .map(|t| k[t] * src[(y + t * dy - 3 * dy) * n + x + t * dx - 3 * dx])
                        .sum::<f64>()
                        / ks;
                }
            }
            out
        };
        let smooth = blur(&blur(&sharp, 1, 0), 0, 1);
        let mut state = 12345u64;
        let data = (0..n * n)
            .map(|i| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let noise = ((state >> 33) as f64 / (1u64 << 31) as f64) * 2.0 - 1.0;
                let (x, y) = ((i % n) as f64, (i / n) as f64);
                let light = 1.0 - 0.4 * (x + y) / (2.0 * n as f64);
                (light * (130.0 + 75.0 * smooth[i]) + noise).round() as u8
            })
            .collect();
        GrayImage::from_vec(n, n, data).unwrap()
    }

    #[test]
    fn fit_beats_the_gradient_method_on_a_blurred_x_junction() {
        for truth in [Point2::new(31.37, 30.81), Point2::new(32.05, 31.62)] {
            let img = render(truth);
            let start = Point2::new(truth.x.round() + 0.8, truth.y.round() - 0.6);
            let fitted = XFit::default()
                .fit(&img, start, 11.5, 8, None)
                .expect("fit accepted");
            let mut grad = [start];
            refine_corners(
                &img,
                &mut grad,
                &SubpixConfig {
                    half_window: 11,
                    presmooth_sigma: 1.5,
                    ..Default::default()
                },
            );
            let (e_fit, e_grad) = ((fitted - truth).norm(), (grad[0] - truth).norm());
            println!("truth {truth:?}: fit {e_fit:.4} px, gradient {e_grad:.4} px");
            assert!(e_fit < 0.01, "fit error {e_fit}");
            assert!(e_grad > 0.01, "gradient error {e_grad}");
        }
    }

    #[test]
    fn flat_or_one_edge_is_refused() {
        let flat = GrayImage::filled(64, 64, 128);
        assert!(
            XFit::default()
                .fit(&flat, Point2::new(32.0, 32.0), 11.5, 8, None)
                .is_none()
        );
        let edge = GrayImage::from_vec(
            64,
            64,
            (0..64 * 64)
                .map(|i| if i % 64 < 32 { 40 } else { 200 })
                .collect(),
        )
        .unwrap();
        assert!(
            XFit::default()
                .fit(&edge, Point2::new(32.0, 32.0), 11.5, 8, None)
                .is_none()
        );
        // Too small a disc for the validated range.
        let img = render(Point2::new(31.37, 30.81));
        assert!(
            XFit::default()
                .fit(&img, Point2::new(31.0, 31.0), 8.5, 8, None)
                .is_none()
        );
    }
}
