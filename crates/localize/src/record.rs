//! One row of the result per frame: status, robot position and heading with uncertainty,
//! and the figures that say how far to trust them.

use serde::{Deserialize, Serialize};
use tagtrail_geometry::nalgebra::{Matrix2, Matrix6, Point2, Vector2};
use tagtrail_geometry::{CameraModel, Pose};

use crate::ArenaMap;
use crate::config::ConfidenceConfig;
use crate::robot::{locate_marker, major_sigma, pose_contribution, wrap};

/// How a frame went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Robot located with a trustworthy camera pose.
    Ok,
    /// The camera pose is known but the robot marker was not found.
    RobotNotSeen,
    /// No camera pose: too few arena markers.
    ArenaNotSeen,
    /// Robot located, but a figure is beyond `ConfidenceConfig` (see the record's numbers).
    LowConfidence,
}

impl Status {
    /// The name written in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::RobotNotSeen => "robot_not_seen",
            Status::ArenaNotSeen => "arena_not_seen",
            Status::LowConfidence => "low_confidence",
        }
    }
}

/// The robot's reference point and heading in the arena frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobotEstimate {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x, in (-π, π].
    pub heading: f64,
    /// Position standard deviation along its worst direction (1σ), metres.
    pub sigma_xy: f64,
    /// Heading standard deviation (1σ), radians.
    pub sigma_heading: f64,
}

/// Everything known about one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// Frame index from 0, in decode order.
    pub frame: u64,
    /// Timestamp from the container, seconds.
    pub time: f64,
    /// Outcome.
    pub status: Status,
    /// Arena markers detected (including recovered ones).
    pub arena_detected: usize,
    /// Arena markers the camera pose rests on (in a fixed-camera period: this frame's markers
    /// that agree with the period's pose).
    pub arena_used: usize,
    /// Arena corner RMS under the camera pose used, pixels.
    pub arena_rms_px: Option<f64>,
    /// Robot corner RMS of the fitted square, pixels.
    pub robot_rms_px: Option<f64>,
    /// Still period of a fixed camera whose pose was used (index into `Trace::periods`).
    pub period: Option<usize>,
    /// Camera position in the world, metres.
    pub camera_position: Option<[f64; 3]>,
    /// The robot as measured in this frame.
    pub raw: Option<RobotEstimate>,
    /// The robot after smoothing (when asked for).
    pub smoothed: Option<RobotEstimate>,
    /// The robot marker's corners TL, TR, BR, BL, pixels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robot_corners: Option<[[f64; 2]; 4]>,
}

/// What a frame's record is made from.
pub struct RecordInput<'a> {
    /// Frame index.
    pub frame: u64,
    /// Timestamp, seconds.
    pub time: f64,
    /// Arena markers detected.
    pub arena_detected: usize,
    /// Markers behind the pose.
    pub arena_used: usize,
    /// Camera pose, its corner RMS and covariance.
    pub pose: Option<(&'a Pose, f64, Option<&'a Matrix6<f64>>)>,
    /// Robot marker corners.
    pub robot_corners: Option<&'a [Point2<f64>; 4]>,
    /// Still period.
    pub period: Option<usize>,
}

/// Builds a frame's record: locates the robot under the pose and grades the result.
pub fn make_record(
    camera: &CameraModel,
    map: &ArenaMap,
    confidence: &ConfidenceConfig,
    input: &RecordInput,
) -> FrameRecord {
    let mut rec = FrameRecord {
        frame: input.frame,
        time: input.time,
        status: Status::ArenaNotSeen,
        arena_detected: input.arena_detected,
        arena_used: input.arena_used,
        arena_rms_px: None,
        robot_rms_px: None,
        period: input.period,
        camera_position: None,
        raw: None,
        smoothed: None,
        robot_corners: input.robot_corners.map(|c| c.map(|q| [q.x, q.y])),
    };
    let Some((pose, arena_rms, pose_cov)) = input.pose else {
        return rec;
    };
    rec.arena_rms_px = Some(arena_rms);
    let c = pose.inverse().translation.vector;
    rec.camera_position = Some([c.x, c.y, c.z]);
    rec.status = Status::RobotNotSeen;
    let Some(corners) = input.robot_corners else {
        return rec;
    };
    let r = &map.robot;
    let Some(m) = locate_marker(camera, pose, corners, r.side, r.height) else {
        return rec;
    };
    let mut cov = m.covariance;
    if let Some(pc) = pose_cov
        && let Some(extra) = pose_contribution(camera, pose, pc, &m, corners, r.side, r.height)
    {
        cov += extra;
    }
    let heading = wrap(m.angle + map.forward_turn());
    let (s, co) = heading.sin_cos();
    let offset = Vector2::new(
        co * r.offset[0] - s * r.offset[1],
        s * r.offset[0] + co * r.offset[1],
    );
    // The reference point moves with the angle when it is offset from the marker centre.
    let d_offset = Vector2::new(-offset.y, offset.x);
    let jac = Matrix2x3::new(1.0, 0.0, d_offset.x, 0.0, 1.0, d_offset.y);
    let pos_cov: Matrix2<f64> = jac * cov * jac.transpose();
    let estimate = RobotEstimate {
        x: m.center.x + offset.x,
        y: m.center.y + offset.y,
        heading,
        sigma_xy: major_sigma(&pos_cov),
        sigma_heading: cov[(2, 2)].max(0.0).sqrt(),
    };
    rec.robot_rms_px = Some(m.rms);
    rec.raw = Some(estimate);
    let low = input.arena_used < confidence.min_arena_markers
        || arena_rms > confidence.max_arena_rms_px
        || m.rms > confidence.max_robot_rms_px
        || estimate.sigma_xy > confidence.max_sigma_m;
    rec.status = if low {
        Status::LowConfidence
    } else {
        Status::Ok
    };
    rec
}

type Matrix2x3 = tagtrail_geometry::nalgebra::Matrix2x3<f64>;
