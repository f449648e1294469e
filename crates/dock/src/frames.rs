//! Frames of a docking robot and the rigid transforms between them.
//!
//! - `world`: x, y on the floor, z up (the simulator's frame; a real robot never needs it).
//! - `odom`: where the wheel odometry integrates; drifts from `world` with slip.
//! - `robot`: REP-103, x forward, y left, z up, origin on the floor between the wheels.
//! - `camera`: x right, y down, z forward (OpenCV).
//! - `marker`: centre of the printed marker, x right, y to its top edge, z out of the face.
//! - `dock`: the marker's footprint on the floor, x along the marker's normal (out of the
//!   face), z up, so y is the marker's x (the right of a viewer facing the marker); the goal
//!   is given in it.
//!
//! `T_a_b` maps points of frame `b` into frame `a` (`t_a_b` in code), so names cancel in chains.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tagtrail_geometry::Pose;

/// A planar rigid transform (SE(2)): translation `(x, y)` and rotation `theta` (radians).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Se2 {
    /// Translation x, metres.
    pub x: f64,
    /// Translation y, metres.
    pub y: f64,
    /// Rotation, radians in `(-π, π]`.
    pub theta: f64,
}

impl Se2 {
    /// A transform; `theta` is wrapped to `(-π, π]`.
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Se2 {
            x,
            y,
            theta: wrap(theta),
        }
    }

    /// The identity.
    pub fn identity() -> Self {
        Se2::default()
    }

    /// `self · other` (`T_a_b · T_b_c = T_a_c`).
    pub fn compose(&self, other: &Se2) -> Se2 {
        let (s, c) = self.theta.sin_cos();
        Se2::new(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            self.theta + other.theta,
        )
    }

    /// The inverse (`T_b_a` from `T_a_b`).
    pub fn inverse(&self) -> Se2 {
        let (s, c) = self.theta.sin_cos();
        Se2::new(
            -(c * self.x + s * self.y),
            s * self.x - c * self.y,
            -self.theta,
        )
    }

    /// Maps a point of frame `b` into frame `a`.
    pub fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.theta.sin_cos();
        (self.x + c * x - s * y, self.y + s * x + c * y)
    }

    /// Length of the translation, metres.
    pub fn distance(&self) -> f64 {
        self.x.hypot(self.y)
    }

    /// The planar part of a 3D pose: translation x, y and the yaw of its x axis.
    pub fn from_pose(pose: &Pose) -> Se2 {
        let xa = pose.rotation * Vector3::x();
        Se2::new(pose.translation.x, pose.translation.y, xa.y.atan2(xa.x))
    }

    /// The 3D pose on the floor plane (`z = height`).
    pub fn to_pose(&self, height: f64) -> Pose {
        Isometry3::from_parts(
            Translation3::new(self.x, self.y, height),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.theta),
        )
    }

    /// Interpolates translation and (shortest-way) rotation, `s` in `[0, 1]`.
    pub fn lerp(&self, other: &Se2, s: f64) -> Se2 {
        Se2::new(
            self.x + s * (other.x - self.x),
            self.y + s * (other.y - self.y),
            self.theta + s * wrap(other.theta - self.theta),
        )
    }
}

/// Wraps an angle to `(-π, π]`.
pub fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if !a.is_finite() {
        return a;
    }
    let mut r = a.rem_euclid(TAU);
    if r > PI {
        r -= TAU;
    }
    r
}

/// Where the camera sits on the robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mount {
    /// Height of the optical centre above the floor, metres.
    pub height: f64,
    /// Forward offset of the optical centre from the robot origin, metres.
    pub forward: f64,
    /// Leftward offset, metres.
    pub left: f64,
    /// Tilt of the optical axis above the horizontal, radians (positive looks up).
    pub tilt: f64,
    /// Yaw of the optical axis from the robot's x axis, radians (positive looks left).
    pub yaw: f64,
}

impl Default for Mount {
    fn default() -> Self {
        Mount {
            height: 0.12,
            forward: 0.08,
            left: 0.0,
            tilt: 0.0,
            yaw: 0.0,
        }
    }
}

impl Mount {
    /// `T_robot_camera`: camera z (forward) along the robot's x, camera x (right) along −y,
    /// camera y (down) along −z, then yawed and tilted.
    pub fn t_robot_camera(&self) -> Pose {
        // Columns: camera axes expressed in the robot frame, before yaw and tilt.
        let base = nalgebra::Rotation3::from_basis_unchecked(&[
            -Vector3::y(),
            -Vector3::z(),
            Vector3::x(),
        ]);
        let yaw = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw);
        // Tilting up turns the optical axis (robot x) towards robot z: about −y.
        let tilt = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), -self.tilt);
        let r = yaw * tilt * base;
        Isometry3::from_parts(
            Translation3::new(self.forward, self.left, self.height),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }
}

