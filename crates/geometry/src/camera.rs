//! The one camera type of the project.
//!
//! Projection of a point `p = (X, Y, Z)` in the camera frame (x right, y down, z forward):
//!
//! 1. normalise: `x = X/Z`, `y = Y/Z` (Brown-Conrady) or the angle `θ = atan2(√(X²+Y²), Z)`
//!    (Kannala-Brandt);
//! 2. distort the normalised point (formulas on [`Distortion`]);
//! 3. apply the intrinsics: `u = fx·x'' + cx`, `v = fy·y'' + cy`.
//!
//! Pixel centres sit at integer coordinates, as in OpenCV camera files: the centre of the
//! top-left pixel is `(0, 0)` and the image spans `[-0.5, width-0.5] × [-0.5, height-0.5]`.

use nalgebra::{Matrix2, Matrix3, Point2, Point3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::GeometryError;

/// Lens distortion families, with OpenCV's coefficient names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum Distortion {
    /// Ideal pinhole.
    #[default]
    None,
    /// OpenCV's default model (`k1, k2, p1, p2, k3`), with the rational terms `k4, k5, k6`
    /// (zero unless `CALIB_RATIONAL_MODEL`). With `r² = x² + y²`:
    /// `radial = (1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)`,
    /// `x'' = x·radial + 2 p1 x y + p2 (r² + 2x²)`, `y'' = y·radial + p1 (r² + 2y²) + 2 p2 x y`.
    BrownConrady {
        /// Radial r² coefficient.
        k1: f64,
        /// Radial r⁴ coefficient.
        k2: f64,
        /// Tangential coefficient 1.
        p1: f64,
        /// Tangential coefficient 2.
        p2: f64,
        /// Radial r⁶ coefficient.
        k3: f64,
        /// Rational denominator r² coefficient.
        #[serde(default)]
        k4: f64,
        /// Rational denominator r⁴ coefficient.
        #[serde(default)]
        k5: f64,
        /// Rational denominator r⁶ coefficient.
        #[serde(default)]
        k6: f64,
    },
    /// OpenCV's fisheye model: `θd = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸)` and the distorted
    /// normalised point is `(θd / r)·(x, y)` with `r = √(x² + y²)`, `x = X/Z`, `y = Y/Z`.
    KannalaBrandt {
        /// θ³ coefficient.
        k1: f64,
        /// θ⁵ coefficient.
        k2: f64,
        /// θ⁷ coefficient.
        k3: f64,
        /// θ⁹ coefficient.
        k4: f64,
    },
}

impl Distortion {
    /// Brown-Conrady with OpenCV's five default coefficients.
    pub fn brown_conrady(k1: f64, k2: f64, p1: f64, p2: f64, k3: f64) -> Self {
        Distortion::BrownConrady {
            k1,
            k2,
            p1,
            p2,
            k3,
            k4: 0.0,
            k5: 0.0,
            k6: 0.0,
        }
    }

    /// Builds a Brown-Conrady model from OpenCV's coefficient vector
    /// `(k1, k2, p1, p2[, k3[, k4, k5, k6]])`; 0 coefficients means no distortion.
    pub fn from_opencv_coefficients(c: &[f64]) -> Result<Self, GeometryError> {
        let at = |i: usize| c.get(i).copied().unwrap_or(0.0);
        match c.len() {
            0 => Ok(Distortion::None),
            4 | 5 | 8 => Ok(Distortion::BrownConrady {
                k1: at(0),
                k2: at(1),
                p1: at(2),
                p2: at(3),
                k3: at(4),
                k4: at(5),
                k5: at(6),
                k6: at(7),
            }),
            n => Err(GeometryError::InvalidCamera {
                name: "distortion_coefficients",
                expected: "a vector of 0, 4, 5 or 8 values (OpenCV order k1 k2 p1 p2 k3 k4 k5 k6)",
                value: n as f64,
            }),
        }
    }

