//! Reprojection residuals: where a pose says each object point should appear, minus where it
//! was seen, in pixels. Kept apart from the solvers so any hypothesis can be scored.

use tagtrail_geometry::nalgebra::{Point2, Point3, Vector2};
use tagtrail_geometry::{CameraModel, Pose};

/// `project(T · p_object) − q` for each pair; `None` where the point does not project (behind
/// the camera).
pub fn reprojection_residuals(
    camera: &CameraModel,
    t_camera_object: &Pose,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
) -> Vec<Option<Vector2<f64>>> {
    object
        .iter()
        .zip(image)
        .map(|(p, q)| camera.project(&(t_camera_object * p)).map(|qp| qp - q))
        .collect()
}

/// Length of each residual, pixels; infinite where the point does not project.
pub fn reprojection_errors(
    camera: &CameraModel,
    t_camera_object: &Pose,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
) -> Vec<f64> {
    reprojection_residuals(camera, t_camera_object, object, image)
        .into_iter()
        .map(|r| r.map_or(f64::INFINITY, |r| r.norm()))
        .collect()
}

/// Root mean square of per-point errors (OpenCV's definition: per point, not per coordinate).
/// 0 for an empty list.
pub fn rms(errors: &[f64]) -> f64 {
    if errors.is_empty() {
        return 0.0;
    }
    (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt()
}
