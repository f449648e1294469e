//! Ours: curvature steering on a filtered, latency-compensated goal, then fine alignment.
//!
//! 1. Every sighting is moved into the odometry frame at its capture time and filtered
//!    ([`GoalFilter`](crate::method::filter::GoalFilter)); between sightings (dropped frames,
//!    the marker out of view) the goal stays known through odometry.
//! 2. The polar law steers towards the goal as seen from where the robot will be when the
//!    command lands (now + latency).
//! 3. Within `align_radius`: stop, average `align_frames` sightings standing still, and
//!    correct the rest with turn · drive · turn primitives; repeat until the measured error is
//!    under `align_position_tolerance` and `align_heading_tolerance`.

use std::f64::consts::PI;

use crate::command::{Command, Failure, Input, Output, Phase};
use crate::config::DockConfig;
use crate::frames::{Se2, wrap};
use crate::method::common::{Stage, State, integrate};
use crate::method::polar::polar;
use crate::method::primitive::{Plan, Primitive};

/// The correction from a stationary measurement of `T_robot_goal`.
pub fn fine_plan(cfg: &DockConfig, goal: &Se2) -> Plan {
    if goal.distance() < cfg.align_position_tolerance {
        return Plan::new(vec![Primitive::Turn(goal.theta)]);
    }
    let mut a1 = goal.y.atan2(goal.x);
    let mut d = goal.distance();
    if a1.abs() > PI / 2.0 {
        // Behind: back up instead of turning round.
        a1 = wrap(a1 + PI);
        d = -d;
    }
    Plan::new(vec![
        Primitive::Turn(a1),
        Primitive::Drive(d),
        Primitive::Turn(wrap(goal.theta - a1)),
    ])
}

/// One step.
pub fn step(cfg: &DockConfig, mut s: State, input: &Input) -> (State, Output) {
    let now = input.time;
    let out = |command, phase| Output { command, phase };
    if let Some(f) = s.fresh
        && matches!(s.stage, Stage::Start | Stage::Search { .. } | Stage::Track)
    {
        let at_capture = s.odom_at(f.capture_time);
        if s.filter.add(
            at_capture.compose(&f.goal),
            f.range,
            f.ambiguity,
            cfg.filter_window,
        ) {
            s.blind_from = None;
        }
    }
    if matches!(s.stage, Stage::Start | Stage::Search { .. }) {
        match s.search(cfg, now) {
            Some(Ok(c)) => return (s, out(c, Phase::Searching)),
            Some(Err(f)) => return s.finish(Phase::Failed(f)),
            None => s.stage = Stage::Track,
        }
    }
    match &mut s.stage {
        Stage::Track => {
            let Some(goal_odom) = s.filter.estimate() else {
                s.stage = Stage::Start;
                return (s, out(Command::STOP, Phase::Searching));
            };
            if s.fresh.is_none() && s.unseen(now) > cfg.lost_timeout_s {
                let from = *s.blind_from.get_or_insert(s.odom);
                if (s.odom.x - from.x).hypot(s.odom.y - from.y) > cfg.max_blind_m {
                    let f = Failure::MarkerLost {
                        during: "approaching".into(),
                        unseen_s: s.unseen(now),
                    };
                    return s.finish(Phase::Failed(f));
                }
            }
            let predicted = integrate(&s.odom, &s.last_cmd, cfg.latency_s);
            let goal = predicted.inverse().compose(&goal_odom);
            if goal.distance() < cfg.align_radius {
                s.stage = Stage::Measure {
                    since: now,
                    samples: Vec::new(),
                    aligning: true,
                };
                return (s, out(Command::STOP, Phase::Aligning));
            }
            (s, out(polar(cfg, &goal), Phase::Approaching))
        }
        Stage::Measure { .. } => match s.measure(cfg, now, cfg.align_frames) {
            Ok(None) => (s, out(Command::STOP, Phase::Aligning)),
            Ok(Some(goal)) => {
                let (pos, head) = (goal.distance(), goal.theta.abs());
                if pos < cfg.align_position_tolerance && head < cfg.align_heading_tolerance {
                    return s.finish(Phase::Docked);
                }
                if s.attempts >= cfg.align_attempts {
                    // Out of rounds: near enough (twice the tolerances) still docks.
                    if pos < 2.0 * cfg.align_position_tolerance
                        && head < 2.0 * cfg.align_heading_tolerance
                    {
                        return s.finish(Phase::Docked);
                    }
                    let f = Failure::NotConverged {
                        position_error_m: pos,
                        heading_error_deg: head.to_degrees(),
                    };
                    return s.finish(Phase::Failed(f));
                }
                s.attempts += 1;
                let mut plan = fine_plan(cfg, &goal);
                let c = plan.step(cfg, now, &s.odom).unwrap_or(Command::STOP);
                s.stage = Stage::Execute(plan);
                (s, out(c, Phase::Aligning))
            }
            Err(f) => s.finish(Phase::Failed(f)),
        },
        Stage::Execute(plan) => match plan.step(cfg, now, &s.odom) {
            Some(c) => (s, out(c, Phase::Aligning)),
            None => {
                s.stage = Stage::Measure {
                    since: now,
                    samples: Vec::new(),
                    aligning: true,
                };
                (s, out(Command::STOP, Phase::Aligning))
            }
        },
        _ => s.finish(Phase::Failed(Failure::Timeout { elapsed_s: 0.0 })),
    }
}