    /// The coefficients in OpenCV's order: `k1 k2 p1 p2 k3` (and `k4 k5 k6` when rational) for
    /// Brown-Conrady, `k1 k2 k3 k4` for Kannala-Brandt, empty for none.
    pub fn coefficients(&self) -> Vec<f64> {
        match *self {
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
            } => {
                if k4 == 0.0 && k5 == 0.0 && k6 == 0.0 {
                    vec![k1, k2, p1, p2, k3]
                } else {
                    vec![k1, k2, p1, p2, k3, k4, k5, k6]
                }
            }
            Distortion::KannalaBrandt { k1, k2, k3, k4 } => vec![k1, k2, k3, k4],
        }
    }

    fn all_finite(&self) -> bool {
        self.coefficients().iter().all(|c| c.is_finite())
    }
}

/// A calibrated camera: image size, pinhole intrinsics and lens distortion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels (integer = pixel centre).
    pub cx: f64,
    /// Principal point y, pixels (integer = pixel centre).
    pub cy: f64,
    /// Lens distortion.
    #[serde(default)]
    pub distortion: Distortion,
}

/// Newton iterations allowed when inverting the distortion; it converges in 3-6 from the
/// distorted point for any lens a calibration accepts.
const UNDISTORT_MAX_ITERATIONS: usize = 30;
/// Convergence threshold on the normalised residual (≈1e-10 px at f = 1000 px).
const UNDISTORT_TOLERANCE: f64 = 1e-13;

impl CameraModel {
    /// A camera checked for finite, positive intrinsics.
    pub fn new(
        width: u32,
        height: u32,
        fx: f64,
        fy: f64,
        cx: f64,
        cy: f64,
        distortion: Distortion,
    ) -> Result<Self, GeometryError> {
        let camera = CameraModel {
            width,
            height,
            fx,
            fy,
            cx,
            cy,
            distortion,
        };
        camera.validate()?;
        Ok(camera)
    }

    /// An ideal pinhole camera with the given horizontal field of view (radians), square pixels
    /// and the principal point at the image centre.
    pub fn from_fov(width: u32, height: u32, hfov: f64, distortion: Distortion) -> Self {
        let fx = (width as f64 / 2.0) / (hfov / 2.0).tan();
        CameraModel {
            width,
            height,
            fx,
            fy: fx,
            cx: (width as f64 - 1.0) / 2.0,
            cy: (height as f64 - 1.0) / 2.0,
            distortion,
        }
    }

