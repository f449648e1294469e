//! Standard normal deviates by Marsaglia and Tsang's Ziggurat (256 layers): one 64-bit draw
//! and a compare for 98.8 % of the deviates, against Box–Muller's logarithm, root and sine.
//! Exact in distribution (the wedges and the tail are sampled exactly), deterministic from
//! the [`Rng`].

use std::sync::OnceLock;

use tagtrail_geometry::Rng;

/// Layers.
const N: usize = 256;
/// Start of the tail (the base layer's right edge).
const R: f64 = 3.654_152_885_361_009;
/// Area of every layer (and of the base strip plus the tail).
const V: f64 = 0.004_928_673_233_99;

/// `x[i]`, the layers' right edges from the base (`x[0] = V/f(R)`, the base strip's width
/// as if it were a rectangle) to `x[N] = 0`; `f[i] = exp(−x[i]²/2)`.
pub(crate) struct Tables {
    x: [f64; N + 1],
    f: [f64; N + 1],
}

fn pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp()
}

pub(crate) fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| {
        let mut x = [0.0; N + 1];
        x[0] = V / pdf(R);
        x[1] = R;
        for i in 1..N - 1 {
            x[i + 1] = (-2.0 * (V / x[i] + pdf(x[i])).ln()).sqrt();
        }
        x[N] = 0.0;
        let mut f = [0.0; N + 1];
        for i in 0..=N {
            f[i] = pdf(x[i]);
        }
        Tables { x, f }
    })
}

/// Uniform in the open interval (0, 1) from the high 52 bits of `bits`.
#[inline]
fn open01(bits: u64) -> f64 {
    f64::from_bits((bits >> 12) | 0x3ff0_0000_0000_0000) - (1.0 - f64::EPSILON / 2.0)
}

/// A standard normal deviate.
#[inline]
pub fn normal(rng: &mut Rng) -> f64 {
    normal_with(tables(), rng)
}

/// [`normal`] with the tables fetched once by the caller (a loop over pixels would check
/// the `OnceLock` for every deviate).
#[inline]
pub(crate) fn normal_with(t: &Tables, rng: &mut Rng) -> f64 {
    loop {
        let bits = rng.next_u64();
        // Layer from the low 8 bits, a signed uniform from the high 52: independent bits.
        let i = (bits & 0xff) as usize;
        let u = 2.0 * open01(bits) - 1.0;
        let x = u * t.x[i];
        if x.abs() < t.x[i + 1] {
            return x;
        }
        if i == 0 {
            // The tail beyond R (Marsaglia's method).
            let (mut tx, mut ty) = (1.0f64, 0.0f64);
            while -2.0 * ty < tx * tx {
                tx = open01(rng.next_u64()).ln() / R;
                ty = open01(rng.next_u64()).ln();
            }
            return if u < 0.0 { tx - R } else { R - tx };
        }
        // The wedge between the layer's rectangle and the curve.
        if t.f[i + 1] + (t.f[i] - t.f[i + 1]) * rng.uniform() < pdf(x) {
            return x;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layers_close_at_the_top_and_deviates_are_standard_normal() {
        let t = tables();
        // The recursion from R with area V must end at the mode: the last layer's rectangle
        // reaches f = 1 there with the same area.
        let top = t.x[N - 1] * (1.0 - t.f[N - 1]);
        assert!((top - V).abs() < 1e-9, "top layer area {top} vs {V}");
        let mut rng = Rng::new(3);
        let n = 1_000_000;
        let xs: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            mean.abs() < 0.005 && (var - 1.0).abs() < 0.005,
            "{mean} {var}"
        );
        // Two-sided tail masses (1, 2, 3, 4 sigma) and the CDF at a few points, each within
        // a few standard errors of the exact value.
        for (k, p) in [
            (1.0, 0.317_310_5),
            (2.0, 0.045_500_3),
            (3.0, 0.002_699_8),
            (4.0, 6.334e-5),
        ] {
            let got = xs.iter().filter(|x| x.abs() > k).count() as f64 / n as f64;
            let se = (p * (1.0 - p) / n as f64).sqrt();
            assert!((got - p).abs() < 5.0 * se, "P(|x| > {k}) = {got}, want {p}");
        }
        for (q, p) in [(-1.5, 0.066_807_2), (-0.5, 0.308_537_5), (0.3, 0.617_911_4)] {
            let got = xs.iter().filter(|&&x| x < q).count() as f64 / n as f64;
            let se = (p * (1.0 - p) / n as f64).sqrt();
            assert!((got - p).abs() < 5.0 * se, "P(x < {q}) = {got}, want {p}");
        }
        let mut a = Rng::new(9);
        let mut b = Rng::new(9);
        assert!((0..100).all(|_| normal(&mut a) == normal(&mut b)));
    }
}
