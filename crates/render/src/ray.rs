//! Rays against planes. A ray is a camera-frame direction `v = (x, y, 1)` from the optical
//! centre (the undistorted normalised point of a pixel), so the ray parameter of a hit is its
//! depth `z`, comparable between planes.

use nalgebra::{Point2, Vector3};
use tagtrail_geometry::Pose;

/// A plane expressed in the camera frame, with the rectangle its texture occupies.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CameraPlane {
    pub(crate) origin: Vector3<f64>,
    pub(crate) ex: Vector3<f64>,
    pub(crate) ey: Vector3<f64>,
    pub(crate) normal: Vector3<f64>,
    /// `normal · origin`: the plane is `{p : normal · p = offset}`.
    pub(crate) offset: f64,
    pub(crate) bounds: [f64; 4],
}

/// Where a ray meets a plane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Hit {
    /// Depth of the hit (camera z).
    pub depth: f64,
    /// Point in the plane frame.
    pub local: Point2<f64>,
    /// True when the printed face (the +z side) faces the camera.
    pub front: bool,
}

impl CameraPlane {
    /// The plane with pose `t_camera_plane` and texture extent `bounds = [x0, y0, x1, y1]`.
    pub fn new(t_camera_plane: &Pose, bounds: [f64; 4]) -> Self {
        let r = t_camera_plane.rotation.to_rotation_matrix();
        let origin = t_camera_plane.translation.vector;
        let normal = r.matrix().column(2).into_owned();
        CameraPlane {
            origin,
            ex: r.matrix().column(0).into_owned(),
            ey: r.matrix().column(1).into_owned(),
            normal,
            offset: normal.dot(&origin),
            bounds,
        }
    }

    /// The intersection of the infinite plane with the ray, in front of the camera, and its
    /// point in the plane frame (inside the rectangle or not).
    #[inline]
    pub fn intersect(&self, v: &Vector3<f64>) -> Option<Hit> {
        let denom = self.normal.dot(v);
        let depth = self.offset / denom;
        // Also rejects a ray parallel to the plane (±inf or NaN) and a plane through the
        // optical centre (`< ∞` after `> 0` is `is_finite`, without its bit tests).
        if !(depth > 0.0 && depth < f64::INFINITY) {
            return None;
        }
        let d = v * depth - self.origin;
        Some(Hit {
            depth,
            local: Point2::new(self.ex.dot(&d), self.ey.dot(&d)),
            front: denom < 0.0,
        })
    }

    /// As [`intersect`](Self::intersect), only when the hit lies on the texture's rectangle.
    #[inline]
    pub fn hit(&self, v: &Vector3<f64>) -> Option<Hit> {
        let h = self.intersect(v)?;
        let [x0, y0, x1, y1] = self.bounds;
        (h.local.x >= x0 && h.local.x <= x1 && h.local.y >= y0 && h.local.y <= y1).then_some(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn fronto_parallel_plane_is_hit_at_its_depth() {
        // Plane 2 m ahead, facing the camera: its +z points back at the camera (−z_camera),
        // which is a half turn about x (so its +y points up the image, −y_camera).
        let pose = Pose::from_parts(
            Translation3::new(0.0, 0.0, 2.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
        let p = CameraPlane::new(&pose, [-1.0, -1.0, 1.0, 1.0]);
        let h = p.hit(&Vector3::new(0.25, -0.1, 1.0)).unwrap();
        assert!((h.depth - 2.0).abs() < 1e-12 && h.front);
        assert!((h.local - Point2::new(0.5, 0.2)).norm() < 1e-12);
        assert!(
            p.hit(&Vector3::new(0.6, 0.0, 1.0)).is_none(),
            "outside the rectangle"
        );
        assert!(
            p.intersect(&Vector3::new(1.0, 0.0, 0.0)).is_none(),
            "parallel"
        );
        let behind = Pose::from_parts(Translation3::new(0.0, 0.0, -2.0), pose.rotation);
        assert!(
            CameraPlane::new(&behind, [-1.0, -1.0, 1.0, 1.0])
                .intersect(&Vector3::z())
                .is_none()
        );
    }
}
