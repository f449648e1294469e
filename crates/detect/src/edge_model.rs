//! The straight-edge model `I = B + C·R(n(φ)·p − ρ; σ)` and its Levenberg-Marquardt fit.
//!
//! Evaluating the model and its normal equations over a band's pixels is most of the corner
//! refinement's time, so the samples are stored by column and evaluated [`LANES`] at a time
//! in f32 with no branch (every pixel the same arithmetic), into per-lane partial sums that
//! are added in f64. Where the CPU has AVX2 the lanes are one register (explicit intrinsics:
//! the compiler did not vectorise the lane loop); elsewhere a scalar loop does the same IEEE
//! operations in the same order (no fused multiply-add), so the results do not depend on the
//! CPU (tested). f32 suffices: coordinates are relative to the band's midpoint (a rounding of
//! 1e-5 px at 150 px), and the fixed point `Jᵀr = 0` moves by far less than the 0.005 px step
//! the fit stops at.

use nalgebra::{Matrix5, Point2, Vector5};

/// Samples per lane-wise block (one AVX2 register of f32).
const LANES: usize = 8;

/// A band's pixels by column: coordinates relative to the band's midpoint, values, and
/// weights (1; 0 for the padding that fills the last block).
#[derive(Default)]
pub(crate) struct EdgeSamples {
    x: Vec<f32>,
    y: Vec<f32>,
    v: Vec<f32>,
    w: Vec<f32>,
    /// Real samples (the rest is padding).
    n: usize,
}

impl EdgeSamples {
    pub(crate) fn clear(&mut self) {
        self.x.clear();
        self.y.clear();
        self.v.clear();
        self.w.clear();
        self.n = 0;
    }

    /// Room for `n` more samples (and the lane padding) without reallocating: a band's
    /// pixels pushed one by one into empty vectors cost a dozen reallocations per fit.
    pub(crate) fn reserve(&mut self, n: usize) {
        let n = n + LANES;
        self.x.reserve(n);
        self.y.reserve(n);
        self.v.reserve(n);
        self.w.reserve(n);
    }

    /// A pixel at integer coordinates (exact in f32 below 2²⁴) and its value. Inlined: it
    /// is called for every band pixel of every edge fit.
    #[inline]
    pub(crate) fn push(&mut self, p: Point2<f64>, v: f64) {
        self.x.push(p.x as f32);
        self.y.push(p.y as f32);
        self.v.push(v as f32);
        self.w.push(1.0);
        self.n += 1;
    }

    pub(crate) fn len(&self) -> usize {
        self.n
    }

    /// Shifts every coordinate by `-o` (fits work relative to the band's midpoint).
    pub(crate) fn recentre(&mut self, o: Point2<f64>) {
        self.x
            .iter_mut()
            .for_each(|x| *x = (*x as f64 - o.x) as f32);
        self.y
            .iter_mut()
            .for_each(|y| *y = (*y as f64 - o.y) as f32);
    }

    fn pad(&mut self) {
        self.x.truncate(self.n);
        self.y.truncate(self.n);
        self.v.truncate(self.n);
        self.w.truncate(self.n);
        while !self.x.len().is_multiple_of(LANES) {
            self.x.push(0.0);
            self.y.push(0.0);
            self.v.push(0.0);
            self.w.push(0.0);
        }
    }
}

/// An edge's fitted dark level `B`, contrast `C` and blur `σ`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Levels {
    pub(crate) dark: f64,
    pub(crate) contrast: f64,
    pub(crate) sigma: f64,
}

