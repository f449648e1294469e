//! The closed-loop docking simulator: a differential-drive base with slip and latency, its
//! camera rendered every control step, real detection and pose, the controllers of
//! [`method`](crate::method) in the loop. Deterministic from a seed; runs in parallel with a
//! seed per run, so results do not depend on the thread count.

use serde::{Deserialize, Serialize};
use tagtrail_geometry::{CameraModel, Distortion};

use crate::error::DockError;

/// Batches of runs and their summaries.
pub mod batch;
/// The base's kinematics and odometry.
pub mod kinematics;
/// The HTML report.
pub mod report;
/// One docking run.
pub mod run;
/// The rendered world.
pub mod world;

pub use batch::{MethodSummary, simulate, summarize, thread_cpu};
pub use kinematics::BaseModel;
pub use run::{RunResult, Step, run_one, run_one_observed};

/// Where runs start: navigation left the robot `offset` from the goal, in a direction within
/// `max_direction` of the dock's normal (the robot stopped short of the dock or beside it,
/// never inside it), with its heading off the goal's by up to `max_heading_error`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StartSpec {
    /// Smallest distance from the goal, metres (default 0.5).
    pub min_offset: f64,
    /// Largest, metres (default 0.7).
    pub max_offset: f64,
    /// Largest angle of the offset from the dock's normal, radians (default 40°).
    pub max_direction: f64,
    /// Largest heading error, radians (default 30°).
    pub max_heading_error: f64,
}

impl Default for StartSpec {
    fn default() -> Self {
        StartSpec {
            min_offset: 0.5,
            max_offset: 0.7,
            max_direction: 40f64.to_radians(),
            max_heading_error: 30f64.to_radians(),
        }
    }
}

/// Everything about the simulated robot and world (the controller's own parameters are a
/// [`DockConfig`](crate::DockConfig), whose mount and dock the simulator uses as the truth).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// The robot's camera (default 640×480, 70° horizontal field of view, barrel distortion).
    pub camera: CameraModel,
    /// Dictionary of the dock marker (default `DICT_4X4_50`).
    pub dictionary: String,
    /// Id printed on the dock (default 7, the controller's default `dock.marker_id`).
    pub printed_id: usize,
    /// Side of the printed marker, metres (default 0.06).
    pub marker_side: f64,
    /// Height of the marker's centre above the floor, metres (default 0.12).
    pub marker_height: f64,
    /// The base.
    pub base: BaseModel,
    /// Control (and camera) rate, Hz (default 10).
    pub control_hz: f64,
    /// Physics steps per control step (default 4).
    pub substeps: usize,
    /// Delay from sending a command to the motors acting on it, s (default 0.05).
    pub command_latency_s: f64,
    /// Control steps from exposure to the result reaching the controller (default 1).
    pub frame_delay_steps: usize,
    /// Probability that a frame is lost (default 0.05).
    pub drop_rate: f64,
    /// Start distribution.
    pub start: StartSpec,
    /// Exposure time for motion blur, s (default 0.008).
    pub exposure_s: f64,
    /// Defocus blur σ, pixels (default 0.6).
    pub blur_sigma: f64,
    /// Read noise σ, DN (default 2).
    pub noise_sigma: f64,
    /// Shot noise, variance per DN (default 0.05).
    pub shot_noise: f64,
    /// Anti-aliasing samples per axis at edges (default 2: 4 n-rooks samples place an edge
    /// within 1/8 px, averaged along an edge's length far below the sensor noise; the
    /// renderer's default 6 costs ~2x the whole frame).
    pub antialias_samples: usize,
    /// Render with [`Fidelity::Fast`](tagtrail_render::Fidelity::Fast) (default true): the
    /// same scene, optics and noise statistics at a fraction of the cost; false renders the
    /// reference images.
    pub fast_render: bool,
    /// Seed of the clutter's shapes (default 11).
    pub scene_seed: u64,
    /// Hard cap on simulated time, s, beyond the controller's own timeout (default 120).
    pub time_limit_s: f64,
    /// A run succeeds when it docks within this distance of the goal, metres (default 0.01) …
    pub success_position_m: f64,
    /// … and this heading, degrees (default 2).
    pub success_heading_deg: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            camera: CameraModel::from_fov(
                640,
                480,
                70f64.to_radians(),
                Distortion::brown_conrady(-0.12, 0.05, 0.0004, -0.0003, 0.0),
            ),
            dictionary: "DICT_4X4_50".into(),
            printed_id: 7,
            marker_side: 0.06,
            marker_height: 0.12,
            base: BaseModel::default(),
            control_hz: 10.0,
            substeps: 4,
            command_latency_s: 0.05,
            frame_delay_steps: 1,
            drop_rate: 0.05,
            start: StartSpec::default(),
            exposure_s: 0.008,
            blur_sigma: 0.6,
            noise_sigma: 2.0,
            shot_noise: 0.05,
            antialias_samples: 2,
            fast_render: true,
            scene_seed: 11,
            time_limit_s: 120.0,
            success_position_m: 0.01,
            success_heading_deg: 2.0,
        }
    }
}

impl SimConfig {
    /// Checks ranges (NaN fails every check).
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn validate(&self) -> Result<(), DockError> {
        self.camera.validate()?;
        self.base.validate()?;
        for (name, v) in [
            ("marker_side", self.marker_side),
            ("control_hz", self.control_hz),
            ("time_limit_s", self.time_limit_s),
            ("success_position_m", self.success_position_m),
            ("success_heading_deg", self.success_heading_deg),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DockError::invalid(name, "finite and > 0", v));
            }
        }
        for (name, v) in [
            ("marker_height", self.marker_height),
            ("command_latency_s", self.command_latency_s),
            ("exposure_s", self.exposure_s),
            ("blur_sigma", self.blur_sigma),
            ("noise_sigma", self.noise_sigma),
            ("shot_noise", self.shot_noise),
            ("start.min_offset", self.start.min_offset),
            ("start.max_direction", self.start.max_direction),
            ("start.max_heading_error", self.start.max_heading_error),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DockError::invalid(name, "finite and >= 0", v));
            }
        }
        if !(self.start.max_offset >= self.start.min_offset) {
            return Err(DockError::invalid(
                "start.max_offset",
                format!(">= start.min_offset ({})", self.start.min_offset),
                self.start.max_offset,
            ));
        }
        if !(0.0..1.0).contains(&self.drop_rate) {
            return Err(DockError::invalid("drop_rate", "in [0, 1)", self.drop_rate));
        }
        if self.substeps == 0 {
            return Err(DockError::invalid("substeps", "at least 1", 0));
        }
        if !(1..=16).contains(&self.antialias_samples) {
            return Err(DockError::invalid(
                "antialias_samples",
                "in 1..=16",
                self.antialias_samples,
            ));
        }
        Ok(())
    }
}
