//! Rays against planes. A ray is a camera-frame direction `v = (x, y, 1)` from the optical
//! centre (the undistorted normalised point of a pixel), so the ray parameter of a hit is its
//! depth `z`, comparable between planes.

use nalgebra::{Point2, Vector3};
use tagtrail_geometry::Pose;

/// A plane expressed in the camera frame, with the rectangle its texture occupies.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CameraPlane {
    origin: Vector3<f64>,
    ex: Vector3<f64>,
    ey: Vector3<f64>,
    normal: Vector3<f64>,
    /// `normal · origin`: the plane is `{p : normal · p = offset}`.
    offset: f64,
    bounds: [f64; 4],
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

/// The nearest hits of a row of rays, filled plane by plane by [`CameraPlane::hit_row`].
#[derive(Default)]
pub(crate) struct RowHits {
    /// Plane index of the hit, `u32::MAX` for none.
    pub plane: Vec<u32>,
    pub depth: Vec<f64>,
    pub local: Vec<[f64; 2]>,
    pub front: Vec<bool>,
}

impl RowHits {
    /// Clears for `n` rays.
    pub fn reset(&mut self, n: usize) {
        self.plane.clear();
        self.plane.resize(n, u32::MAX);
        self.depth.clear();
        self.depth.resize(n, f64::INFINITY);
        self.local.clear();
        self.local.resize(n, [0.0; 2]);
        self.front.clear();
        self.front.resize(n, false);
    }

    /// Hit `k` as [`Surfaces::trace`](crate::raster::Surfaces::trace) gives it.
    #[inline]
    pub fn get(&self, k: usize) -> Option<(usize, Hit)> {
        (self.plane[k] != u32::MAX).then(|| {
            (
                self.plane[k] as usize,
                Hit {
                    depth: self.depth[k],
                    local: Point2::new(self.local[k][0], self.local[k][1]),
                    front: self.front[k],
                },
            )
        })
    }
}

impl CameraPlane {
    /// [`hit`](Self::hit) for rays `(x, y, 1)` of a row (NaN: no ray), merged into `best` as
    /// plane `index` of [`Surfaces::trace`](crate::raster::Surfaces::trace)'s loop does: the
    /// same arithmetic in the same order, so the same hits, in a loop without calls.
    pub fn hit_row(
        &self,
        rays: &[[f64; 2]],
        ray_box: Option<[f64; 4]>,
        index: u32,
        decal: f64,
        best: &mut RowHits,
    ) {
        let [bx0, by0, bx1, by1] = ray_box.unwrap_or([
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::INFINITY,
        ]);
        let [x0, y0, x1, y1] = self.bounds;
        let (n, o, ex, ey) = (self.normal, self.origin, self.ex, self.ey);
        for (k, &[x, y]) in rays.iter().enumerate() {
            // A NaN ray fails every comparison, as it never reaches trace.
            if !(x >= bx0 && x <= bx1 && y >= by0 && y <= by1) {
                continue;
            }
            let denom = n.x * x + n.y * y + n.z * 1.0;
            let depth = self.offset / denom;
            if !(depth > 0.0 && depth < f64::INFINITY) {
                continue;
            }
            let d = [x * depth - o.x, y * depth - o.y, 1.0 * depth - o.z];
            let lx = ex.x * d[0] + ex.y * d[1] + ex.z * d[2];
            let ly = ey.x * d[0] + ey.y * d[1] + ey.z * d[2];
            if !(lx >= x0 && lx <= x1 && ly >= y0 && ly <= y1) {
                continue;
            }
            if best.plane[k] == u32::MAX || depth <= best.depth[k] * decal {
                best.plane[k] = index;
                best.depth[k] = depth;
                best.local[k] = [lx, ly];
                best.front[k] = denom < 0.0;
            }
        }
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
