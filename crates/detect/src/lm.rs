//! The damped Gauss-Newton (Levenberg-Marquardt) loop shared by the edge and outline fits.

use nalgebra::{SMatrix, SVector};

/// The 10th and 90th percentiles of the samples' values, the fits' start for the dark level
/// and the light one. `None` when they are under 10 grey levels apart: no edge to fit.
pub(crate) fn levels<P>(samples: &[(P, f64)]) -> Option<(f64, f64)> {
    levels_of(samples.iter().map(|s| s.1).collect())
}

/// [`levels`] of bare values.
pub(crate) fn levels_of(mut vals: Vec<f64>) -> Option<(f64, f64)> {
    let n = vals.len();
    if n == 0 {
        return None;
    }
    let lo = *vals.select_nth_unstable_by(n / 10, f64::total_cmp).1;
    let hi = *vals.select_nth_unstable_by(n * 9 / 10, f64::total_cmp).1;
    (hi - lo >= 10.0).then_some((lo, hi))
}

/// Minimises a sum of squares from `x`. `eval` gives the cost, JᵀJ and Jᵀr at a point;
/// `bound` keeps a tried point in the model's domain; `settled(step)` says an accepted step
/// was small enough to stop after. At most `max_tries` steps are tried.
pub(crate) fn minimise<const N: usize>(
    mut x: SVector<f64, N>,
    mut eval: impl FnMut(&SVector<f64, N>) -> (f64, SMatrix<f64, N, N>, SVector<f64, N>),
    bound: impl Fn(&mut SVector<f64, N>),
    settled: impl Fn(&SVector<f64, N>) -> bool,
    max_tries: usize,
) -> SVector<f64, N> {
    let (mut cost, mut jtj, mut jtr) = eval(&x);
    let mut lambda = 1e-3;
    for _ in 0..max_tries {
        let mut a = jtj;
        for k in 0..N {
            a[(k, k)] = a[(k, k)] * (1.0 + lambda) + 1e-12;
        }
        let Some(step) = solve(a, jtr) else {
            break;
        };
        let mut xn = x - step;
        bound(&mut xn);
        let (cn, jn, rn) = eval(&xn);
        if cn < cost {
            x = xn;
            (cost, jtj, jtr) = (cn, jn, rn);
            lambda = (lambda * 0.3).max(1e-9);
            if settled(&step) {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e6 {
                break;
            }
        }
    }
    x
}

/// `a⁻¹·b` by Gaussian elimination with partial pivoting (nalgebra's LU needs type-level
/// dimensions that a const-generic `N` does not give). `None` for a singular `a`.
fn solve<const N: usize>(
    mut a: SMatrix<f64, N, N>,
    mut b: SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    for col in 0..N {
        let pivot = (col..N).max_by(|&i, &j| a[(i, col)].abs().total_cmp(&a[(j, col)].abs()))?;
        if a[(pivot, col)].abs() < 1e-300 {
            return None;
        }
        a.swap_rows(col, pivot);
        b.swap_rows(col, pivot);
        for row in col + 1..N {
            let f = a[(row, col)] / a[(col, col)];
            if f != 0.0 {
                for k in col..N {
                    a[(row, k)] -= f * a[(col, k)];
                }
                b[row] -= f * b[col];
            }
        }
    }
    for row in (0..N).rev() {
        let mut v = b[row];
        for k in row + 1..N {
            v -= a[(row, k)] * b[k];
        }
        b[row] = v / a[(row, row)];
    }
    b.iter().all(|v| v.is_finite()).then_some(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn solve_needs_the_pivot() {
        // A zero in the first pivot position: elimination without row swaps would divide by 0.
        let a = Matrix3::new(0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0);
        let want = Vector3::new(1.0, -2.0, 0.5);
        let got = solve(a, a * want).unwrap();
        assert!((got - want).norm() < 1e-12, "{got:?}");
        assert!(
            solve(
                Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0),
                want
            )
            .is_none()
        );
    }
}
