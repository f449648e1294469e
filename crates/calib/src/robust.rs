//! The outlier rule, applied after each solve until nothing changes (at most
//! [`RejectConfig::max_rounds`] times):
//!
//! 1. **Corners.** With `σ̂ = median(‖r‖) / 1.1774` (the median of a 2D Gaussian residual's
//!    length is `σ·√(2 ln 2)`), a corner is an outlier when `‖r‖ > max(k·σ̂, floor)`;
//!    `k = 5` puts the false-rejection rate of Gaussian noise at `e^(−12.5) ≈ 4·10⁻⁶`, and the
//!    floor (0.5 px) keeps a very good calibration from rejecting corners for model error.
//! 2. **Views.** A view is rejected when more than a quarter of its corners are outliers (the
//!    board was mis-detected or moved during exposure), or when fewer than
//!    `min_points_per_view` corners remain.
//!
//! Rejected corners and views stay in the result, marked, with the reason.

use serde::{Deserialize, Serialize};

/// The rule's constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RejectConfig {
    /// Apply the rule at all (default true).
    pub enabled: bool,
    /// `k`: outlier threshold in robust standard deviations (default 5).
    pub sigmas: f64,
    /// Floor of the threshold, pixels (default 0.5).
    pub min_px: f64,
    /// A view with more than this share of outlier corners is rejected (default 0.25).
    pub max_view_outlier_share: f64,
    /// Solve-and-reject rounds (default 3).
    pub max_rounds: usize,
}

impl Default for RejectConfig {
    fn default() -> Self {
        RejectConfig {
            enabled: true,
            sigmas: 5.0,
            min_px: 0.5,
            max_view_outlier_share: 0.25,
            max_rounds: 3,
        }
    }
}

/// Median of a 2D Gaussian residual's length over the per-axis σ: `√(2 ln 2)`.
const RAYLEIGH_MEDIAN: f64 = 1.177_410_022_515_475;

/// The threshold in pixels for residual lengths `norms` (active points only).
pub fn threshold(norms: &[f64], config: &RejectConfig) -> f64 {
    let mut v: Vec<f64> = norms.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::INFINITY;
    }
    v.sort_by(f64::total_cmp);
    let median = if v.len() % 2 == 1 {
        v[v.len() / 2]
    } else {
        0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
    };
    (config.sigmas * median / RAYLEIGH_MEDIAN).max(config.min_px)
}