/// Levenberg-Marquardt on `I = B + C·R(n(φ)·p − ρ; σ)`; returns `(φ, ρ)` and the levels.
/// Without `start` the levels start from the samples' 10th and 90th percentiles and σ from
/// 0.5 px; an earlier fit of the same side starts them closer (on the clean 1080p renders the
/// later fits of a side then take about two evaluations fewer).
pub(crate) fn fit_edge_model(
    samples: &mut EdgeSamples,
    phi0: f64,
    r_in: f64,
    r_out: f64,
    start: Option<Levels>,
) -> Option<(f64, f64, Levels)> {
    let (lo, hi) =
        crate::lm::levels_of(samples.v[..samples.n].iter().map(|&v| v as f64).collect())?;
    samples.pad();
    // x = [φ, ρ, B, C, σ]
    let x = match start {
        Some(l) => Vector5::new(phi0, 0.0, l.dark, l.contrast, l.sigma),
        None => Vector5::new(phi0, 0.0, lo, hi - lo, 0.5),
    };
    let x = crate::lm::minimise(
        x,
        |x| normal_equations(samples, x),
        |xn| {
            // σ → 0 is the bare pixel ramp; the lower bound only keeps the model smooth.
            xn[4] = xn[4].clamp(0.02, r_out.max(0.5));
            xn[3] = xn[3].clamp(1.0, 2.0 * (hi - lo) + 20.0);
        },
        // Near the minimum each step squares the error: once a step moves the line by under
        // 0.005 px (and turns it by under 5e-5 rad, 0.001 px at 20 px from the middle), what
        // is left is far below that.
        |step| step[1].abs() < 5e-3 && step[0].abs() < 5e-5,
        12,
    );
    valid(&x, r_in, r_out)
}

fn valid(x: &Vector5<f64>, r_in: f64, r_out: f64) -> Option<(f64, f64, Levels)> {
    // The edge must stay inside the band, with black inside and white outside.
    (x.iter().all(|v| v.is_finite()) && x[1] >= -r_in && x[1] <= r_out && x[3] > 5.0).then_some((
        x[0],
        x[1],
        Levels {
            dark: x[2],
            contrast: x[3],
            sigma: x[4],
        },
    ))
}

/// Cost, JᵀJ and Jᵀr of the edge model at `x = [φ, ρ, B, C, σ]`.
fn normal_equations(s: &EdgeSamples, x: &Vector5<f64>) -> (f64, Matrix5<f64>, Vector5<f64>) {
    let m = Model::new(x);
    #[cfg(target_arch = "x86_64")]
    let acc = if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        unsafe { avx2::accumulate(s, &m) }
    } else {
        accumulate(s, &m)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let acc = accumulate(s, &m);
    let t = |k: usize| {
        let a = acc[k].map(|v| v as f64);
        ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
    };
    // J = [φ, ρ, 1, R, σ]; the sums in `Sums` order.
    let n = s.n as f64;
    #[rustfmt::skip]
    let jtj = Matrix5::new(
        t(0), t(1), t(2), t(3), t(4),
        t(1), t(5), t(6), t(7), t(8),
        t(2), t(6), n, t(9), t(13),
        t(3), t(7), t(9), t(11), t(10),
        t(4), t(8), t(13), t(10), t(12),
    );
    let jtr = Vector5::new(t(14), t(15), t(16), t(17), t(18));
    (t(19), jtj, jtr)
}

/// The model's parameters as the per-sample arithmetic wants them.
struct Model {
    cos: f32,
    sin: f32,
    rho: f32,
    dark: f32,
    contrast: f32,
    sigma: f32,
    inv_sigma: f32,
}

impl Model {
    fn new(x: &Vector5<f64>) -> Self {
        let (sin, cos) = x[0].sin_cos();
        Model {
            cos: cos as f32,
            sin: sin as f32,
            rho: x[1] as f32,
            dark: x[2] as f32,
            contrast: x[3] as f32,
            sigma: x[4] as f32,
            inv_sigma: (1.0 / x[4]) as f32,
        }
    }
}

/// Per-lane partial sums, in this order: JᵀJ's φφ φρ φ φR φσ ρρ ρ ρR ρσ R Rσ RR σσ σ, then
/// Jᵀr's φ ρ 1 R σ, then the cost. (J's B entry is the weight, 0 or 1, so the B column's
/// products are plain sums and its own is the sample count.)
type Sums = [[f32; LANES]; 20];

