//! The lens model to fit and OpenCV-like flags that fix parts of it, and the map between a
//! camera and the solver's vector of free parameters.

use serde::{Deserialize, Serialize};
use tagtrail_geometry::jacobian::{distortion_coefficients, with_distortion_coefficients};
use tagtrail_geometry::{CameraModel, Distortion};

/// Which distortion family to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LensModel {
    /// `k1 k2 p1 p2 k3` (OpenCV's default).
    #[default]
    BrownConrady,
    /// `k1 k2 p1 p2 k3` plus the rational `k4 k5 k6` (`CALIB_RATIONAL_MODEL`).
    Rational,
    /// Kannala-Brandt `k1..k4` (OpenCV's fisheye module).
    Fisheye,
}

/// What is held fixed, as OpenCV's `CALIB_*` flags.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFlags {
    /// Distortion family.
    #[serde(default)]
    pub lens: LensModel,
    /// `CALIB_FIX_ASPECT_RATIO`: `fx = aspect_ratio · fy` with only `fy` free.
    #[serde(default)]
    pub fix_aspect_ratio: bool,
    /// The ratio `fx / fy` kept when the aspect ratio is fixed (default 1).
    #[serde(default = "one")]
    pub aspect_ratio: f64,
    /// `CALIB_FIX_PRINCIPAL_POINT`: the principal point stays at the image centre
    /// `((w−1)/2, (h−1)/2)`.
    #[serde(default)]
    pub fix_principal_point: bool,
    /// `CALIB_ZERO_TANGENT_DIST`: `p1 = p2 = 0`.
    #[serde(default)]
    pub zero_tangential: bool,
    /// `CALIB_FIX_K3`: `k3` stays 0 (for fisheye, the θ⁷ coefficient `k3`).
    #[serde(default)]
    pub fix_k3: bool,
}

fn one() -> f64 {
    1.0
}

impl Default for ModelFlags {
    fn default() -> Self {
        ModelFlags {
            lens: LensModel::BrownConrady,
            fix_aspect_ratio: false,
            aspect_ratio: 1.0,
            fix_principal_point: false,
            zero_tangential: false,
            fix_k3: false,
        }
    }
}

/// Names of the free intrinsic parameters, in vector order, for reports.
pub type ParamNames = Vec<&'static str>;

/// The intrinsic part of the parameter vector: which of `fx fy cx cy` and which distortion
/// coefficients are free, and how they map to a camera.
#[derive(Debug, Clone, PartialEq)]
pub struct IntrinsicLayout {
    /// The flags.
    pub flags: ModelFlags,
    /// Free distortion coefficients, as indices into the full coefficient vector (OpenCV
    /// order, 8 for Brown-Conrady, 4 for fisheye).
    pub free_distortion: Vec<usize>,
    /// Length of the full coefficient vector.
    pub n_distortion: usize,
}

impl IntrinsicLayout {
    /// The layout for `flags`.
    pub fn new(flags: ModelFlags) -> Self {
        let (n, free): (usize, Vec<usize>) = match flags.lens {
            LensModel::BrownConrady | LensModel::Rational => {
                let mut f = vec![0, 1];
                if !flags.zero_tangential {
                    f.extend([2, 3]);
                }
                if !flags.fix_k3 {
                    f.push(4);
                }
                if flags.lens == LensModel::Rational {
                    f.extend([5, 6, 7]);
                }
                (8, f)
            }
            LensModel::Fisheye => {
                let mut f = vec![0, 1];
                if !flags.fix_k3 {
                    f.push(2);
                }
                f.push(3);
                (4, f)
            }
        };
        IntrinsicLayout {
            flags,
            free_distortion: free,
            n_distortion: n,
        }
    }

    /// Free focal/principal-point parameters: `fy` alone or `fx, fy`, then `cx, cy` unless fixed.
    pub fn n_pinhole(&self) -> usize {
        let f = if self.flags.fix_aspect_ratio { 1 } else { 2 };
        f + if self.flags.fix_principal_point { 0 } else { 2 }
    }

    /// Total free intrinsic parameters.
    pub fn len(&self) -> usize {
        self.n_pinhole() + self.free_distortion.len()
    }

    /// True when nothing is free (never, in practice).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Names of the free parameters, in order.
    pub fn names(&self) -> ParamNames {
        let mut n = vec![];
        if self.flags.fix_aspect_ratio {
            n.push("fy");
        } else {
            n.extend(["fx", "fy"]);
        }
        if !self.flags.fix_principal_point {
            n.extend(["cx", "cy"]);
        }
        let names: &[&'static str] = match self.flags.lens {
            LensModel::Fisheye => &["k1", "k2", "k3", "k4"],
            _ => &["k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"],
        };
        n.extend(self.free_distortion.iter().map(|&i| names[i]));
        n
    }

    /// The empty distortion of this family (all coefficients zero).
    pub fn zero_distortion(&self) -> Distortion {
        match self.flags.lens {
            LensModel::Fisheye => Distortion::KannalaBrandt {
                k1: 0.0,
                k2: 0.0,
                k3: 0.0,
                k4: 0.0,
            },
            _ => Distortion::brown_conrady(0.0, 0.0, 0.0, 0.0, 0.0),
        }
    }

    /// Free parameters of `camera`, in order.
    pub fn pack(&self, camera: &CameraModel) -> Vec<f64> {
        let mut v = vec![];
        if self.flags.fix_aspect_ratio {
            v.push(camera.fy);
        } else {
            v.extend([camera.fx, camera.fy]);
        }
        if !self.flags.fix_principal_point {
            v.extend([camera.cx, camera.cy]);
        }
        let c = distortion_coefficients(&camera.distortion);
        v.extend(
            self.free_distortion
                .iter()
                .map(|&i| c.get(i).copied().unwrap_or(0.0)),
        );
        v
    }

    /// `base` with the free parameters replaced by `v` (fixed ones keep `base`'s values; the
    /// aspect ratio and principal point rules are applied).
    pub fn unpack(&self, base: &CameraModel, v: &[f64]) -> CameraModel {
        let mut c = *base;
        let mut k = 0;
        if self.flags.fix_aspect_ratio {
            c.fy = v[k];
            c.fx = self.flags.aspect_ratio * v[k];
            k += 1;
        } else {
            c.fx = v[k];
            c.fy = v[k + 1];
            k += 2;
        }
        if self.flags.fix_principal_point {
            c.cx = (c.width as f64 - 1.0) / 2.0;
            c.cy = (c.height as f64 - 1.0) / 2.0;
        } else {
            c.cx = v[k];
            c.cy = v[k + 1];
            k += 2;
        }
        let mut coeffs = distortion_coefficients(&c.distortion);
        if coeffs.len() != self.n_distortion {
            coeffs = vec![0.0; self.n_distortion];
            c.distortion = self.zero_distortion();
        }
        for &i in &self.free_distortion {
            coeffs[i] = v[k];
            k += 1;
        }
        c.distortion = with_distortion_coefficients(&c.distortion, &coeffs).unwrap_or(c.distortion);
        c
    }
}
