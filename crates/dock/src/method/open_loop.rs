//! The seed's methods 1 and 2: stop, centre the marker, measure the goal once (averaging a
//! few stationary frames), then drive a plan of primitives on odometry without looking again.

use std::f64::consts::FRAC_PI_2;

use crate::command::{Command, Failure, Input, Output, Phase};
use crate::config::DockConfig;
use crate::frames::{Se2, wrap};
use crate::method::Method;
use crate::method::common::{Stage, State, clamp_with_floor};
use crate::method::primitive::{Plan, Primitive};

/// Method 1: turn towards the goal, drive the straight line, turn to the final heading.
pub fn straight_plan(goal: &Se2) -> Plan {
    let a1 = goal.y.atan2(goal.x);
    Plan::new(vec![
        Primitive::Turn(a1),
        Primitive::Drive(goal.distance()),
        Primitive::Turn(wrap(goal.theta - a1)),
    ])
}

/// Method 2: the two legs of the right triangle whose hypotenuse is the line to the goal:
/// turn to the goal's heading, drive forward (X) to the goal's depth, turn 90°, drive
/// backwards (Y) onto the goal, turn back.
pub fn manhattan_plan(goal: &Se2) -> Plan {
    let robot_in_goal = goal.inverse();
    let (rx, ry) = (robot_in_goal.x, robot_in_goal.y);
    let side = if ry >= 0.0 { 1.0 } else { -1.0 };
    Plan::new(vec![
        Primitive::Turn(goal.theta),
        Primitive::Drive(-rx),
        Primitive::Turn(side * FRAC_PI_2),
        Primitive::Drive(-ry.abs()),
        Primitive::Turn(-side * FRAC_PI_2),
    ])
}

/// One step of `straight` or `manhattan`.
pub fn step(method: Method, cfg: &DockConfig, mut s: State, input: &Input) -> (State, Output) {
    let now = input.time;
    let out = |command, phase| Output { command, phase };
    if matches!(s.stage, Stage::Start | Stage::Search { .. }) {
        match s.search(cfg, now) {
            Some(Ok(c)) => return (s, out(c, Phase::Searching)),
            Some(Err(f)) => return s.finish(Phase::Failed(f)),
            None => s.stage = Stage::Centre,
        }
    }
    match &mut s.stage {
        Stage::Centre => {
            if let Some(f) = s.fresh {
                if f.bearing.abs() < cfg.centre_tolerance {
                    s.stage = Stage::Measure {
                        since: now,
                        samples: Vec::new(),
                        aligning: false,
                    };
                    return (s, out(Command::STOP, Phase::Approaching));
                }
                // Gain 1/s: stable with a frame of delay plus the command latency.
                let w = clamp_with_floor(f.bearing, cfg.w_min, 0.5 * cfg.w_max);
                return (s, out(Command { v: 0.0, w }, Phase::Approaching));
            }
            let unseen = s.unseen(now);
            if unseen > cfg.lost_timeout_s {
                let f = Failure::MarkerLost {
                    during: "centring".into(),
                    unseen_s: unseen,
                };
                return s.finish(Phase::Failed(f));
            }
            let hold = s.last_cmd;
            (s, out(hold, Phase::Approaching))
        }
        Stage::Measure { .. } => match s.measure(cfg, now, cfg.measure_frames) {
            Ok(None) => (s, out(Command::STOP, Phase::Approaching)),
            Ok(Some(goal)) => {
                let mut plan = match method {
                    Method::Manhattan => manhattan_plan(&goal),
                    _ => straight_plan(&goal),
                };
                let c = plan.step(cfg, now, &s.odom).unwrap_or(Command::STOP);
                s.stage = Stage::Execute(plan);
                (s, out(c, Phase::Approaching))
            }
            Err(f) => s.finish(Phase::Failed(f)),
        },
        Stage::Execute(plan) => match plan.step(cfg, now, &s.odom) {
            Some(c) => (s, out(c, Phase::Approaching)),
            None => s.finish(Phase::Docked),
        },
        _ => s.finish(Phase::Failed(Failure::Timeout { elapsed_s: 0.0 })),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::common::integrate;

    /// Executes a plan on a perfect base with perfect odometry.
    fn execute(mut plan: Plan) -> Se2 {
        let cfg = DockConfig::default();
        let mut robot = Se2::identity();
        let mut t = 0.0;
        while let Some(c) = plan.step(&cfg, t, &robot) {
            robot = integrate(&robot, &c, 0.01);
            t += 0.01;
            assert!(t < 100.0);
        }
        robot
    }

    #[test]
    fn plans_reach_the_goal_on_a_perfect_base() {
        for goal in [
            Se2::new(0.5, 0.2, 2.9),
            Se2::new(0.6, -0.25, -2.8),
            Se2::new(0.45, 0.0, 3.1),
        ] {
            for plan in [straight_plan(&goal), manhattan_plan(&goal)] {
                let end = execute(plan);
                let e = end.inverse().compose(&goal);
                // The turn tolerance (0.15°) over a 0.6 m leg leaves up to ~2 mm.
                assert!(e.distance() < 4e-3, "{goal:?}: {e:?}");
                assert!(e.theta.abs() < 0.006, "{goal:?}: {e:?}");
            }
        }
    }
}
