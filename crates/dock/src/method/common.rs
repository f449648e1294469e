//! The controller state shared by all methods, and the steps they share: bookkeeping of time
//! and odometry, the search, stationary measurements and the failure checks.

use std::collections::VecDeque;

use crate::command::{Command, Failure, Input, Output, Phase};
use crate::config::DockConfig;
use crate::frames::{Se2, dock_from_marker, wrap};
use crate::method::filter::GoalFilter;
use crate::method::primitive::Plan;

/// Seconds of odometry kept to look up where the robot was when an image was exposed.
const HISTORY_S: f64 = 2.0;

/// Everything a method remembers between steps (opaque; start with `State::default()`).
#[derive(Debug, Clone, Default)]
pub struct State {
    pub(crate) start: Option<f64>,
    pub(crate) last_time: Option<f64>,
    /// `T_odom_robot` now: measured, or integrated from the commands.
    pub(crate) odom: Se2,
    pub(crate) history: VecDeque<(f64, Se2)>,
    pub(crate) last_cmd: Command,
    /// Time of the last dock sighting's arrival.
    pub(crate) last_seen: Option<f64>,
    pub(crate) other_ids: Vec<usize>,
    /// This step's sighting: capture time, the goal in the robot frame at capture, and the
    /// camera-to-marker distance.
    pub(crate) fresh: Option<Sighting>,
    /// This step brought an image (with or without the marker).
    pub(crate) frame_arrived: bool,
    pub(crate) stage: Stage,
    pub(crate) filter: GoalFilter,
    pub(crate) attempts: u32,
    /// Odometry pose where the marker was last seen while approaching (best).
    pub(crate) blind_from: Option<Se2>,
    /// Best, aligning: the goal in the odometry frame as last known (the approach filter's,
    /// then each stationary measurement's), for corrections while the marker is out of view.
    pub(crate) align_goal_odom: Option<Se2>,
    /// Best, aligning: the last stationary measurement's odometry heading and measured goal
    /// heading (radians), and how far the correction after it turned in all, radians.
    pub(crate) align_last: Option<(f64, f64, f64)>,
    /// Best, aligning: the measured goal heading's change per radian the robot turns, as
    /// estimated from successive measurements (1 until measured).
    pub(crate) heading_gain: Option<f64>,
    /// Best, aligning: corrections in a row planned on odometry alone (marker out of view).
    pub(crate) blind_rounds: u32,
    /// Best, approaching: the exposure time of the last image it chose to read
    /// ([`Docker::wants_frame`](crate::method::Docker::wants_frame)).
    pub(crate) approach_last: Option<f64>,
    pub(crate) done: Option<Phase>,
}

/// A usable sighting of the dock marker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sighting {
    pub capture_time: f64,
    /// `T_robot_goal` at capture.
    pub goal: Se2,
    /// Camera to marker, metres.
    pub range: f64,
    /// Bearing of the marker from the robot's x axis, radians.
    pub bearing: f64,
    /// IPPE ambiguity ratio.
    pub ambiguity: f64,
}

/// What the method is doing.
#[derive(Debug, Clone, Default)]
pub(crate) enum Stage {
    /// Turning in place until the marker shows.
    #[default]
    Start,
    Search {
        since: f64,
        /// Signed turn since the search began, rad (left positive).
        turned: f64,
        /// On the second leg (turning right).
        back: bool,
    },
    /// Open loop: turning until the marker is centred.
    Centre,
    /// Standing still, averaging sightings of the goal.
    Measure {
        since: f64,
        samples: Vec<Se2>,
        aligning: bool,
    },
    /// Executing motion primitives on odometry.
    Execute(Plan),
    /// Curvature / best: steering continuously.
    Track,
    /// Curvature: the final turn.
    FinalTurn,
}

impl State {
    pub(crate) fn final_phase(&self) -> Option<Phase> {
        self.done.clone()
    }