/// The dock: the marker on its face and the goal relative to the marker.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DockSpec {
    /// Id of the dock's marker.
    pub marker_id: usize,
    /// Marker side including the black border, metres (default 0.06).
    pub marker_side: f64,
    /// The goal in the dock frame: the robot origin `standoff` metres out along the marker's
    /// normal, facing the marker.
    pub standoff: f64,
}

impl Default for DockSpec {
    fn default() -> Self {
        DockSpec {
            marker_id: 7,
            marker_side: 0.06,
            standoff: 0.3,
        }
    }
}

impl DockSpec {
    /// `T_dock_goal`: the goal in the dock frame (out along the normal, turned to face it).
    pub fn t_dock_goal(&self) -> Se2 {
        Se2::new(self.standoff, 0.0, std::f64::consts::PI)
    }
}

/// The dock frame (marker footprint, x along the normal) seen from `frame`, given
/// `T_frame_marker`: the normal is projected onto the floor plane.
pub fn dock_from_marker(t_frame_marker: &Pose) -> Se2 {
    let n = t_frame_marker.rotation * Vector3::z();
    Se2::new(
        t_frame_marker.translation.x,
        t_frame_marker.translation.y,
        n.y.atan2(n.x),
    )
}

/// `T_world_marker` of a marker centred at height `height` on a vertical face whose dock frame
/// is `t_world_dock`: marker z along the dock x, marker y up.
pub fn marker_on_face(t_world_dock: &Se2, height: f64) -> Pose {
    // Marker axes in the dock frame: x = dock y (a viewer facing −x has +y on the right),
    // y = up, z = dock x (the normal).
    let base =
        nalgebra::Rotation3::from_basis_unchecked(&[Vector3::y(), Vector3::z(), Vector3::x()]);
    let yaw = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), t_world_dock.theta);
    let r = yaw * base;
    Isometry3::from_parts(
        Translation3::new(t_world_dock.x, t_world_dock.y, height),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The marker position in a frame, as a point.
pub fn origin(pose: &Pose) -> Point3<f64> {
    pose * Point3::origin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn se2_compose_inverse_and_wrap() {
        let a = Se2::new(1.0, 2.0, 3.0);
        let b = Se2::new(-0.5, 0.3, -2.0);
        let i = a.compose(&a.inverse());
        assert!(i.x.abs() < 1e-12 && i.y.abs() < 1e-12 && i.theta.abs() < 1e-12);
        let ab = a.compose(&b);
        let p = ab.apply(0.2, 0.1);
        let (qx, qy) = b.apply(0.2, 0.1);
        let q = a.apply(qx, qy);
        assert!((p.0 - q.0).abs() < 1e-12 && (p.1 - q.1).abs() < 1e-12);
        assert!((wrap(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
        let back = Se2::from_pose(&ab.to_pose(0.4));
        assert!((back.x - ab.x).abs() < 1e-12 && (back.theta - ab.theta).abs() < 1e-12);
    }

    #[test]
    fn camera_looks_forward_and_tilts_up() {
        let m = Mount::default();
        let t = m.t_robot_camera();
        let axis = t.rotation * Vector3::z();
        assert!((axis - Vector3::x()).norm() < 1e-12);
        let right = t.rotation * Vector3::x();
        assert!((right + Vector3::y()).norm() < 1e-12);
        let up = Mount { tilt: 0.3, ..m }.t_robot_camera().rotation * Vector3::z();
        assert!(up.z > 0.29 && up.x > 0.9);
        let left = Mount { yaw: 0.5, ..m }.t_robot_camera().rotation * Vector3::z();
        assert!(left.y > 0.47);
    }

    #[test]
    fn marker_faces_along_the_dock_normal_and_reads_upright() {
        let dock = Se2::new(2.0, 1.0, 0.7);
        let m = marker_on_face(&dock, 0.15);
        let d = dock_from_marker(&m);
        assert!((d.theta - 0.7).abs() < 1e-12 && (d.x - 2.0).abs() < 1e-12);
        // Marker y is up; marker x is to the right of a viewer standing in front.
        assert!(((m.rotation * Vector3::y()) - Vector3::z()).norm() < 1e-12);
        let viewer = Mount::default().t_robot_camera();
        // A robot standing in front, facing the marker: the marker's x is camera x (right).
        let t_world_robot = dock.compose(&Se2::new(0.5, 0.0, std::f64::consts::PI));
        let t_camera_marker = (t_world_robot.to_pose(0.0) * viewer).inverse() * m;
        let x_in_camera = t_camera_marker.rotation * Vector3::x();
        assert!(x_in_camera.x > 0.99, "{x_in_camera:?}");
        assert!(t_camera_marker.translation.z > 0.3);
    }
}
