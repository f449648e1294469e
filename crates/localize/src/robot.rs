//! The robot marker on its plane: the corner rays (undistorted) meet the plane z = marker
//! height (eq. 1.2 of the e-Yantra report, done with the lens model); the rigid square of known
//! side at that height is then fitted to the four corners (Gauss-Newton over x, y and the
//! marker's angle), which averages the corner noise under the square's shape. The uncertainty
//! combines the corner residuals and the camera pose covariance.

use tagtrail_geometry::nalgebra::{Matrix2, Matrix3, Matrix6, Point2, Point3, SMatrix, Vector3};
use tagtrail_geometry::{CameraModel, Pose};

/// Where the robot marker is on its plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerOnPlane {
    /// Marker centre `[x, y]` in the world, metres (z = marker height).
    pub center: Point2<f64>,
    /// Angle of the marker's own +x axis from world +x, counter-clockwise, radians.
    pub angle: f64,
    /// Corner RMS of the fitted square, pixels.
    pub rms: f64,
    /// Covariance of `(x, y, angle)` from the corner residuals only.
    pub covariance: Matrix3<f64>,
    /// The plain ray-plane centre (mean of the four intersections), for comparison.
    pub ray_center: Point2<f64>,
}

/// Smallest corner noise assumed in the uncertainty, pixels: four corners fit a square with
/// one spare degree of freedom each, so their RMS alone understates the noise.
const MIN_CORNER_SIGMA_PX: f64 = 0.05;

/// Intersects the ray through pixel `q` with the world plane z = `height`.
pub fn ray_plane(
    camera: &CameraModel,
    t_camera_world: &Pose,
    q: &Point2<f64>,
    height: f64,
) -> Option<Point3<f64>> {
    let v_camera = camera.unproject(q)?;
    let t_world_camera = t_camera_world.inverse();
    let origin = t_world_camera.translation.vector;
    let v = t_world_camera.rotation * v_camera;
    if v.z.abs() < 1e-12 {
        return None;
    }
    let s = (height - origin.z) / v.z;
    (s > 0.0).then(|| Point3::from(origin + v * s))
}

fn square_corners(x: f64, y: f64, angle: f64, side: f64, height: f64) -> [Point3<f64>; 4] {
    let (s, c) = angle.sin_cos();
    let h = side / 2.0;
    [(-h, h), (h, h), (h, -h), (-h, -h)]
        .map(|(u, v)| Point3::new(x + c * u - s * v, y + s * u + c * v, height))
}

fn residuals(
    camera: &CameraModel,
    t_camera_world: &Pose,
    p: &Vector3<f64>,
    side: f64,
    height: f64,
    corners: &[Point2<f64>; 4],
) -> Option<SMatrix<f64, 8, 1>> {
    let world = square_corners(p.x, p.y, p.z, side, height);
    let mut r = SMatrix::<f64, 8, 1>::zeros();
    for k in 0..4 {
        let q = camera.project(&(t_camera_world * world[k]))?;
        r[2 * k] = q.x - corners[k].x;
        r[2 * k + 1] = q.y - corners[k].y;
    }
    Some(r)
}

fn jacobian(
    camera: &CameraModel,
    t_camera_world: &Pose,
    p: &Vector3<f64>,
    side: f64,
    height: f64,
    corners: &[Point2<f64>; 4],
) -> Option<SMatrix<f64, 8, 3>> {
    let mut j = SMatrix::<f64, 8, 3>::zeros();
    let steps = [1e-6, 1e-6, 1e-6];
    for i in 0..3 {
        let mut a = *p;
        let mut b = *p;
        a[i] += steps[i];
        b[i] -= steps[i];
        let ra = residuals(camera, t_camera_world, &a, side, height, corners)?;
        let rb = residuals(camera, t_camera_world, &b, side, height, corners)?;
        j.set_column(i, &((ra - rb) / (2.0 * steps[i])));
    }
    Some(j)
}