/// The samples' partial sums, lane by lane: the same operations in the same order as the
/// AVX2 version, so both give the same bits.
fn accumulate(s: &EdgeSamples, m: &Model) -> Sums {
    let mut acc = [[0.0; LANES]; 20];
    for o in (0..s.x.len()).step_by(LANES) {
        for l in 0..LANES {
            let (px, py, v, w) = (s.x[o + l], s.y[o + l], s.v[o + l], s.w[o + l]);
            let sd = (m.cos * px + m.sin * py) - m.rho;
            let (r, dr_ds, dr_dsigma) = ramp32(sd, m.sigma, m.inv_sigma);
            let g = (m.contrast * dr_ds) * w;
            let j0 = g * (m.cos * py - m.sin * px);
            let j1 = -g;
            let j3 = r * w;
            let j4 = (m.contrast * dr_dsigma) * w;
            let res = ((m.dark + m.contrast * r) - v) * w;
            let terms = [
                j0 * j0,
                j0 * j1,
                j0,
                j0 * j3,
                j0 * j4,
                j1 * j1,
                j1,
                j1 * j3,
                j1 * j4,
                j3,
                j3 * j4,
                j3 * j3,
                j4 * j4,
                j4,
                j0 * res,
                j1 * res,
                res,
                j3 * res,
                j4 * res,
                res * res,
            ];
            for (a, t) in acc.iter_mut().zip(terms) {
                a[l] += t;
            }
        }
    }
    acc
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! [`super::accumulate`] eight samples at a time in AVX2 registers.
    use std::arch::x86_64::*;

    use super::{EdgeSamples, LANES, Model, Sums};

    #[target_feature(enable = "avx2")]
    pub(super) fn accumulate(s: &EdgeSamples, m: &Model) -> Sums {
        let set = _mm256_set1_ps;
        let (cos, sin, rho) = (set(m.cos), set(m.sin), set(m.rho));
        let (dark, contrast) = (set(m.dark), set(m.contrast));
        let (sigma, inv) = (set(m.sigma), set(m.inv_sigma));
        let zero = _mm256_setzero_ps();
        let mut acc = [zero; 20];
        let n = s.x.len();
        let (xs, ys, vs, ws) = (&s.x[..n], &s.y[..n], &s.v[..n], &s.w[..n]);
        let (add, sub, mul) = (_mm256_add_ps, _mm256_sub_ps, _mm256_mul_ps);
        for o in (0..n).step_by(LANES) {
            // SAFETY: `o + LANES ≤ n` (the columns are padded to a multiple of LANES).
            let (px, py, v, w) = unsafe {
                (
                    _mm256_loadu_ps(xs.as_ptr().add(o)),
                    _mm256_loadu_ps(ys.as_ptr().add(o)),
                    _mm256_loadu_ps(vs.as_ptr().add(o)),
                    _mm256_loadu_ps(ws.as_ptr().add(o)),
                )
            };
            let sd = sub(add(mul(cos, px), mul(sin, py)), rho);
            let (r, dr_ds, dr_dsigma) = ramp(sd, sigma, inv);
            let g = mul(mul(contrast, dr_ds), w);
            let j0 = mul(g, sub(mul(cos, py), mul(sin, px)));
            let j1 = _mm256_xor_ps(g, set(-0.0));
            let j3 = mul(r, w);
            let j4 = mul(mul(contrast, dr_dsigma), w);
            let res = mul(sub(add(dark, mul(contrast, r)), v), w);
            let terms = [
                mul(j0, j0),
                mul(j0, j1),
                j0,
                mul(j0, j3),
                mul(j0, j4),
                mul(j1, j1),
                j1,
                mul(j1, j3),
                mul(j1, j4),
                j3,
                mul(j3, j4),
                mul(j3, j3),
                mul(j4, j4),
                j4,
                mul(j0, res),
                mul(j1, res),
                res,
                mul(j3, res),
                mul(j4, res),
                mul(res, res),
            ];
            for (a, t) in acc.iter_mut().zip(terms) {
                *a = add(*a, t);
            }
        }
        let mut out = [[0.0; LANES]; 20];
        for (o, a) in out.iter_mut().zip(acc) {
            // SAFETY: `o` holds eight f32.
            unsafe { _mm256_storeu_ps(o.as_mut_ptr(), a) };
        }
        out
    }

    /// [`super::ramp32`], lane-wise.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn ramp(s: __m256, sigma: __m256, inv: __m256) -> (__m256, __m256, __m256) {
        let half = _mm256_set1_ps(0.5);
        let a = _mm256_mul_ps(_mm256_add_ps(s, half), inv);
        let b = _mm256_mul_ps(_mm256_sub_ps(s, half), inv);
        let (ca, pa) = norm_cdf_pdf(a);
        let (cb, pb) = norm_cdf_pdf(b);
        let g = |z, c, p| _mm256_add_ps(_mm256_mul_ps(z, c), p);
        (
            _mm256_mul_ps(sigma, _mm256_sub_ps(g(a, ca, pa), g(b, cb, pb))),
            _mm256_sub_ps(ca, cb),
            _mm256_sub_ps(pa, pb),
        )
    }

    /// [`super::norm_cdf_pdf32`], lane-wise.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn norm_cdf_pdf(z: __m256) -> (__m256, __m256) {
        let set = _mm256_set1_ps;
        let [a0, a1, a2, a3, a4] = super::ERF_A.map(|a| set(a as f32));
        let abs = _mm256_andnot_ps(set(-0.0), z);
        let x = _mm256_mul_ps(abs, set(std::f32::consts::FRAC_1_SQRT_2));
        let e = exp_neg(_mm256_mul_ps(_mm256_mul_ps(set(-0.5), z), z));
        let one = set(1.0);
        let t = _mm256_div_ps(
            one,
            _mm256_add_ps(one, _mm256_mul_ps(set(super::ERF_P as f32), x)),
        );
        let h = |c, acc| _mm256_add_ps(c, _mm256_mul_ps(t, acc));
        let poly = _mm256_mul_ps(t, h(a0, h(a1, h(a2, h(a3, a4)))));
        let half_erfc = _mm256_mul_ps(_mm256_mul_ps(set(0.5), poly), e);
        let positive = _mm256_cmp_ps::<_CMP_GE_OQ>(z, _mm256_setzero_ps());
        let cdf = _mm256_blendv_ps(half_erfc, _mm256_sub_ps(one, half_erfc), positive);
        (cdf, _mm256_mul_ps(set(super::PDF_0 as f32), e))
    }

    /// [`super::exp_neg32`], lane-wise.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn exp_neg(x: __m256) -> __m256 {
        use super::{EXP32_C, EXP32_MIN, LN2_HI32, LN2_LO32, ROUND32};
        let set = _mm256_set1_ps;
        let round = set(ROUND32);
        let xc = _mm256_min_ps(_mm256_max_ps(x, set(EXP32_MIN)), _mm256_setzero_ps());
        let t = _mm256_add_ps(_mm256_mul_ps(xc, set(std::f32::consts::LOG2_E)), round);
        let kf = _mm256_sub_ps(t, round);
        let k = _mm256_sub_epi32(
            _mm256_castps_si256(t),
            _mm256_set1_epi32(ROUND32.to_bits() as i32),
        );
        let r = _mm256_sub_ps(
            _mm256_sub_ps(xc, _mm256_mul_ps(kf, set(LN2_HI32))),
            _mm256_mul_ps(kf, set(LN2_LO32)),
        );
        let mut p = set(EXP32_C[0]);
        for c in &EXP32_C[1..] {
            p = _mm256_add_ps(_mm256_mul_ps(p, r), set(*c));
        }
        let one = set(1.0);
        let y = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(p, _mm256_mul_ps(r, r)), r), one);
        let scale = _mm256_castsi256_ps(_mm256_slli_epi32::<23>(_mm256_add_epi32(
            k,
            _mm256_set1_epi32(127),
        )));
        let e = _mm256_mul_ps(y, scale);
        let under = _mm256_cmp_ps::<_CMP_LT_OQ>(x, set(EXP32_MIN));
        _mm256_andnot_ps(under, e)
    }
}

