//! The docking methods as pure functions: `step(method, config, state, input) → (state, output)`.
//!
//! - `control`: SLAM only: trusts navigation, does nothing (the seed's control method).
//! - `straight` (seed method 1): stop, centre the marker, measure, turn · drive · turn.
//! - `manhattan` (seed method 2): stop, centre, measure, then two perpendicular legs: forward
//!   to the goal's depth, 90° turn, backwards onto the goal, and the final turn.
//! - `curvature` (seed method 3): re-observe every frame and steer with a polar-coordinates
//!   controller, slowing on approach; a final turn on the marker.
//! - `best`: curvature on a goal filtered over frames in the odometry frame (latency-
//!   compensated, survives dropped frames and the marker leaving the view), then stationary
//!   measure-and-correct rounds until millimetres and tenths of a degree are left.
//!
//! Shared pieces: [`common`] (search, measurement, timeouts, odometry), [`primitive`]
//! (turn/drive on odometry), [`polar`] (the steering law), [`filter`] (the goal filter).

use serde::{Deserialize, Serialize};

use crate::command::{Command, Failure, Input, Output, Phase};
use crate::config::DockConfig;
use crate::error::DockError;

pub mod best;
pub mod common;
pub mod curvature;
pub mod filter;
pub mod open_loop;
pub mod polar;
pub mod primitive;

pub use common::State;

/// A docking method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// SLAM only, no marker correction.
    Control,
    /// Seed method 1.
    Straight,
    /// Seed method 2.
    Manhattan,
    /// Seed method 3.
    Curvature,
    /// Ours.
    Best,
}

impl Method {
    /// All methods, control first.
    pub const ALL: [Method; 5] = [
        Method::Control,
        Method::Straight,
        Method::Manhattan,
        Method::Curvature,
        Method::Best,
    ];

    /// The method's name.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Control => "control",
            Method::Straight => "straight",
            Method::Manhattan => "manhattan",
            Method::Curvature => "curvature",
            Method::Best => "best",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = DockError;
    fn from_str(s: &str) -> Result<Self, DockError> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| DockError::UnknownMethod(s.to_string()))
    }
}

/// One control step of `method`: the new state and what to do. Pure: the same state and
/// input give the same answer. Once the phase is final, the answer is always a stop.
pub fn step(method: Method, cfg: &DockConfig, state: State, input: &Input) -> (State, Output) {
    let mut s = state;
    if let Some(done) = s.final_phase() {
        return (s, stop(done));
    }
    s.observe(cfg, input);
    if s.elapsed(input.time) > cfg.timeout_s {
        let f = Failure::Timeout {
            elapsed_s: s.elapsed(input.time),
        };
        return s.finish(Phase::Failed(f));
    }
    let (s, out) = match method {
        Method::Control => s.finish(Phase::Docked),
        Method::Straight | Method::Manhattan => open_loop::step(method, cfg, s, input),
        Method::Curvature => curvature::step(cfg, s, input),
        Method::Best => best::step(cfg, s, input),
    };
    let mut s = s;
    s.sent(input.time, out.command);
    (s, out)
}

fn stop(phase: Phase) -> Output {
    Output {
        command: Command::STOP,
        phase,
    }
}

/// A robot-loop wrapper holding the state: feed [`Input`]s, send the commands.
#[derive(Debug, Clone)]
pub struct Docker {
    method: Method,
    config: DockConfig,
    state: State,
    phase: Phase,
}

impl Docker {
    /// A docker for `method`; the config is validated once here.
    pub fn new(method: Method, config: DockConfig) -> Result<Self, DockError> {
        config.validate()?;
        Ok(Docker {
            method,
            config,
            state: State::default(),
            phase: Phase::Searching,
        })
    }

    /// One step: call it at the control rate with the newest odometry and any new image's
    /// result.
    pub fn step(&mut self, input: &Input) -> Output {
        let state = std::mem::take(&mut self.state);
        let (state, out) = step(self.method, &self.config, state, input);
        self.state = state;
        self.phase = out.phase.clone();
        out
    }

    /// Whether the next image (exposed at `time`) will be read: `false` while the method
    /// drives primitives blind or settles, and for `control`; `best`, approaching, reads an
    /// image `approach_frame_period_s` after the last it read, and a `true` answer counts
    /// as read (ask once per image that arrived). A robot may skip processing the others; the
    /// simulator does not render them (no pixel of them would be used).
    pub fn wants_frame(&mut self, time: f64) -> bool {
        match self.method {
            Method::Control => false,
            Method::Best => best::wants_frame(&self.config, &mut self.state, time),
            _ => self.state.wants_frame(&self.config, time),
        }
    }

    /// The phase after the last step.
    pub fn phase(&self) -> &Phase {
        &self.phase
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The configuration.
    pub fn config(&self) -> &DockConfig {
        &self.config
    }
}