/// Gauss-Newton from `start` (x, y, angle); returns the solution and `JᵀJ`.
fn fit(
    camera: &CameraModel,
    t_camera_world: &Pose,
    start: Vector3<f64>,
    side: f64,
    height: f64,
    corners: &[Point2<f64>; 4],
    iterations: usize,
) -> Option<(Vector3<f64>, Matrix3<f64>, f64)> {
    let mut p = start;
    let mut cost = residuals(camera, t_camera_world, &p, side, height, corners)?.norm_squared();
    let mut jtj = Matrix3::zeros();
    for _ in 0..iterations {
        let r = residuals(camera, t_camera_world, &p, side, height, corners)?;
        let j = jacobian(camera, t_camera_world, &p, side, height, corners)?;
        jtj = j.transpose() * j;
        let step = jtj.cholesky()?.solve(&(-(j.transpose() * r)));
        let candidate = p + step;
        let new_cost =
            residuals(camera, t_camera_world, &candidate, side, height, corners)?.norm_squared();
        if new_cost >= cost {
            break;
        }
        let small = step.norm() < 1e-10;
        p = candidate;
        cost = new_cost;
        if small {
            break;
        }
    }
    Some((p, jtj, cost))
}

/// Places the robot marker (side `side`, centre at `height`) seen at `corners` (TL, TR, BR, BL).
pub fn locate_marker(
    camera: &CameraModel,
    t_camera_world: &Pose,
    corners: &[Point2<f64>; 4],
    side: f64,
    height: f64,
) -> Option<MarkerOnPlane> {
    let hits: Vec<Point3<f64>> = corners
        .iter()
        .map(|q| ray_plane(camera, t_camera_world, q, height))
        .collect::<Option<_>>()?;
    let ray_center = Point2::new(
        hits.iter().map(|p| p.x).sum::<f64>() / 4.0,
        hits.iter().map(|p| p.y).sum::<f64>() / 4.0,
    );
    // The marker's x axis: the top and bottom edges, and the side edges turned by -90°.
    let ex = (hits[1] - hits[0]) + (hits[2] - hits[3]);
    let ey = (hits[0] - hits[3]) + (hits[1] - hits[2]);
    let axis = Vector3::new(ex.x + ey.y, ex.y - ey.x, 0.0);
    let start = Vector3::new(ray_center.x, ray_center.y, axis.y.atan2(axis.x));
    let (p, jtj, cost) = fit(camera, t_camera_world, start, side, height, corners, 10)?;
    let rms_px = (cost / 4.0).sqrt();
    // σ² per coordinate with 8 residuals and 3 parameters.
    let s2 = (cost / 5.0).max(MIN_CORNER_SIGMA_PX * MIN_CORNER_SIGMA_PX);
    let covariance = jtj.try_inverse()? * s2;
    Some(MarkerOnPlane {
        center: Point2::new(p.x, p.y),
        angle: wrap(p.z),
        rms: rms_px,
        covariance,
        ray_center,
    })
}

/// Covariance of `(x, y, angle)` added by the camera pose's covariance (over the left
/// perturbation `(δω, δt)` of `T_camera_world`), by differentiating the fit numerically.
pub fn pose_contribution(
    camera: &CameraModel,
    t_camera_world: &Pose,
    pose_covariance: &Matrix6<f64>,
    marker: &MarkerOnPlane,
    corners: &[Point2<f64>; 4],
    side: f64,
    height: f64,
) -> Option<Matrix3<f64>> {
    use tagtrail_geometry::nalgebra::{Translation3, UnitQuaternion};
    let base = Vector3::new(marker.center.x, marker.center.y, marker.angle);
    let mut j = SMatrix::<f64, 3, 6>::zeros();
    for i in 0..6 {
        let step = 1e-6;
        let mut solved = [Vector3::zeros(); 2];
        for (n, sign) in [1.0, -1.0].into_iter().enumerate() {
            let mut d = [0.0; 6];
            d[i] = sign * step;
            let dw = Vector3::new(d[0], d[1], d[2]);
            let dt = Vector3::new(d[3], d[4], d[5]);
            let perturbed = Pose::from_parts(
                Translation3::from(t_camera_world.translation.vector + dt),
                UnitQuaternion::from_scaled_axis(dw) * t_camera_world.rotation,
            );
            let (p, _, _) = fit(camera, &perturbed, base, side, height, corners, 3)?;
            solved[n] = p;
        }
        let mut col = (solved[0] - solved[1]) / (2.0 * step);
        col.z = wrap(col.z * 2.0 * step) / (2.0 * step);
        j.set_column(i, &col);
    }
    Some(j * pose_covariance * j.transpose())
}

/// Largest standard deviation of a 2x2 covariance (its major axis).
pub fn major_sigma(c: &Matrix2<f64>) -> f64 {
    let (a, b, d) = (c[(0, 0)], c[(0, 1)], c[(1, 1)]);
    let mean = (a + d) / 2.0;
    let l = mean + (((a - d) / 2.0).powi(2) + b * b).sqrt();
    l.max(0.0).sqrt()
}

/// An angle in (-π, π].
pub fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = a.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}