/// `exp(x)` for `x ≤ 0` in f32, to a relative 2e-7: Cephes' `expf` (range reduction by
/// `ln 2` in two parts, `1 + r + r²·P(r)`), without a branch so that it vectorises.
#[inline(always)]
fn exp_neg32(x: f32) -> f32 {
    // max/min as the vector instructions do them (a NaN becomes EXP32_MIN).
    let xc = if x > EXP32_MIN { x } else { EXP32_MIN };
    let xc = if xc < 0.0 { xc } else { 0.0 };
    let t = xc * std::f32::consts::LOG2_E + ROUND32;
    let kf = t - ROUND32;
    let k = (t.to_bits() as i32).wrapping_sub(ROUND32.to_bits() as i32);
    let r = (xc - kf * LN2_HI32) - kf * LN2_LO32;
    let mut p = EXP32_C[0];
    for c in &EXP32_C[1..] {
        p = p * r + c;
    }
    let y = (p * (r * r) + r) + 1.0;
    // 2^k from the exponent bits (−126 ≤ k ≤ 0 here).
    let e = y * f32::from_bits((k.wrapping_add(127) as u32) << 23);
    if x < EXP32_MIN { 0.0 } else { e }
}

/// `ln 2` in two parts (the first exact in a few bits, Cephes).
const LN2_HI32: f32 = 0.693_359_4;
const LN2_LO32: f32 = -2.121_944_4e-4;
/// Adding 1.5·2²³ rounds to an integer held in the low mantissa bits.
const ROUND32: f32 = 12_582_912.0;
/// Below this `expf` leaves the normal range.
const EXP32_MIN: f32 = -87.0;
/// Cephes' `expf` polynomial, highest degree first.
const EXP32_C: [f32; 6] = [
    1.987_569_1e-4,
    1.398_199_9e-3,
    8.333_452e-3,
    4.166_579_6e-2,
    1.666_666_5e-1,
    0.5,
];

