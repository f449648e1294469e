//! Analytic derivatives of [`CameraModel::project`]: with respect to the point in the camera
//! frame, the intrinsics `fx fy cx cy` and every distortion coefficient. Solvers (pose
//! refinement, calibration) build their Jacobians from these; the formulas are those of
//! [`Distortion`], differentiated by hand and checked against finite differences in the tests.

use nalgebra::{Matrix2, Point2, Point3, SMatrix};

use crate::{CameraModel, Distortion};

/// Most distortion coefficients of any model (Brown-Conrady with the rational terms).
pub const MAX_DISTORTION_COEFFICIENTS: usize = 8;

/// A projected pixel with its derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionJacobian {
    /// The pixel, exactly as [`CameraModel::project`] gives it.
    pub pixel: Point2<f64>,
    /// `∂pixel / ∂p_camera`.
    pub d_point: SMatrix<f64, 2, 3>,
    /// `∂pixel / ∂(fx, fy, cx, cy)`.
    pub d_intrinsics: SMatrix<f64, 2, 4>,
    /// `∂pixel / ∂coefficients`, columns in OpenCV's order: `k1 k2 p1 p2 k3 k4 k5 k6` for
    /// Brown-Conrady, `k1 k2 k3 k4` (then zeros) for Kannala-Brandt, zeros for none.
    pub d_distortion: SMatrix<f64, 2, MAX_DISTORTION_COEFFICIENTS>,
}

/// How many distortion coefficients a model has in the Jacobian's column order (8 for
/// Brown-Conrady, whose rational terms are always there even when zero; 4 for fisheye).
pub fn distortion_parameter_count(d: &Distortion) -> usize {
    match d {
        Distortion::None => 0,
        Distortion::BrownConrady { .. } => 8,
        Distortion::KannalaBrandt { .. } => 4,
    }
}

/// The model with its coefficients replaced by `c` (same column order as the Jacobian);
/// `None` for a model without coefficients or a slice of the wrong length.
pub fn with_distortion_coefficients(d: &Distortion, c: &[f64]) -> Option<Distortion> {
    match (d, c) {
        (Distortion::BrownConrady { .. }, &[k1, k2, p1, p2, k3, k4, k5, k6]) => {
            Some(Distortion::BrownConrady {
                k1,
                k2,
                p1,
                p2,
                k3,
                k4,
                k5,
                k6,
            })
        }
        (Distortion::KannalaBrandt { .. }, &[k1, k2, k3, k4]) => {
            Some(Distortion::KannalaBrandt { k1, k2, k3, k4 })
        }
        (Distortion::None, []) => Some(Distortion::None),
        _ => None,
    }
}

/// The full coefficient vector in the Jacobian's column order (8 values for Brown-Conrady).
pub fn distortion_coefficients(d: &Distortion) -> Vec<f64> {
    match *d {
        Distortion::None => vec![],
        Distortion::BrownConrady {
            k1,
            k2,
            p1,
            p2,
            k3,
            k4,
            k5,
            k6,
        } => vec![k1, k2, p1, p2, k3, k4, k5, k6],
        Distortion::KannalaBrandt { k1, k2, k3, k4 } => vec![k1, k2, k3, k4],
    }
}

