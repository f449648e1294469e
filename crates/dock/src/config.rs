//! Controller parameters: one struct, every default documented here and only here.

use serde::{Deserialize, Serialize};

use crate::error::DockError;
use crate::frames::{DockSpec, Mount};

/// Parameters shared by all methods (each uses the ones it needs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DockConfig {
    /// Camera on the robot.
    pub mount: Mount,
    /// The dock marker and the goal.
    pub dock: DockSpec,
    /// Largest forward speed, m/s (default 0.15).
    pub v_max: f64,
    /// Largest turn rate, rad/s (default 1.0).
    pub w_max: f64,
    /// Slowest speed a primitive or the approach commands before stopping, m/s (default
    /// 0.005): below it real motors stall.
    pub v_min: f64,
    /// Slowest turn rate, rad/s (default 0.03).
    pub w_min: f64,
    /// Turn rate while searching, rad/s (default 0.5).
    pub search_rate: f64,
    /// The search's first leg, rad (default 35°): it turns left this far, then right for a
    /// full turn. Navigation leaves the dock near straight ahead, so a marker out of view
    /// lies just beyond the view's edge on one side or the other (within ±62° for the
    /// simulator's starts and 70° view): a sweep finds it within ~100° of turning, where
    /// a search in one direction turns ~300° when it starts the wrong way. 0 searches in
    /// one direction (right).
    pub search_sweep: f64,
    /// The whole docking's time limit, s (default 60).
    pub timeout_s: f64,
    /// Give up when the marker is unseen this long where it is needed, s (default 1.0).
    pub lost_timeout_s: f64,
    /// Stand still this long before measuring, s (default 0.3): commands in flight land and
    /// motion blur goes.
    pub settle_s: f64,
    /// Sightings averaged by a stationary measurement (default 3).
    pub measure_frames: usize,
    /// Open-loop methods: the marker counts as centred within this bearing, rad (default 1.5°).
    pub centre_tolerance: f64,
    /// Polar controller gains: `v = k_rho ρ` (default 0.8 /s), `ω = k_alpha α + k_beta β`
    /// (defaults 2.0 and −0.5; stable for `k_rho > 0`, `k_beta < 0`, `k_alpha > k_rho`).
    pub k_rho: f64,
    /// See `k_rho`.
    pub k_alpha: f64,
    /// See `k_rho`.
    pub k_beta: f64,
    /// Primitive gains: speed per metre left (default 1.5 /s) and turn rate per radian left
    /// (default 2.0 /s).
    pub k_drive: f64,
    /// See `k_drive`.
    pub k_turn: f64,
    /// A drive primitive ends within this distance, m (default 0.5 mm).
    pub drive_tolerance: f64,
    /// A turn primitive ends within this angle, rad (default 0.15°; wider than one control
    /// period at `w_min`, so it cannot hunt).
    pub turn_tolerance: f64,
    /// Curvature: switch from tracking to the final turn within this distance, m (default 8 mm).
    pub curvature_near: f64,
    /// Curvature: final heading tolerance, rad (default 1°).
    pub curvature_heading_tolerance: f64,
    /// Best: stop approaching and start aligning within this distance, m (default 60 mm: the
    /// polar law's last centimetres crawl at `k_rho`·ρ and were a third of a docking's images,
    /// where one turn · drive · turn round covers them blind).
    pub align_radius: f64,
    /// Best: docked when the measured goal is this close, m (default 4 mm; each correction
    /// round costs seconds of turning, and the residual after one round is ~1-2 mm) ...
    pub align_position_tolerance: f64,
    /// ... and the heading this close, rad (default 0.5°).
    pub align_heading_tolerance: f64,
    /// Best: alignment rounds (measure, correct) before giving up (default 6); after them,
    /// twice the tolerances still counts as docked.
    pub align_attempts: u32,
    /// Best: sightings averaged while aligning (default 3).
    pub align_frames: usize,
    /// Best: how far it drives on its filtered goal with the marker out of view, m (default 0.3).
    pub max_blind_m: f64,
    /// Best: sightings in the goal filter's window (default 6).
    pub filter_window: usize,
    /// Best: while approaching, read an image every this many seconds (default 0.3 s, one
    /// in three at 10 Hz; 0 reads every one). The goal is filtered in the odometry frame,
    /// so between images it stays known, and the approach only has to end within
    /// `align_radius`: the alignment reads its own images standing still. Images cost most
    /// of a docking's CPU: on 100 runs of seed 1, every image gave a mean error of 1.29 mm
    /// (max 3.9) with 39 approach images, one in three 1.28 mm (4.3) with 14, one in five
    /// 1.40 mm (5.5) with 9; all docked.
    pub approach_frame_period_s: f64,
    /// Best: command latency to predict over, s (default 0.05; 0 disables prediction).
    pub latency_s: f64,
}