    /// Checks that every parameter is usable.
    pub fn validate(&self) -> Result<(), GeometryError> {
        let bad = |name, expected, value: f64| {
            Err(GeometryError::InvalidCamera {
                name,
                expected,
                value,
            })
        };
        if self.width == 0 {
            return bad("width", "at least 1", 0.0);
        }
        if self.height == 0 {
            return bad("height", "at least 1", 0.0);
        }
        for (name, v) in [("fx", self.fx), ("fy", self.fy)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, "finite and > 0", v);
            }
        }
        for (name, v) in [("cx", self.cx), ("cy", self.cy)] {
            if !v.is_finite() {
                return bad(name, "finite", v);
            }
        }
        if !self.distortion.all_finite() {
            return bad("distortion_coefficients", "finite", f64::NAN);
        }
        Ok(())
    }

    /// The 3x3 intrinsic matrix `K`.
    pub fn k_matrix(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// The same camera for an image scaled by `s` (OpenCV convention: centres move as
    /// `c' = (c + 0.5)·s − 0.5`).
    pub fn scaled(&self, s: f64) -> Self {
        CameraModel {
            width: (self.width as f64 * s).round() as u32,
            height: (self.height as f64 * s).round() as u32,
            fx: self.fx * s,
            fy: self.fy * s,
            cx: (self.cx + 0.5) * s - 0.5,
            cy: (self.cy + 0.5) * s - 0.5,
            distortion: self.distortion,
        }
    }

    /// Projects a point in the camera frame to pixels. `None` when the point is behind the
    /// camera (or, for fisheye, beyond 90° off axis) where the model is not defined.
    pub fn project(&self, p_camera: &Point3<f64>) -> Option<Point2<f64>> {
        let (x, y, z) = (p_camera.x, p_camera.y, p_camera.z);
        // Written so that NaN is rejected too.
        if z.is_nan() || z <= 0.0 {
            return None;
        }
        let xn = Point2::new(x / z, y / z);
        Some(self.normalized_to_pixel(&self.distort(&xn)))
    }

    /// Distorts an ideal normalised point (`X/Z, Y/Z`) into a distorted normalised point.
    pub fn distort(&self, xn: &Point2<f64>) -> Point2<f64> {
        match self.distortion {
            Distortion::None => *xn,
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
                let (x, y) = (xn.x, xn.y);
                let r2 = x * x + y * y;
                let r4 = r2 * r2;
                let r6 = r4 * r2;
                let radial =
                    (1.0 + k1 * r2 + k2 * r4 + k3 * r6) / (1.0 + k4 * r2 + k5 * r4 + k6 * r6);
                Point2::new(
                    x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                    y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
                )
            }
            Distortion::KannalaBrandt { k1, k2, k3, k4 } => {
                let r = (xn.x * xn.x + xn.y * xn.y).sqrt();
                if r < 1e-15 {
                    return *xn;
                }
                let theta = r.atan();
                let t2 = theta * theta;
                let theta_d = theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))));
                let s = theta_d / r;
                Point2::new(xn.x * s, xn.y * s)
            }
        }
    }

    /// Jacobian of [`distort`](Self::distort) with respect to the normalised point.
    fn distort_jacobian(&self, xn: &Point2<f64>) -> Matrix2<f64> {
        match self.distortion {
            Distortion::None => Matrix2::identity(),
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
                let (x, y) = (xn.x, xn.y);
                let r2 = x * x + y * y;
                let r4 = r2 * r2;
                let num = 1.0 + k1 * r2 + k2 * r4 + k3 * r6(r2);
                let den = 1.0 + k4 * r2 + k5 * r4 + k6 * r6(r2);
                let dnum = k1 + 2.0 * k2 * r2 + 3.0 * k3 * r4; // d num / d r²
                let dden = k4 + 2.0 * k5 * r2 + 3.0 * k6 * r4;
                let radial = num / den;
                let dradial = (dnum * den - num * dden) / (den * den);
                // d r²/dx = 2x, d r²/dy = 2y
                let dxx = radial + x * dradial * 2.0 * x + 2.0 * p1 * y + p2 * 6.0 * x;
                let dxy = x * dradial * 2.0 * y + 2.0 * p1 * x + p2 * 2.0 * y;
                let dyx = y * dradial * 2.0 * x + p1 * 2.0 * x + 2.0 * p2 * y;
                let dyy = radial + y * dradial * 2.0 * y + p1 * 6.0 * y + 2.0 * p2 * x;
                Matrix2::new(dxx, dxy, dyx, dyy)
            }
            Distortion::KannalaBrandt { .. } => {
                // Central differences: only used to seed Newton for fisheye, which is solved in θ.
                let h = 1e-7;
                let dx = (self.distort(&Point2::new(xn.x + h, xn.y)).coords
                    - self.distort(&Point2::new(xn.x - h, xn.y)).coords)
                    / (2.0 * h);
                let dy = (self.distort(&Point2::new(xn.x, xn.y + h)).coords
                    - self.distort(&Point2::new(xn.x, xn.y - h)).coords)
                    / (2.0 * h);
                Matrix2::from_columns(&[dx, dy])
            }
        }
    }

    /// Inverts the distortion: the ideal normalised point whose distortion is `xd`, or `None`
    /// when Newton's method does not converge (outside the lens's invertible region).
    pub fn undistort(&self, xd: &Point2<f64>) -> Option<Point2<f64>> {
        self.undistort_from(xd, xd)
    }

    /// As [`undistort`](Self::undistort), starting Newton from `guess` (a neighbour's solution
    /// makes it converge in one or two steps).
    pub fn undistort_from(&self, xd: &Point2<f64>, guess: &Point2<f64>) -> Option<Point2<f64>> {
        match self.distortion {
            Distortion::None => Some(*xd),
            Distortion::KannalaBrandt { k1, k2, k3, k4 } => {
                let rd = (xd.x * xd.x + xd.y * xd.y).sqrt();
                if rd < 1e-15 {
                    return Some(*xd);
                }
                // Solve θ (1 + k1 θ² + …) = rd for θ in [0, π/2).
                let mut theta = rd.min(1.5);
                for _ in 0..UNDISTORT_MAX_ITERATIONS {
                    let t2 = theta * theta;
                    let f = theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)))) - rd;
                    let df =
                        1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
                    if df <= 0.0 {
                        return None;
                    }
                    let step = f / df;
                    theta -= step;
                    if step.abs() < UNDISTORT_TOLERANCE {
                        break;
                    }
                }
                let check = {
                    let t2 = theta * theta;
                    theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))
                };
                if !(0.0..std::f64::consts::FRAC_PI_2).contains(&theta) || (check - rd).abs() > 1e-9
                {
                    return None;
                }
                let s = theta.tan() / rd;
                Some(Point2::new(xd.x * s, xd.y * s))
            }
            Distortion::BrownConrady { .. } => {
                let mut x = *guess;
                for _ in 0..UNDISTORT_MAX_ITERATIONS {
                    let r = self.distort(&x).coords - xd.coords;
                    if r.norm() < UNDISTORT_TOLERANCE {
                        return self.monotonic_at(&x).then_some(x);
                    }
                    let j = self.distort_jacobian(&x);
                    let step = j.try_inverse()? * r;
                    x -= step;
                    if !(x.x.is_finite() && x.y.is_finite()) {
                        return None;
                    }
                }
                let r = self.distort(&x).coords - xd.coords;
                (r.norm() < 1e-10 && self.monotonic_at(&x)).then_some(x)
            }
        }
    }

    /// True where the distortion still maps outward rays outward (positive Jacobian
    /// determinant): beyond that fold the inverse is not unique and must not be trusted.
    fn monotonic_at(&self, xn: &Point2<f64>) -> bool {
        self.distort_jacobian(xn).determinant() > 0.0
    }

    /// Pixel to distorted normalised coordinates (`K⁻¹ q`).
    pub fn pixel_to_normalized(&self, q: &Point2<f64>) -> Point2<f64> {
        Point2::new((q.x - self.cx) / self.fx, (q.y - self.cy) / self.fy)
    }

    /// Distorted normalised coordinates to pixels (`K x`).
    pub fn normalized_to_pixel(&self, xd: &Point2<f64>) -> Point2<f64> {
        Point2::new(self.fx * xd.x + self.cx, self.fy * xd.y + self.cy)
    }

    /// The ray through pixel `q`, as a direction with `z = 1` in the camera frame.
    pub fn unproject(&self, q: &Point2<f64>) -> Option<Vector3<f64>> {
        let xn = self.undistort(&self.pixel_to_normalized(q))?;
        Some(Vector3::new(xn.x, xn.y, 1.0))
    }

    /// The ideal (undistorted) pixel for `q`: where a pinhole camera with the same `K` would
    /// have seen the same ray.
    pub fn undistort_pixel(&self, q: &Point2<f64>) -> Option<Point2<f64>> {
        let xn = self.undistort(&self.pixel_to_normalized(q))?;
        Some(self.normalized_to_pixel(&xn))
    }

    /// True when the pixel lies inside the image area `[-0.5, w-0.5] × [-0.5, h-0.5]`.
    pub fn contains(&self, q: &Point2<f64>) -> bool {
        q.x >= -0.5
            && q.y >= -0.5
            && q.x <= self.width as f64 - 0.5
            && q.y <= self.height as f64 - 0.5
    }

    /// Normalised-plane vector helper used by solvers: `(X/Z, Y/Z)`.
    pub fn normalize(p_camera: &Point3<f64>) -> Vector2<f64> {
        Vector2::new(p_camera.x / p_camera.z, p_camera.y / p_camera.z)
    }
}

