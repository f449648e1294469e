//! Localizer parameters. `Default` is the only place defaults live; every field states its
//! unit and what it trades off.

use serde::{Deserialize, Serialize};
use tagtrail_detect::DetectConfig;

use crate::LocalizeError;

/// Robust camera pose from the arena markers of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArenaPoseConfig {
    /// A marker is an inlier of a hypothesis when the RMS of its four corners is below this,
    /// pixels (default 4: loose, hypotheses come from single markers).
    pub hypothesis_inlier_px: f64,
    /// After refining on all inliers, markers whose corner RMS exceeds this are dropped and the
    /// pose re-refined, pixels (default 1.5; clean corners reproject to ≈0.1 px).
    pub final_inlier_px: f64,
    /// Most markers used to seed hypotheses (the largest in the image), default 12.
    pub max_hypotheses: usize,
    /// Look for arena markers the detector missed (rejected quads where the pose projects a
    /// marker) and add them (default true).
    pub recover_missing: bool,
    /// A recovered quad's corners must lie within this fraction of the projected marker side
    /// of the projected corners (default 0.08).
    pub recover_tolerance: f64,
}

impl Default for ArenaPoseConfig {
    fn default() -> Self {
        ArenaPoseConfig {
            hypothesis_inlier_px: 4.0,
            final_inlier_px: 1.5,
            max_hypotheses: 12,
            recover_missing: true,
            recover_tolerance: 0.08,
        }
    }
}

/// When a frame's result is flagged `low_confidence` instead of `ok`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConfidenceConfig {
    /// Fewest arena markers behind the camera pose for `ok` (default 3; one marker alone gives a
    /// pose but a poor one away from it).
    pub min_arena_markers: usize,
    /// Largest arena corner RMS for `ok`, pixels (default 1.0).
    pub max_arena_rms_px: f64,
    /// Largest robot corner RMS for `ok`, pixels (default 1.0).
    pub max_robot_rms_px: f64,
    /// Largest position uncertainty (1σ, major axis) for `ok`, metres (default 0.01).
    pub max_sigma_m: f64,
}

impl Default for ConfidenceConfig {
    fn default() -> Self {
        ConfidenceConfig {
            min_arena_markers: 3,
            max_arena_rms_px: 1.0,
            max_robot_rms_px: 1.0,
            max_sigma_m: 0.01,
        }
    }
}

/// A fixed camera: one pose per still period, from many frames, re-checked every frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FixedCameraConfig {
    /// Frames whose arena corners are pooled for the pose of a still period (default 60).
    pub pool_frames: usize,
    /// A frame disagrees with the period's pose when its arena corners reproject with an RMS
    /// above this, pixels (default 1.0) and above 3x their RMS under their own pose.
    pub motion_px: f64,
    /// Consecutive disagreeing frames that mean the camera moved (default 3; fewer is a
    /// glitch, e.g. a hand over the strip).
    pub motion_frames: usize,
}

impl Default for FixedCameraConfig {
    fn default() -> Self {
        FixedCameraConfig {
            pool_frames: 60,
            motion_px: 1.0,
            motion_frames: 3,
        }
    }
}

/// Constant-velocity Kalman filter with a Rauch-Tung-Striebel backward pass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SmoothConfig {
    /// White acceleration noise density of the position, m²/s³ (default 0.05: a line
    /// follower's turns).
    pub position_q: f64,
    /// White angular acceleration noise density of the heading, rad²/s³ (default 5).
    pub heading_q: f64,
    /// Floor of the measurement standard deviation of the position, metres (default 0.0005).
    pub min_position_sigma: f64,
    /// Floor of the measurement standard deviation of the heading, radians (default 0.002).
    pub min_heading_sigma: f64,
    /// A gap without measurements longer than this starts a new track, seconds (default 1).
    pub max_gap_s: f64,
}

impl Default for SmoothConfig {
    fn default() -> Self {
        SmoothConfig {
            position_q: 0.05,
            heading_q: 5.0,
            min_position_sigma: 0.0005,
            min_heading_sigma: 0.002,
            max_gap_s: 1.0,
        }
    }
}

/// Everything the localizer needs besides the layout and the camera.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalizeConfig {
    /// Marker detector (default: the `standard` preset).
    pub detect: DetectConfig,
    /// Camera pose from the arena markers.
    pub arena: ArenaPoseConfig,
    /// Status thresholds.
    pub confidence: ConfidenceConfig,
    /// `Some`: the camera is declared fixed (tripod).
    pub fixed_camera: Option<FixedCameraConfig>,
    /// `Some`: smooth the robot track (raw values are kept).
    pub smooth: Option<SmoothConfig>,
    /// Frames detected together on the thread pool; memory holds about four batches
    /// (default 0 = twice the pool's threads).
    pub batch: usize,
}

fn check(
    ok: bool,
    field: &'static str,
    expected: &'static str,
    value: f64,
) -> Result<(), LocalizeError> {
    if ok {
        Ok(())
    } else {
        Err(LocalizeError::InvalidConfig {
            field,
            expected,
            value: value.to_string(),
        })
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), LocalizeError> {
    check(v.is_finite() && v > 0.0, field, "finite and > 0", v)
}

impl LocalizeConfig {
    /// Checks every field once, before a run.
    pub fn validate(&self) -> Result<(), LocalizeError> {
        self.detect.validate()?;
        let a = &self.arena;
        positive("arena.hypothesis_inlier_px", a.hypothesis_inlier_px)?;
        positive("arena.final_inlier_px", a.final_inlier_px)?;
        positive("arena.recover_tolerance", a.recover_tolerance)?;
        check(
            a.max_hypotheses >= 1,
            "arena.max_hypotheses",
            "at least 1",
            a.max_hypotheses as f64,
        )?;
        let c = &self.confidence;
        check(
            c.min_arena_markers >= 1,
            "confidence.min_arena_markers",
            "at least 1",
            0.0,
        )?;
        positive("confidence.max_arena_rms_px", c.max_arena_rms_px)?;
        positive("confidence.max_robot_rms_px", c.max_robot_rms_px)?;
        positive("confidence.max_sigma_m", c.max_sigma_m)?;
        if let Some(f) = &self.fixed_camera {
            check(
                f.pool_frames >= 1,
                "fixed_camera.pool_frames",
                "at least 1",
                0.0,
            )?;
            check(
                f.motion_frames >= 1,
                "fixed_camera.motion_frames",
                "at least 1",
                0.0,
            )?;
            positive("fixed_camera.motion_px", f.motion_px)?;
        }
        if let Some(s) = &self.smooth {
            positive("smooth.position_q", s.position_q)?;
            positive("smooth.heading_q", s.heading_q)?;
            positive("smooth.min_position_sigma", s.min_position_sigma)?;
            positive("smooth.min_heading_sigma", s.min_heading_sigma)?;
            positive("smooth.max_gap_s", s.max_gap_s)?;
        }
        Ok(())
    }
}