/// Projects `p_camera` and differentiates. `None` exactly where `project` gives `None`.
pub fn project_with_jacobian(
    camera: &CameraModel,
    p_camera: &Point3<f64>,
) -> Option<ProjectionJacobian> {
    let (px, py, pz) = (p_camera.x, p_camera.y, p_camera.z);
    if pz.is_nan() || pz <= 0.0 {
        return None;
    }
    let (x, y) = (px / pz, py / pz);
    // ∂(x, y)/∂p
    let d_norm = SMatrix::<f64, 2, 3>::new(
        1.0 / pz,
        0.0,
        -px / (pz * pz),
        0.0,
        1.0 / pz,
        -py / (pz * pz),
    );
    let mut d_dist = SMatrix::<f64, 2, MAX_DISTORTION_COEFFICIENTS>::zeros();
    let (xd, yd, dxd) = match camera.distortion {
        Distortion::None => (x, y, Matrix2::identity()),
        Distortion::BrownConrady {
            k1,
            k2,
            p1,
            p2,
            k3,
            k4,
            k5,
            k6,
        } => {
            let r2 = x * x + y * y;
            let r4 = r2 * r2;
            let r6 = r4 * r2;
            let num = 1.0 + k1 * r2 + k2 * r4 + k3 * r6;
            let den = 1.0 + k4 * r2 + k5 * r4 + k6 * r6;
            let radial = num / den;
            let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
            let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
            // d radial / d r²
            let dnum = k1 + 2.0 * k2 * r2 + 3.0 * k3 * r4;
            let dden = k4 + 2.0 * k5 * r2 + 3.0 * k6 * r4;
            let dradial = (dnum * den - num * dden) / (den * den);
            let dxx = radial + 2.0 * x * x * dradial + 2.0 * p1 * y + 6.0 * p2 * x;
            let dxy = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
            let dyx = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
            let dyy = radial + 2.0 * y * y * dradial + 6.0 * p1 * y + 2.0 * p2 * x;
            // Coefficients: numerator terms scale the radial factor by r^(2i)/den, the
            // denominator terms by -num·r^(2i)/den².
            let powers = [r2, r4, r6];
            for (col, &rp) in [0usize, 1, 4].iter().zip(&powers) {
                d_dist[(0, *col)] = x * rp / den;
                d_dist[(1, *col)] = y * rp / den;
            }
            for (col, &rp) in [5usize, 6, 7].iter().zip(&powers) {
                let g = -num * rp / (den * den);
                d_dist[(0, *col)] = x * g;
                d_dist[(1, *col)] = y * g;
            }
            d_dist[(0, 2)] = 2.0 * x * y;
            d_dist[(1, 2)] = r2 + 2.0 * y * y;
            d_dist[(0, 3)] = r2 + 2.0 * x * x;
            d_dist[(1, 3)] = 2.0 * x * y;
            (xd, yd, Matrix2::new(dxx, dxy, dyx, dyy))
        }
        Distortion::KannalaBrandt { k1, k2, k3, k4 } => {
            let r = (x * x + y * y).sqrt();
            if r < 1e-12 {
                // On the axis the model is the identity to first order and the coefficients
                // have no effect (θ^(2i+1)·x/r → 0).
                (x, y, Matrix2::identity())
            } else {
                let theta = r.atan();
                let t2 = theta * theta;
                let poly = 1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)));
                let theta_d = theta * poly;
                let dtheta_d =
                    1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
                let dtheta_dr = 1.0 / (1.0 + r * r);
                let s = theta_d / r;
                let ds_dr = (dtheta_d * dtheta_dr * r - theta_d) / (r * r);
                let (ux, uy) = (x / r, y / r);
                let d = Matrix2::new(
                    s + x * ds_dr * ux,
                    x * ds_dr * uy,
                    y * ds_dr * ux,
                    s + y * ds_dr * uy,
                );
                let mut tp = theta * t2; // θ³
                for col in 0..4 {
                    d_dist[(0, col)] = ux * tp;
                    d_dist[(1, col)] = uy * tp;
                    tp *= t2;
                }
                (x * s, y * s, d)
            }
        }
    };
    let f = Matrix2::new(camera.fx, 0.0, 0.0, camera.fy);
    let d_point = f * dxd * d_norm;
    let d_intrinsics = SMatrix::<f64, 2, 4>::new(xd, 0.0, 1.0, 0.0, 0.0, yd, 0.0, 1.0);
    let d_distortion = f * d_dist;
    Some(ProjectionJacobian {
        pixel: Point2::new(camera.fx * xd + camera.cx, camera.fy * yd + camera.cy),
        d_point,
        d_intrinsics,
        d_distortion,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cameras() -> Vec<CameraModel> {
        let base = |d| CameraModel::new(1280, 720, 980.0, 985.0, 641.3, 359.2, d).unwrap();
        vec![
            base(Distortion::None),
            base(Distortion::BrownConrady {
                k1: 0.11,
                k2: -0.28,
                p1: 0.0007,
                p2: -0.0004,
                k3: 0.12,
                k4: 0.05,
                k5: -0.01,
                k6: 0.002,
            }),
            base(Distortion::KannalaBrandt {
                k1: -0.02,
                k2: 0.004,
                k3: -0.001,
                k4: 0.0002,
            }),
        ]
    }

    /// Central differences of `project` over every parameter match the analytic columns.
    #[test]
    fn matches_finite_differences() {
        let p = Point3::new(0.31, -0.22, 1.4);
        for cam in cameras() {
            let j = project_with_jacobian(&cam, &p).unwrap();
            assert!((j.pixel - cam.project(&p).unwrap()).norm() < 1e-12);
            let h = 1e-6;
            for axis in 0..3 {
                let mut a = p;
                let mut b = p;
                a[axis] += h;
                b[axis] -= h;
                let fd = (cam.project(&a).unwrap() - cam.project(&b).unwrap()) / (2.0 * h);
                assert!((j.d_point.column(axis) - fd).norm() < 1e-5, "point {axis}");
            }
            for k in 0..4 {
                let bump = |s: f64| {
                    let mut c = cam;
                    match k {
                        0 => c.fx += s,
                        1 => c.fy += s,
                        2 => c.cx += s,
                        _ => c.cy += s,
                    }
                    c.project(&p).unwrap()
                };
                let fd = (bump(h) - bump(-h)) / (2.0 * h);
                assert!(
                    (j.d_intrinsics.column(k) - fd).norm() < 1e-5,
                    "intrinsic {k}"
                );
            }
            let coeffs = distortion_coefficients(&cam.distortion);
            for k in 0..coeffs.len() {
                let bump = |s: f64| {
                    let mut c = coeffs.clone();
                    c[k] += s;
                    let mut cam2 = cam;
                    cam2.distortion = with_distortion_coefficients(&cam.distortion, &c).unwrap();
                    cam2.project(&p).unwrap()
                };
                let fd = (bump(h) - bump(-h)) / (2.0 * h);
                assert!(
                    (j.d_distortion.column(k) - fd).norm() < 1e-4,
                    "coefficient {k}: {} vs {}",
                    j.d_distortion.column(k),
                    fd
                );
            }
        }
    }

    #[test]
    fn behind_camera_is_none_and_coefficients_round_trip() {
        let cam = cameras()[1];
        assert!(project_with_jacobian(&cam, &Point3::new(0.0, 0.0, -1.0)).is_none());
        let c = distortion_coefficients(&cam.distortion);
        assert_eq!(c.len(), distortion_parameter_count(&cam.distortion));
        assert_eq!(
            with_distortion_coefficients(&cam.distortion, &c),
            Some(cam.distortion)
        );
        assert!(with_distortion_coefficients(&cam.distortion, &c[..5]).is_none());
    }
}
