//! The seed's method 3: every frame, the goal is measured again and the polar law steers
//! towards it; near the goal a final turn on the marker sets the heading. No odometry, no
//! filtering: a dropped frame repeats the last command, an image without the marker stops
//! the robot until the marker is back (or `lost_timeout_s` passes).

use crate::command::{Command, Failure, Input, Output, Phase};
use crate::config::DockConfig;
use crate::method::common::{Stage, State, clamp_with_floor};
use crate::method::polar::polar;

/// One step.
pub fn step(cfg: &DockConfig, mut s: State, input: &Input) -> (State, Output) {
    let now = input.time;
    let out = |command, phase| Output { command, phase };
    if matches!(s.stage, Stage::Start | Stage::Search { .. }) {
        match s.search(cfg, now) {
            Some(Ok(c)) => return (s, out(c, Phase::Searching)),
            Some(Err(f)) => return s.finish(Phase::Failed(f)),
            None => s.stage = Stage::Track,
        }
    }
    let final_turn = matches!(s.stage, Stage::FinalTurn);
    let phase = if final_turn {
        Phase::Aligning
    } else {
        Phase::Approaching
    };
    let Some(f) = s.fresh else {
        let unseen = s.unseen(now);
        if unseen > cfg.lost_timeout_s {
            let during = if final_turn {
                "aligning"
            } else {
                "approaching"
            };
            let f = Failure::MarkerLost {
                during: during.into(),
                unseen_s: unseen,
            };
            return s.finish(Phase::Failed(f));
        }
        let hold = if s.frame_arrived {
            Command::STOP
        } else {
            s.last_cmd
        };
        return (s, out(hold, phase));
    };
    if !final_turn && f.goal.distance() < cfg.curvature_near {
        s.stage = Stage::FinalTurn;
    }
    if matches!(s.stage, Stage::FinalTurn) {
        let e = f.goal.theta;
        if e.abs() < cfg.curvature_heading_tolerance {
            return s.finish(Phase::Docked);
        }
        let w = clamp_with_floor(cfg.k_turn * e, cfg.w_min, cfg.w_max);
        return (s, out(Command { v: 0.0, w }, Phase::Aligning));
    }
    (s, out(polar(cfg, &f.goal), Phase::Approaching))
}