impl Default for DockConfig {
    fn default() -> Self {
        DockConfig {
            mount: Mount::default(),
            dock: DockSpec::default(),
            v_max: 0.15,
            w_max: 1.0,
            v_min: 0.005,
            w_min: 0.03,
            search_rate: 0.5,
            search_sweep: 35f64.to_radians(),
            timeout_s: 60.0,
            lost_timeout_s: 1.0,
            settle_s: 0.3,
            measure_frames: 3,
            centre_tolerance: 1.5f64.to_radians(),
            k_rho: 0.8,
            k_alpha: 2.0,
            k_beta: -0.5,
            k_drive: 1.5,
            k_turn: 2.0,
            drive_tolerance: 0.0005,
            turn_tolerance: 0.15f64.to_radians(),
            curvature_near: 0.008,
            curvature_heading_tolerance: 1.0f64.to_radians(),
            align_radius: 0.06,
            align_position_tolerance: 0.004,
            align_heading_tolerance: 0.5f64.to_radians(),
            align_attempts: 6,
            align_frames: 3,
            max_blind_m: 0.3,
            filter_window: 6,
            approach_frame_period_s: 0.3,
            latency_s: 0.05,
        }
    }
}

impl DockConfig {
    /// Checks every number once (NaN fails every check).
    pub fn validate(&self) -> Result<(), DockError> {
        let positive = [
            ("v_max", self.v_max),
            ("w_max", self.w_max),
            ("search_rate", self.search_rate),
            ("timeout_s", self.timeout_s),
            ("lost_timeout_s", self.lost_timeout_s),
            ("centre_tolerance", self.centre_tolerance),
            ("k_rho", self.k_rho),
            ("k_drive", self.k_drive),
            ("k_turn", self.k_turn),
            ("drive_tolerance", self.drive_tolerance),
            ("turn_tolerance", self.turn_tolerance),
            ("curvature_near", self.curvature_near),
            (
                "curvature_heading_tolerance",
                self.curvature_heading_tolerance,
            ),
            ("align_radius", self.align_radius),
            ("align_position_tolerance", self.align_position_tolerance),
            ("align_heading_tolerance", self.align_heading_tolerance),
            ("dock.marker_side", self.dock.marker_side),
            ("dock.standoff", self.dock.standoff),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(DockError::invalid(name, "finite and > 0", v));
            }
        }
        let non_negative = [
            ("v_min", self.v_min),
            ("w_min", self.w_min),
            ("settle_s", self.settle_s),
            ("search_sweep", self.search_sweep),
            ("max_blind_m", self.max_blind_m),
            ("latency_s", self.latency_s),
            ("k_alpha", self.k_alpha),
            ("approach_frame_period_s", self.approach_frame_period_s),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DockError::invalid(name, "finite and >= 0", v));
            }
        }
        if !(self.k_beta.is_finite() && self.k_beta <= 0.0) {
            return Err(DockError::invalid("k_beta", "finite and <= 0", self.k_beta));
        }
        for (name, v) in [
            ("measure_frames", self.measure_frames),
            ("align_frames", self.align_frames),
            ("filter_window", self.filter_window),
        ] {
            if v == 0 {
                return Err(DockError::invalid(name, "at least 1", v));
            }
        }
        let m = &self.mount;
        for (name, v) in [
            ("mount.height", m.height),
            ("mount.forward", m.forward),
            ("mount.left", m.left),
            ("mount.tilt", m.tilt),
            ("mount.yaw", m.yaw),
        ] {
            if !v.is_finite() {
                return Err(DockError::invalid(name, "finite", v));
            }
        }
        Ok(())
    }
}