/// The ramp and the normal CDF and PDF, written once for both float types: the f64 pair
/// serves the outline fit, the f32 pair the lane-wise edge fits (whose AVX2 versions give
/// its bits).
macro_rules! ramp_fns {
    ($f:ident, $ramp:ident, $cdf:ident, $exp:ident) => {
        /// The profile of a straight edge seen by square pixels: a unit step blurred by a
        /// Gaussian of `sigma` and averaged over a pixel, `R(s) = ∫ Φ((s+u)/σ) du` for
        /// `u ∈ [−½, ½]`, which is `σ·(G(a) − G(b))` with `a = (s+½)/σ`, `b = (s−½)/σ` and
        /// `G(z) = z·Φ(z) + φ(z)`. Returns `(R, ∂R/∂s, ∂R/∂σ)`; the last two are
        /// `Φ(a) − Φ(b)` and `φ(a) − φ(b)`. Unlike a logistic, this fits an axis-aligned sharp
        /// edge (one intermediate pixel per row) without bias. `inv_sigma` is `1/σ` (one
        /// division per fit evaluation rather than two per sample).
        #[inline(always)]
        pub(crate) fn $ramp(s: $f, sigma: $f, inv_sigma: $f) -> ($f, $f, $f) {
            let a = (s + 0.5) * inv_sigma;
            let b = (s - 0.5) * inv_sigma;
            let (ca, pa) = $cdf(a);
            let (cb, pb) = $cdf(b);
            let g = |z: $f, c: $f, p: $f| z * c + p;
            (sigma * (g(a, ca, pa) - g(b, cb, pb)), ca - cb, pa - pb)
        }

        /// Standard normal CDF and PDF from one exponential: Abramowitz & Stegun 7.1.26 for
        /// erf (absolute error below 1.5e-7) shares `exp(−z²/2)` with the density.
        #[inline(always)]
        fn $cdf(z: $f) -> ($f, $f) {
            let x = z.abs() * std::$f::consts::FRAC_1_SQRT_2;
            let e = $exp(-0.5 * z * z);
            let t = 1.0 / (1.0 + ERF_P as $f * x);
            let a = ERF_A.map(|a| a as $f);
            let poly = t * (a[0] + t * (a[1] + t * (a[2] + t * (a[3] + t * a[4]))));
            let half_erfc = 0.5 * poly * e;
            let cdf = if z >= 0.0 { 1.0 - half_erfc } else { half_erfc };
            (cdf, PDF_0 as $f * e)
        }
    };
}

