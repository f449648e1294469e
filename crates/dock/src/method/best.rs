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
//!
//! Two things make the alignment robust:
//!
//! - **The heading's gain is measured, not assumed.** Seen nearly face on, the marker's
//!   normal is poorly conditioned and its estimate is biased away from face-on: in the
//!   simulator the measured goal heading is about twice the true one within ±0.6° (with only
//!   ~0.03° of noise), so correcting by the measured heading overshoots by as much as it
//!   corrects and the rounds settle into a ±0.5° limit cycle that never passes the 0.5°
//!   check. Each round records the odometry heading and the measured goal heading; two
//!   rounds a small turn apart (odometry is exact to ~1 % over a few degrees) give the
//!   measurement's local gain (a secant step), and the correction turns by the measured
//!   heading divided by it. The normal's error moves the goal sideways (it lies `standoff`
//!   out along the normal), so the correction rotates the goal about the marker, whose
//!   position is well measured; and near face on (within `FACE_ON`) a heading out of
//!   tolerance is corrected alone first, by a plain turn, before the position.
//! - **The marker leaving the view is not the end.** The approach may end within
//!   `align_radius` but tens of degrees off, the marker outside the view. The goal stays
//!   known in the odometry frame (the approach filter's, then each measurement's), so a
//!   measurement that sees nothing for `lost_timeout_s` is followed by a correction planned
//!   on odometry alone (which turns the marker back into view), up to `MAX_BLIND_ROUNDS` in
//!   a row.

use std::f64::consts::PI;

use crate::command::{Command, Failure, Input, Output, Phase};
use crate::config::DockConfig;
use crate::frames::{Se2, wrap};
use crate::method::common::{Stage, State, integrate};
use crate::method::polar::polar;
use crate::method::primitive::{Plan, Primitive};

/// Corrections in a row planned on odometry alone (the marker out of view) before the
/// marker counts as lost.
const MAX_BLIND_ROUNDS: u32 = 2;
/// Smallest odometry turn between two measurements that estimates the heading gain, rad
/// (ten times the averaged measurement's noise).
const GAIN_MIN_TURN: f64 = 0.3 * PI / 180.0;
/// Largest turning in all between two measurements for that, rad: odometry's heading drift
/// grows with the angle turned (slip, track error).
const GAIN_MAX_TURNED: f64 = 5.0 * PI / 180.0;
/// Within this measured heading the marker is seen nearly face on and the heading's
/// reading departs from the truth by a gain (twice it within ±0.6° in the simulator), rad.
const FACE_ON: f64 = 2.0 * PI / 180.0;
/// Within this measured distance a heading out of tolerance but near face on is corrected
/// alone first, m: nearer, its error is most of what moves the measured position.
const HEADING_FIRST_RADIUS: f64 = 0.012;
/// Largest drive between two measurements that estimates the heading gain, m: farther, the
/// view changes by more than the heading (the first round may drive up to `align_radius`).
const GAIN_MAX_DRIVE: f64 = 0.012;
/// A stationary measurement whose first sighting is farther than this many position
/// tolerances from the goal takes that sighting alone.
const FAR_ALIGN: f64 = 3.0;
/// Gains outside this range are taken for noise (a gain near 0 would turn without bound).
const GAIN_RANGE: std::ops::RangeInclusive<f64> = 0.5..=3.0;

/// `T_robot_goal` with the marker's normal turned by `d` radians about the marker.
fn turn_normal(cfg: &DockConfig, goal: &Se2, d: f64) -> Se2 {
    let t_dock_goal = cfg.dock.t_dock_goal();
    let dock = goal.compose(&t_dock_goal.inverse());
    Se2::new(dock.x, dock.y, dock.theta + d).compose(&t_dock_goal)
}

/// The turning a plan puts between two measurements, as the heading's gain sees it, radians:
/// its total turn, or infinite (no gain measured) when it also drives more than
/// `GAIN_MAX_DRIVE`.
fn turn_for_gain(plan: &Plan) -> f64 {
    let (mut turn, mut drive) = (0.0, 0.0);
    for p in &plan.steps {
        match p {
            Primitive::Turn(a) => turn += a.abs(),
            Primitive::Drive(d) => drive += d.abs(),
        }
    }
    if drive > GAIN_MAX_DRIVE {
        f64::INFINITY
    } else {
        turn
    }
}