#[inline]
fn r6(r2: f64) -> f64 {
    r2 * r2 * r2
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn phone() -> CameraModel {
        CameraModel::new(
            1920,
            1080,
            1450.0,
            1452.0,
            955.3,
            541.7,
            Distortion::brown_conrady(0.12, -0.31, 0.0008, -0.0005, 0.17),
        )
        .unwrap()
    }

    #[test]
    fn opencv_projection_formula() {
        // Hand-expanded OpenCV formula for one point.
        let c = phone();
        let p = Point3::new(0.3, -0.2, 1.5);
        let (x, y) = (0.2_f64, -0.2 / 1.5);
        let r2 = x * x + y * y;
        let radial = 1.0 + 0.12 * r2 - 0.31 * r2 * r2 + 0.17 * r2 * r2 * r2;
        let xd = x * radial + 2.0 * 0.0008 * x * y + -0.0005 * (r2 + 2.0 * x * x);
        let yd = y * radial + 0.0008 * (r2 + 2.0 * y * y) + 2.0 * -0.0005 * x * y;
        let q = c.project(&p).unwrap();
        assert!((q.x - (1450.0 * xd + 955.3)).abs() < 1e-9);
        assert!((q.y - (1452.0 * yd + 541.7)).abs() < 1e-9);
    }

    #[test]
    fn behind_camera_is_none() {
        assert!(phone().project(&Point3::new(0.0, 0.0, -1.0)).is_none());
        assert!(phone().project(&Point3::new(0.0, 0.0, 0.0)).is_none());
    }

    #[test]
    fn invalid_camera_is_rejected() {
        let e = CameraModel::new(640, 480, -1.0, 500.0, 320.0, 240.0, Distortion::None);
        assert!(matches!(
            e,
            Err(GeometryError::InvalidCamera { name: "fx", .. })
        ));
        assert!(CameraModel::new(0, 480, 1.0, 1.0, 0.0, 0.0, Distortion::None).is_err());
        assert!(Distortion::from_opencv_coefficients(&[0.1, 0.2, 0.3]).is_err());
    }

    proptest! {
        #[test]
        fn unproject_then_project_gives_the_pixel(u in 0.0..1919.0f64, v in 0.0..1079.0f64) {
            let c = phone();
            let ray = c.unproject(&Point2::new(u, v)).unwrap();
            let q = c.project(&Point3::from(ray * 2.5)).unwrap();
            prop_assert!((q.x - u).abs() < 1e-7 && (q.y - v).abs() < 1e-7);
        }

        #[test]
        fn fisheye_round_trip(u in 0.0..1279.0f64, v in 0.0..799.0f64) {
            let c = CameraModel::new(1280, 800, 600.0, 600.0, 640.0, 400.0,
                Distortion::KannalaBrandt { k1: -0.02, k2: 0.004, k3: -0.001, k4: 0.0 }).unwrap();
            let ray = c.unproject(&Point2::new(u, v)).unwrap();
            let q = c.project(&Point3::from(ray)).unwrap();
            prop_assert!((q.x - u).abs() < 1e-7 && (q.y - v).abs() < 1e-7);
        }

        #[test]
        fn nan_never_panics(u in proptest::num::f64::ANY, v in proptest::num::f64::ANY) {
            let c = phone();
            let _ = c.unproject(&Point2::new(u, v));
            let _ = c.project(&Point3::new(u, v, 1.0));
        }
    }

    #[test]
    fn rational_jacobian_matches_finite_differences() {
        let c = CameraModel::new(
            640,
            480,
            500.0,
            500.0,
            320.0,
            240.0,
            Distortion::BrownConrady {
                k1: 0.3,
                k2: -0.1,
                p1: 0.001,
                p2: 0.002,
                k3: 0.01,
                k4: 0.2,
                k5: 0.01,
                k6: 0.001,
            },
        )
        .unwrap();
        let x = Point2::new(0.31, -0.22);
        let j = c.distort_jacobian(&x);
        let h = 1e-6;
        for (col, d) in [(0, Vector2::new(h, 0.0)), (1, Vector2::new(0.0, h))] {
            let fd = (c.distort(&(x + d)).coords - c.distort(&(x - d)).coords) / (2.0 * h);
            assert!((j.column(col) - fd).norm() < 1e-8);
        }
    }
}
