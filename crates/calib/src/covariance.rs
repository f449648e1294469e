//! Parameter uncertainty: `Cov = σ̂² (JᵀJ)⁻¹` at the solution, with the residual variance per
//! coordinate `σ̂² = Σ‖r‖² / (2N − P)` (N active points, P free parameters, poses included).
//! The intrinsic block of `(JᵀJ)⁻¹` comes from the solver's Schur complement, so the poses'
//! uncertainty is accounted for. These are the standard deviations OpenCV's
//! `calibrateCameraExtended` reports; they assume independent, equal pixel noise and say
//! nothing about a wrong lens model.

use serde::{Deserialize, Serialize};
use tagtrail_geometry::jacobian::distortion_coefficients;

use crate::model::{IntrinsicLayout, LensModel};
use crate::solve::Solution;

/// One camera parameter with its standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterSigma {
    /// `fx`, `fy`, `cx`, `cy`, `k1` …
    pub name: String,
    /// Estimated value.
    pub value: f64,
    /// Standard deviation (0 when the parameter is held fixed).
    pub sigma: f64,
    /// Held fixed by a flag.
    pub fixed: bool,
}

/// Residual variance per coordinate, px², or `None` without spare degrees of freedom.
pub fn residual_variance(solution: &Solution, layout: &IntrinsicLayout) -> Option<f64> {
    let p = layout.len() + 6 * solution.poses.len();
    let n = 2 * solution.points;
    (n > p).then(|| solution.cost / (n - p) as f64)
}

/// Value and σ of every camera parameter (`fx fy cx cy` and the model's coefficients).
pub fn parameter_sigmas(solution: &Solution, layout: &IntrinsicLayout) -> Vec<ParameterSigma> {
    let var = residual_variance(solution, layout);
    let free_sigma: Vec<f64> = match (&solution.intrinsic_information_inverse, var) {
        (Some(inv), Some(s2)) => (0..layout.len())
            .map(|i| (inv[(i, i)].max(0.0) * s2).sqrt())
            .collect(),
        _ => vec![f64::NAN; layout.len()],
    };
    let names = layout.names();
    let sigma_of = |name: &str| names.iter().position(|n| *n == name).map(|i| free_sigma[i]);
    let cam = &solution.camera;
    let mut out = vec![];
    let mut push = |name: &str, value: f64, sigma: Option<f64>| {
        out.push(ParameterSigma {
            name: name.to_string(),
            value,
            sigma: sigma.unwrap_or(0.0),
            fixed: sigma.is_none(),
        })
    };
    let fy_sigma = sigma_of("fy");
    let fx_sigma = if layout.flags.fix_aspect_ratio {
        fy_sigma.map(|s| s * layout.flags.aspect_ratio)
    } else {
        sigma_of("fx")
    };
    push("fx", cam.fx, fx_sigma);
    push("fy", cam.fy, fy_sigma);
    push("cx", cam.cx, sigma_of("cx"));
    push("cy", cam.cy, sigma_of("cy"));
    let coeff_names: &[&str] = match layout.flags.lens {
        LensModel::Fisheye => &["k1", "k2", "k3", "k4"],
        LensModel::Rational => &["k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"],
        LensModel::BrownConrady => &["k1", "k2", "p1", "p2", "k3"],
    };
    let c = distortion_coefficients(&cam.distortion);
    for (i, n) in coeff_names.iter().enumerate() {
        push(n, c.get(i).copied().unwrap_or(0.0), sigma_of(n));
    }
    out
}