ramp_fns!(f64, ramp, norm_cdf_pdf, exp_neg);
ramp_fns!(f32, ramp32, norm_cdf_pdf32, exp_neg32);

/// Abramowitz & Stegun 7.1.26.
const ERF_P: f64 = 0.327_591_1;
const ERF_A: [f64; 5] = [
    0.254_829_592,
    -0.284_496_736,
    1.421_413_741,
    -1.453_152_027,
    1.061_405_429,
];
/// `1/√(2π)`.
const PDF_0: f64 = 0.398_942_280_401_432_7;

/// `exp(x)` for `x ≤ 0`, to a relative 3e-13 (the erf above is good to 1.5e-7): range
/// reduction and a degree-10 Taylor polynomial, without a branch or a float-to-integer
/// conversion so that it vectorises. The edge and outline fits take two exponentials per
/// pixel and evaluation, and libm's call was a third of their time.
#[inline(always)]
fn exp_neg(x: f64) -> f64 {
    // max/min as the vector instructions do them (a NaN becomes EXP_MIN).
    let xc = if x > EXP_MIN { x } else { EXP_MIN };
    let xc = if xc < 0.0 { xc } else { 0.0 };
    // k = x / ln 2 rounded, so |r| ≤ ln 2 / 2.
    let t = xc * std::f64::consts::LOG2_E + ROUND;
    let kf = t - ROUND;
    let k = (t.to_bits() as i64).wrapping_sub(ROUND.to_bits() as i64);
    let r = (xc - kf * LN2_HI) - kf * LN2_LO;
    let mut p = EXP_C[10];
    for c in EXP_C[..10].iter().rev() {
        p = p * r + c;
    }
    // 2^k from the exponent bits (−1022 ≤ k ≤ 0 here).
    let e = p * f64::from_bits((k.wrapping_add(1023) as u64) << 52);
    if x < EXP_MIN { 0.0 } else { e }
}