/// The stationary measurement `goal` (`T_robot_goal`) corrected for the measured heading's
/// gain, which it also updates from the previous measurement.
fn correct_heading(s: &mut State, cfg: &DockConfig, goal: &Se2) -> Se2 {
    if let Some((theta0, m0, turned_between)) = s.align_last {
        let dtheta = wrap(s.odom.theta - theta0);
        if dtheta.abs() >= GAIN_MIN_TURN && turned_between <= GAIN_MAX_TURNED {
            let gain = -wrap(goal.theta - m0) / dtheta;
            if GAIN_RANGE.contains(&gain) {
                s.heading_gain = Some(gain);
            }
        }
    }
    let gain = s.heading_gain.unwrap_or(1.0);
    turn_normal(cfg, goal, goal.theta / gain - goal.theta)
}

/// Starts a stationary measurement.
fn measure_next(s: &mut State, now: f64) {
    s.stage = Stage::Measure {
        since: now,
        samples: Vec::new(),
        aligning: true,
    };
}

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

/// Whether an image exposed at `now` is read: as every method while searching and aligning;
/// while approaching, one exposed at least `approach_frame_period_s` after the last one
/// read (an image asked about late still counts; a camera faster than the control loop
/// still gives one per period).
pub(crate) fn wants_frame(cfg: &DockConfig, s: &mut State, now: f64) -> bool {
    let period = cfg.approach_frame_period_s;
    match s.stage {
        Stage::Track if s.done.is_none() && period > 0.0 => {
            // A millionth of a period absorbs the clock's rounding.
            if s.approach_last
                .is_some_and(|t| now - t < period * (1.0 - 1e-6))
            {
                return false;
            }
            s.approach_last = Some(now);
            true
        }
        _ => s.wants_frame(cfg, now),
    }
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
                s.align_goal_odom = Some(goal_odom);
                s.align_last = None;
                s.heading_gain = None;
                s.blind_rounds = 0;
                measure_next(&mut s, now);
                return (s, out(Command::STOP, Phase::Aligning));
            }
            (s, out(polar(cfg, &goal), Phase::Approaching))
        }
        Stage::Measure { .. } => match s.measure_until(cfg, now, &|samples| {
            // A first sighting well outside the tolerance is followed by a correction
            // whatever the average says: it plans that correction alone (its noise, a
            // fraction of a millimetre, is below what the correction itself leaves).
            let far = samples[0].distance() > FAR_ALIGN * cfg.align_position_tolerance;
            if far { 1 } else { cfg.align_frames }
        }) {
            Ok(None) => (s, out(Command::STOP, Phase::Aligning)),
            Ok(Some(measured)) => {
                let goal = correct_heading(&mut s, cfg, &measured);
                s.align_goal_odom = Some(s.odom.compose(&goal));
                s.blind_rounds = 0;
                // Docked only when the measurement agrees with its gain-corrected reading.
                let pos = goal.distance().max(measured.distance());
                let head = goal.theta.abs().max(measured.theta.abs());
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
                // Near face on, the measured heading's error moves the measured position too
                // (the goal lies `standoff` out along the normal): settle the heading alone
                // first, which also measures its gain on a clean turn.
                let heading_first = goal.distance() < HEADING_FIRST_RADIUS
                    && (cfg.align_heading_tolerance..FACE_ON).contains(&goal.theta.abs());
                let mut plan = if heading_first {
                    Plan::new(vec![Primitive::Turn(goal.theta)])
                } else {
                    fine_plan(cfg, &goal)
                };
                s.align_last = Some((s.odom.theta, measured.theta, turn_for_gain(&plan)));
                let c = plan.step(cfg, now, &s.odom).unwrap_or(Command::STOP);
                s.stage = Stage::Execute(plan);
                (s, out(c, Phase::Aligning))
            }
            Err(f) => match s.align_goal_odom {
                // Out of view: correct on the goal known in the odometry frame, which turns
                // the marker back into view.
                Some(goal_odom)
                    if s.blind_rounds < MAX_BLIND_ROUNDS && s.attempts < cfg.align_attempts =>
                {
                    s.blind_rounds += 1;
                    s.attempts += 1;
                    s.align_last = None;
                    let mut plan = fine_plan(cfg, &s.odom.inverse().compose(&goal_odom));
                    let c = plan.step(cfg, now, &s.odom).unwrap_or(Command::STOP);
                    s.stage = Stage::Execute(plan);
                    (s, out(c, Phase::Aligning))
                }
                _ => s.finish(Phase::Failed(f)),
            },
        },
        Stage::Execute(plan) => match plan.step(cfg, now, &s.odom) {
            Some(c) => (s, out(c, Phase::Aligning)),
            None => {
                measure_next(&mut s, now);
                (s, out(Command::STOP, Phase::Aligning))
            }
        },
        _ => s.finish(Phase::Failed(Failure::Timeout { elapsed_s: 0.0 })),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::common::Sighting;

    /// Measuring while aligning, with one sighting of `goal` (`T_robot_goal`) arrived.
    fn measuring(goal: Se2) -> State {
        State {
            start: Some(0.0),
            stage: Stage::Measure {
                since: 0.0,
                samples: Vec::new(),
                aligning: true,
            },
            fresh: Some(Sighting {
                capture_time: 1.0,
                goal,
                range: 0.3,
                bearing: 0.0,
                ambiguity: 10.0,
            }),
            last_seen: Some(1.0),
            ..State::default()
        }
    }

    #[test]
    fn an_approach_reads_an_image_a_period_after_the_last() {
        let cfg = DockConfig::default();
        let p = cfg.approach_frame_period_s;
        let mut s = State {
            start: Some(0.0),
            last_time: Some(1.0),
            stage: Stage::Track,
            ..State::default()
        };
        // The first is read, then none until a period has passed.
        assert!(wants_frame(&cfg, &mut s, 1.0));
        assert!(!wants_frame(&cfg, &mut s, 1.0 + 0.5 * p));
        assert!(!wants_frame(&cfg, &mut s, 1.0 + 0.99 * p));
        assert!(wants_frame(&cfg, &mut s, 1.0 + p));
        // Asked late (exposed before the last control step), it still counts.
        s.last_time = Some(3.0);
        assert!(wants_frame(&cfg, &mut s, 2.0));
        // Period 0 reads every image; out of the approach, the shared rule decides.
        let every = DockConfig {
            approach_frame_period_s: 0.0,
            ..cfg.clone()
        };
        assert!(wants_frame(&every, &mut s, 2.01));
        assert!(wants_frame(&every, &mut s, 2.02));
        s.stage = Stage::Execute(Plan::new(vec![Primitive::Turn(0.1)]));
        assert!(!wants_frame(&cfg, &mut s, 9.0));
    }

    #[test]
    fn a_far_sighting_plans_alone_a_near_one_is_averaged() {
        let cfg = DockConfig::default();
        let input = Input {
            time: 1.0,
            odometry: Some(Se2::identity()),
            frame: None,
        };
        // Three tolerances out and more: that sighting plans the correction.
        let far = FAR_ALIGN * cfg.align_position_tolerance * 1.5;
        let (s, out) = step(&cfg, measuring(Se2::new(far, 0.0, 0.0)), &input);
        assert!(matches!(s.stage, Stage::Execute(_)), "{:?}", s.stage);
        assert_eq!(out.phase, Phase::Aligning);
        // Nearer, it waits for `align_frames` sightings (the docking decision is theirs).
        let near = FAR_ALIGN * cfg.align_position_tolerance * 0.5;
        let (s, out) = step(&cfg, measuring(Se2::new(near, 0.0, 0.0)), &input);
        match &s.stage {
            Stage::Measure { samples, .. } => assert_eq!(samples.len(), 1),
            other => panic!("still measuring, not {other:?}"),
        }
        assert_eq!(out.command, Command::STOP);
    }
}