    pub(crate) fn elapsed(&self, now: f64) -> f64 {
        self.start.map_or(0.0, |s| now - s)
    }

    /// Ends the docking.
    pub(crate) fn finish(mut self, phase: Phase) -> (State, Output) {
        self.done = Some(phase.clone());
        (
            self,
            Output {
                command: Command::STOP,
                phase,
            },
        )
    }

    /// Reads the input: clock, odometry (or dead reckoning), the frame's sighting.
    pub(crate) fn observe(&mut self, cfg: &DockConfig, input: &Input) {
        let now = input.time;
        self.start.get_or_insert(now);
        let dt = self.last_time.map_or(0.0, |t| (now - t).max(0.0));
        self.last_time = Some(now);
        self.odom = match input.odometry {
            Some(o) => o,
            None => integrate(&self.odom, &self.last_cmd, dt),
        };
        self.history.push_back((now, self.odom));
        while self
            .history
            .front()
            .is_some_and(|(t, _)| *t < now - HISTORY_S)
        {
            self.history.pop_front();
        }
        self.fresh = None;
        self.frame_arrived = input.frame.is_some();
        let Some(frame) = &input.frame else { return };
        for id in &frame.other_ids {
            if !self.other_ids.contains(id) {
                self.other_ids.push(*id);
            }
        }
        let Some(m) = &frame.dock else { return };
        let t_robot_marker = cfg.mount.t_robot_camera() * m.t_camera_marker;
        let dock = dock_from_marker(&t_robot_marker);
        if !(dock.x.is_finite() && dock.y.is_finite() && dock.theta.is_finite()) {
            return;
        }
        self.last_seen = Some(now);
        self.fresh = Some(Sighting {
            capture_time: frame.capture_time,
            goal: dock.compose(&cfg.dock.t_dock_goal()),
            range: m.t_camera_marker.translation.vector.norm(),
            bearing: dock.y.atan2(dock.x),
            ambiguity: m.ambiguity,
        });
    }

    /// Records the command sent (for dead reckoning and prediction).
    pub(crate) fn sent(&mut self, _now: f64, cmd: Command) {
        self.last_cmd = cmd;
    }

    /// `T_odom_robot` at time `t`, interpolated in the history (clamped at its ends).
    pub(crate) fn odom_at(&self, t: f64) -> Se2 {
        let h = &self.history;
        let Some(first) = h.front() else {
            return self.odom;
        };
        if t <= first.0 {
            return first.1;
        }
        for w in 0..h.len().saturating_sub(1) {
            let (a, b) = (&h[w], &h[w + 1]);
            if t <= b.0 {
                let s = if b.0 > a.0 {
                    (t - a.0) / (b.0 - a.0)
                } else {
                    1.0
                };
                return a.1.lerp(&b.1, s);
            }
        }
        self.odom
    }

    /// Seconds since the marker was last seen (since the start if never).
    pub(crate) fn unseen(&self, now: f64) -> f64 {
        now - self.last_seen.or(self.start).unwrap_or(now)
    }

    /// Whether the controller will read an image exposed at `now`: not while it executes
    /// primitives blind or settles before a measurement.
    pub(crate) fn wants_frame(&self, cfg: &DockConfig, now: f64) -> bool {
        match &self.stage {
            _ if self.done.is_some() => false,
            Stage::Execute(_) => false,
            Stage::Measure { since, .. } => now >= since + cfg.settle_s,
            _ => true,
        }
    }