const LN2_HI: f64 = 0.693_147_180_369_123_8;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// Adding 1.5·2⁵² rounds to an integer held in the low mantissa bits.
const ROUND: f64 = 6_755_399_441_055_744.0;
/// Below this `exp` is 0 to f64 (and 2^k would leave the normal range).
const EXP_MIN: f64 = -708.0;
/// 1/n! for n = 0..=10.
const EXP_C: [f64; 11] = [
    1.0,
    1.0,
    0.5,
    0.166_666_666_666_666_66,
    0.041_666_666_666_666_664,
    0.008_333_333_333_333_333,
    0.001_388_888_888_888_889,
    0.000_198_412_698_412_698_4,
    2.480_158_730_158_73e-5,
    2.755_731_922_398_589_3e-6,
    2.755_731_922_398_589e-7,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_neg_matches_the_library() {
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let x = -(i as f64) * 7.0e-4 - if i % 7 == 0 { 1e-9 } else { 0.0 };
            let want = x.exp();
            worst = worst.max(((exp_neg(x) - want) / want).abs());
        }
        assert!(worst < 1e-12, "relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(-800.0), 0.0);
    }

    #[test]
    fn exp_neg32_matches_the_library() {
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let x = -(i as f32) * 4.3e-4;
            let want = (x as f64).exp();
            worst = worst.max(((exp_neg32(x) as f64 - want) / want).abs());
        }
        assert!(worst < 3e-7, "relative error {worst:e}");
        assert_eq!(exp_neg32(0.0), 1.0);
        assert_eq!(exp_neg32(-100.0), 0.0);
    }

    /// The lane-wise normal equations against a per-sample sum of the same model.
    #[test]
    fn normal_equations_match_a_per_sample_sum() {
        let mut s = EdgeSamples::default();
        // 23 samples (padding in the last block) across an edge at ρ = 0.3 along φ = 0.2.
        for i in 0..23 {
            let p = Point2::new((i % 7) as f64 - 3.0, (i / 7) as f64 * 2.0 - 3.0);
            let sd = 0.2f64.cos() * p.x + 0.2f64.sin() * p.y - 0.3;
            s.push(
                p,
                40.0 + 150.0 * ramp(sd, 0.8, 1.0 / 0.8).0 + (i % 3) as f64,
            );
        }
        s.pad();
        let x = Vector5::new(0.25, 0.1, 35.0, 160.0, 0.7);
        let (cost, jtj, jtr) = normal_equations(&s, &x);
        let (sin, cos) = x[0].sin_cos();
        let (mut c, mut a, mut b) = (0.0, Matrix5::<f64>::zeros(), Vector5::<f64>::zeros());
        for i in 0..s.len() {
            let (px, py) = (s.x[i] as f64, s.y[i] as f64);
            let (r, drs, drsig) = ramp(cos * px + sin * py - x[1], x[4], 1.0 / x[4]);
            let res = x[2] + x[3] * r - s.v[i] as f64;
            let g = x[3] * drs;
            let j = Vector5::new(g * (cos * py - sin * px), -g, 1.0, r, x[3] * drsig);
            a += j * j.transpose();
            b += j * res;
            c += res * res;
        }
        // f32 lanes: to a few parts in a million of each sum's scale (|Jᵀr| ≤ |J|·|r|).
        assert!((cost - c).abs() < 1e-5 * c, "{cost} {c}");
        assert!((jtj - a).norm() < 1e-5 * a.norm(), "{jtj} {a}");
        let scale = (a.trace() * c).sqrt();
        assert!((jtr - b).norm() < 1e-5 * scale, "{jtr} {b}");
    }

    /// The AVX2 lanes give the scalar loop's bits.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_gives_the_scalar_bits() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("SKIP: no AVX2 on this CPU");
            return;
        }
        let mut s = EdgeSamples::default();
        let mut state = 7u64;
        for _ in 0..101 {
            let mut next = || {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1);
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            s.push(
                Point2::new(next() * 12.0 - 6.0, next() * 8.0 - 4.0),
                next() * 255.0,
            );
        }
        s.pad();
        for x in [
            Vector5::new(0.3, 0.2, 30.0, 180.0, 0.6),
            Vector5::new(-2.0, -1.5, 90.0, 40.0, 0.02),
            Vector5::new(1.0, 3.0, 0.0, 255.0, 6.0),
        ] {
            let m = Model::new(&x);
            // SAFETY: AVX2 checked above.
            let fast = unsafe { avx2::accumulate(&s, &m) };
            let slow = accumulate(&s, &m);
            for (a, b) in fast.iter().flatten().zip(slow.iter().flatten()) {
                assert_eq!(a.to_bits(), b.to_bits(), "{a} {b}");
            }
        }
    }
}
