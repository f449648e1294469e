//! Video → robot trace: the camera pose of every frame from the arena markers, the robot's
//! marker placed on its plane, streaming across cores.
//!
//! ```text
//! frames ─ frame.rs: detect ─ camera_pose.rs (RANSAC over markers + LM, recover missed)
//!                          └─ robot marker corners
//!        ─ fixed.rs (still periods: pooled pose, motion check) ─ record.rs: robot.rs (rays ∩
//!          plane z = h, rigid-square fit, σ) ─ status ─ smooth.rs (Kalman + RTS) ─ Trace
//! ```
//! `pipeline.rs` runs it: the caller's thread decodes, a worker detects batches on the rayon
//! pool, results return in order. `calibrate.rs` calibrates a camera from the arena markers
//! of a video when no camera file is at hand. Units inside: metres, radians; the e-Yantra
//! files' centimetres and degrees are the writer's business (`report.rs`).
#![deny(missing_docs)]

/// Arena markers by id and the robot marker.
pub mod arena;
/// A camera from the arena markers of a video (frame selection + calibration).
pub mod calibrate;
/// Robust camera pose from the arena markers of a frame.
pub mod camera_pose;
/// Settings.
pub mod config;
/// Annotated pictures of frames.
pub mod draw;
/// Errors.
pub mod error;
/// A fixed camera's still periods.
pub mod fixed;
/// One frame: detection, camera pose, robot marker.
pub mod frame;
/// The streaming run.
pub mod pipeline;
/// Per-frame records and their status.
pub mod record;
/// Rich CSV text of a trace.
pub mod report;
/// The robot marker on its plane.
pub mod robot;
/// Searching windows of a frame when the camera pose is settled.
pub mod roi;
/// Kalman/RTS smoothing.
pub mod smooth;

pub use arena::ArenaMap;
pub use calibrate::{ArenaCalibration, calibrate_from_frames};
pub use camera_pose::{ArenaPose, MarkerSighting, estimate_arena_pose};
pub use config::{
    ArenaPoseConfig, ConfidenceConfig, FixedCameraConfig, LocalizeConfig, SmoothConfig,
};
pub use error::LocalizeError;
pub use fixed::StillPeriod;
pub use frame::{FrameObservation, Localizer};
pub use pipeline::{DecodeFailure, Observer, Quiet, Trace, localize};
pub use record::{FrameRecord, RobotEstimate, Status};