    /// The shared search: turn in place until a sighting, left by `search_sweep`, then right
    /// for a full turn; fails after that. Returns `None` when the marker is in sight (the
    /// caller moves on).
    pub(crate) fn search(
        &mut self,
        cfg: &DockConfig,
        now: f64,
    ) -> Option<Result<Command, Failure>> {
        if self.fresh.is_some() {
            return None;
        }
        let prev = self.history.iter().rev().nth(1).map(|(_, p)| p.theta);
        let sweep = cfg.search_sweep.min(std::f64::consts::TAU);
        let (since, back) = match &mut self.stage {
            Stage::Search {
                since,
                turned,
                back,
            } => {
                if let Some(p) = prev {
                    *turned += wrap(self.odom.theta - p);
                }
                *back |= *turned >= sweep;
                let limit_s = (std::f64::consts::TAU + 2.0 * sweep) / cfg.search_rate * 1.5 + 2.0;
                if (*back && *turned <= sweep - std::f64::consts::TAU) || now - *since > limit_s {
                    return Some(Err(Failure::MarkerNotFound {
                        searched_s: now - *since,
                        other_ids: self.other_ids.clone(),
                    }));
                }
                (*since, *back)
            }
            _ => {
                self.stage = Stage::Search {
                    since: now,
                    turned: 0.0,
                    back: sweep <= 0.0,
                };
                (now, sweep <= 0.0)
            }
        };
        // Stand still for the first settle period: the first frames may simply be late.
        if now - since < cfg.settle_s {
            return Some(Ok(Command::STOP));
        }
        let w = if back {
            -cfg.search_rate
        } else {
            cfg.search_rate
        };
        Some(Ok(Command { v: 0.0, w }))
    }

    /// A stationary measurement: settle, then average `n` sightings. `Ok(None)` while it
    /// runs, `Ok(Some(goal))` when done, `Err` when the marker stays away.
    pub(crate) fn measure(
        &mut self,
        cfg: &DockConfig,
        now: f64,
        n: usize,
    ) -> Result<Option<Se2>, Failure> {
        self.measure_until(cfg, now, &|_| n)
    }

    /// [`Self::measure`], with the number of sightings to average decided from those taken
    /// (`need(samples)`, called after each).
    pub(crate) fn measure_until(
        &mut self,
        cfg: &DockConfig,
        now: f64,
        need: &dyn Fn(&[Se2]) -> usize,
    ) -> Result<Option<Se2>, Failure> {
        let fresh = self.fresh;
        let Stage::Measure {
            since,
            samples,
            aligning,
        } = &mut self.stage
        else {
            return Ok(None);
        };
        let ready = *since + cfg.settle_s;
        if let Some(f) = fresh
            && f.capture_time >= ready
        {
            samples.push(f.goal);
        }
        if !samples.is_empty() && samples.len() >= need(samples) {
            return Ok(Some(mean(samples)));
        }
        let unseen = now - self.last_seen.unwrap_or(ready).max(ready);
        if now > ready && unseen > cfg.lost_timeout_s {
            return Err(Failure::MarkerLost {
                during: if *aligning { "aligning" } else { "measuring" }.into(),
                unseen_s: unseen,
            });
        }
        Ok(None)
    }
}

/// Dead reckoning of a command over `dt` (exact arc).
pub(crate) fn integrate(p: &Se2, c: &Command, dt: f64) -> Se2 {
    let dth = c.w * dt;
    let (dx, dy) = if dth.abs() < 1e-9 {
        (c.v * dt, 0.0)
    } else {
        let r = c.v / c.w;
        (r * dth.sin(), r * (1.0 - dth.cos()))
    };
    p.compose(&Se2::new(dx, dy, dth))
}

/// Mean translation and circular-mean rotation.
pub(crate) fn mean(samples: &[Se2]) -> Se2 {
    let n = samples.len().max(1) as f64;
    let (mut x, mut y, mut s, mut c) = (0.0, 0.0, 0.0, 0.0);
    for p in samples {
        x += p.x;
        y += p.y;
        s += p.theta.sin();
        c += p.theta.cos();
    }
    Se2::new(x / n, y / n, s.atan2(c))
}

/// Clamps `x` to `±max`, and lifts it to `±min` unless it is zero.
pub(crate) fn clamp_with_floor(x: f64, min: f64, max: f64) -> f64 {
    let m = x.abs().clamp(min.min(max), max);
    if x == 0.0 { 0.0 } else { m.copysign(x) }
}
