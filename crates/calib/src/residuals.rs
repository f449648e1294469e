//! The residuals of a calibration hypothesis, apart from any solver: for every view and point,
//! `project(T_camera_target · p) − q` in pixels. The solver minimises the sum of their squared
//! lengths over the active points; reports and audits call this directly.

use nalgebra::Vector2;
use tagtrail_geometry::{CameraModel, Pose};

use crate::observation::View;

/// Residuals of each point of each view; `None` where the point does not project (behind the
/// camera).
pub fn residuals(
    camera: &CameraModel,
    t_camera_target: &[Pose],
    views: &[View],
) -> Vec<Vec<Option<Vector2<f64>>>> {
    views
        .iter()
        .zip(t_camera_target)
        .map(|(v, t)| {
            v.points
                .iter()
                .map(|c| camera.project(&(t * c.object)).map(|q| q - c.image))
                .collect()
        })
        .collect()
}

/// Sum of squared residual lengths over the active points (infinite if one does not
/// project), and the number of active points.
pub fn cost(
    camera: &CameraModel,
    t_camera_target: &[Pose],
    views: &[View],
    active: &[Vec<bool>],
) -> (f64, usize) {
    let mut sum = 0.0;
    let mut n = 0;
    for ((v, t), act) in views.iter().zip(t_camera_target).zip(active) {
        for (c, &a) in v.points.iter().zip(act) {
            if !a {
                continue;
            }
            match camera.project(&(t * c.object)) {
                Some(q) => sum += (q - c.image).norm_squared(),
                None => return (f64::INFINITY, n),
            }
            n += 1;
        }
    }
    (sum, n)
}
