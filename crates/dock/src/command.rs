//! What a docking controller reads each step and what it answers.

use serde::{Deserialize, Serialize};

use crate::frames::Se2;
use crate::perception::FrameResult;

/// A velocity command for a differential-drive base.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Command {
    /// Forward speed, m/s.
    pub v: f64,
    /// Turn rate, rad/s (positive turns left).
    pub w: f64,
}

impl Command {
    /// Standing still.
    pub const STOP: Command = Command { v: 0.0, w: 0.0 };
}

/// Why a docking ended without docking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Failure {
    /// The dock marker was never seen during the search (other marker ids seen are listed:
    /// a wrong configured id shows up here).
    MarkerNotFound {
        /// Seconds searched.
        searched_s: f64,
        /// Other ids of the dictionary seen meanwhile.
        other_ids: Vec<usize>,
    },
    /// The marker left the view and did not come back in time.
    MarkerLost {
        /// What the controller was doing.
        during: String,
        /// Seconds without a sighting.
        unseen_s: f64,
    },
    /// The overall time limit passed.
    Timeout {
        /// Seconds since the first step.
        elapsed_s: f64,
    },
    /// Alignment attempts were used up without reaching the tolerance.
    NotConverged {
        /// Remaining distance to the goal as last measured, metres.
        position_error_m: f64,
        /// Remaining heading error as last measured, degrees.
        heading_error_deg: f64,
    },
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::MarkerNotFound {
                searched_s,
                other_ids,
            } => {
                write!(f, "dock marker not found after {searched_s:.1} s of search")?;
                if !other_ids.is_empty() {
                    write!(
                        f,
                        " (other marker ids seen: {other_ids:?}: wrong id configured?)"
                    )?;
                }
                Ok(())
            }
            Failure::MarkerLost { during, unseen_s } => {
                write!(f, "marker lost while {during} (unseen for {unseen_s:.1} s)")
            }
            Failure::Timeout { elapsed_s } => {
                write!(f, "time limit reached after {elapsed_s:.1} s")
            }
            Failure::NotConverged {
                position_error_m,
                heading_error_deg,
            } => write!(
                f,
                "alignment did not converge: {:.1} mm, {heading_error_deg:.2} deg left",
                position_error_m * 1000.0
            ),
        }
    }
}

/// Where the docking stands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Looking for the marker (turning in place).
    Searching,
    /// Moving towards the goal.
    Approaching,
    /// Near the goal, correcting the last millimetres and degrees.
    Aligning,
    /// At the goal: stopped for good.
    Docked,
    /// Gave up: stopped for good.
    Failed(Failure),
}

impl Phase {
    /// Docked or failed: the controller will only answer [`Command::STOP`] from now on.
    pub fn is_final(&self) -> bool {
        matches!(self, Phase::Docked | Phase::Failed(_))
    }

    /// Short name (`searching`, …, `failed`).
    pub fn name(&self) -> &'static str {
        match self {
            Phase::Searching => "searching",
            Phase::Approaching => "approaching",
            Phase::Aligning => "aligning",
            Phase::Docked => "docked",
            Phase::Failed(_) => "failed",
        }
    }
}

/// One step's input.
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    /// Now, seconds (any monotonic clock; frames' capture times use the same clock).
    pub time: f64,
    /// `T_odom_robot` from wheel odometry now, when the robot has it; without it the
    /// controller integrates its own commands.
    pub odometry: Option<Se2>,
    /// The result of an image that arrived since the last step, if any.
    pub frame: Option<FrameResult>,
}

/// One step's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// What to send to the base.
    pub command: Command,
    /// The state after this step.
    pub phase: Phase,
}
