//! Rigid transforms. A pose `T_a_b` maps a point from frame `b` into frame `a`, so names cancel
//! in a chain: `T_world_camera · T_camera_marker = T_world_marker`. In code: `t_world_camera`.

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A rigid transform between two named frames (`T_a_b`).
pub type Pose = Isometry3<f64>;

/// Builds a pose from a rotation vector (axis · angle, radians) and a translation, the
/// `rvec`/`tvec` pair of OpenCV.
pub fn from_rvec_tvec(rvec: &Vector3<f64>, tvec: &Vector3<f64>) -> Pose {
    Isometry3::from_parts(
        Translation3::from(*tvec),
        UnitQuaternion::from_scaled_axis(*rvec),
    )
}

/// The rotation vector (axis · angle) of a pose's rotation.
pub fn rvec(pose: &Pose) -> Vector3<f64> {
    pose.rotation.scaled_axis()
}

/// A camera pose in the world looking from `eye` at `target`, with the image's "up"
/// (−y of the camera) as close as possible to `up`. Returns `T_world_camera`.
pub fn look_at(eye: &Vector3<f64>, target: &Vector3<f64>, up: &Vector3<f64>) -> Pose {
    let z = (target - eye).normalize();
    // Camera x = forward × up points right; y = forward × right then points down the image.
    let mut x = z.cross(up);
    if x.norm() < 1e-12 {
        x = z.cross(&Vector3::x());
    }
    let x = x.normalize();
    let y = z.cross(&x);
    let r = Rotation3::from_basis_unchecked(&[x, y, z]);
    Isometry3::from_parts(
        Translation3::from(*eye),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn compose_with_inverse_is_identity(
            rx in -3.0..3.0f64, ry in -3.0..3.0f64, rz in -3.0..3.0f64,
            tx in -5.0..5.0f64, ty in -5.0..5.0f64, tz in -5.0..5.0f64,
        ) {
            let t = from_rvec_tvec(&Vector3::new(rx, ry, rz), &Vector3::new(tx, ty, tz));
            let p = Point3::new(0.3, -1.2, 2.0);
            let back = (t.inverse() * t) * p;
            prop_assert!((back - p).norm() < 1e-12);
        }
    }

    #[test]
    fn look_at_points_the_optical_axis_at_the_target() {
        let eye = Vector3::new(1.0, -2.0, 1.5);
        let target = Vector3::new(0.9, 0.9, 0.0);
        let t_world_camera = look_at(&eye, &target, &Vector3::z());
        let p_camera = t_world_camera.inverse() * Point3::from(target);
        assert!(p_camera.x.abs() < 1e-12 && p_camera.y.abs() < 1e-12 && p_camera.z > 0.0);
        // World up appears towards the top of the image (negative camera y).
        let up_camera = t_world_camera.inverse_transform_vector(&Vector3::z());
        assert!(up_camera.y < 0.0);
    }
}
