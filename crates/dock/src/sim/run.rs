//! One docking run: exposure → render → detect → pose → controller → latency → motors →
//! slip → odometry, every control step, until the controller stops for good.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};
use tagtrail_geometry::Rng;

use crate::command::{Command, Failure, Input, Output, Phase};
use crate::config::DockConfig;
use crate::error::DockError;
use crate::frames::{Se2, wrap};
use crate::method::{Docker, Method};
use crate::perception::{FrameResult, Perception, Roi};
use crate::sim::SimConfig;
use crate::sim::kinematics::Base;
use crate::sim::world::World;

/// Seconds the base keeps running on the commands in flight after the controller stops.
const COAST_S: f64 = 0.4;

/// What one run did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Run index in its batch.
    pub run: usize,
    /// The method.
    pub method: Method,
    /// The run's seed.
    pub seed: u64,
    /// True start `T_world_robot`.
    pub start: Se2,
    /// True end `T_world_robot`, after the base coasted to a stop.
    pub end: Se2,
    /// `T_world_goal`.
    pub goal: Se2,
    /// Distance from the robot origin to the goal at the end, metres.
    pub position_error_m: f64,
    /// Heading error at the end, degrees (absolute).
    pub heading_error_deg: f64,
    /// Simulated time until the controller stopped, s.
    pub time_s: f64,
    /// The final phase (docked or failed with its reason).
    pub phase: Phase,
    /// Docked within the success tolerances.
    pub success: bool,
    /// Images rendered (not dropped, and read by perception for a controller that wanted them).
    pub frames: u32,
    /// Images in which the dock marker was found.
    pub detected: u32,
    /// Pixels rendered over the run (a binned image counts its binned pixels).
    pub pixels: u64,
    /// Images rendered whole (nothing tracked: a search of the full image).
    pub full_frames: u32,
    /// Thread CPU time of the run, s (set by [`simulate`](crate::sim::simulate) when given
    /// a clock).
    pub cpu_s: Option<f64>,
    /// True robot positions, one per control step, metres (world x, y).
    pub trajectory: Vec<[f32; 2]>,
}

/// The start pose of run `seed`: the same for every method, so methods meet the same starts.
pub fn start_pose(sim: &SimConfig, goal: &Se2, seed: u64) -> Se2 {
    let mut rng = Rng::fork(seed, 0);
    let s = &sim.start;
    let r = rng.range(s.min_offset, s.max_offset.max(s.min_offset + 1e-12));
    let dir = rng.range(-s.max_direction, s.max_direction + 1e-12);
    let heading = rng.range(-s.max_heading_error, s.max_heading_error + 1e-12);
    // The goal faces the dock, so "away from the dock" is the goal's −x.
    let offset = Se2::new(-r * dir.cos(), r * dir.sin(), heading);
    goal.compose(&offset)
}

/// One control step as the loop saw it, for an observer of [`run_one_observed`]; taken after
/// the controller's step, before the base moves.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    /// Simulated time, s.
    pub t: f64,
    /// `T_world_goal`.
    pub goal: Se2,
    /// True `T_world_robot`.
    pub truth: Se2,
    /// The odometry's `T_odom_robot` (the odometry frame is the world at the start).
    pub odometry: Se2,
    /// The frame exposed at this step was lost on the way.
    pub dropped: bool,
    /// The window rendered and read at this step (none when dropped or not wanted).
    pub rendered: Option<Roi>,
    /// The frame delivered to the controller at this step.
    pub frame: Option<&'a FrameResult>,
    /// The controller's output.
    pub output: &'a Output,
}

/// Runs one docking with `seed`, reusing `world` and `perception` (reset here).
pub fn run_one(
    sim: &SimConfig,
    cfg: &DockConfig,
    method: Method,
    run: usize,
    seed: u64,
    world: &mut World,
    perception: &mut Perception,
) -> Result<RunResult, DockError> {
    run_one_observed(sim, cfg, method, run, seed, world, perception, &mut |_| {})
}

/// [`run_one`], calling `observe` at every control step (`examples/trace` prints them).
#[allow(clippy::too_many_arguments)]
pub fn run_one_observed(
    sim: &SimConfig,
    cfg: &DockConfig,
    method: Method,
    run: usize,
    seed: u64,
    world: &mut World,
    perception: &mut Perception,
    observe: &mut dyn FnMut(&Step),
) -> Result<RunResult, DockError> {
    let t_world_dock = crate::frames::dock_from_marker(&world.t_world_marker);
    let goal = t_world_dock.compose(&cfg.dock.t_dock_goal());
    let start = start_pose(sim, &goal, seed);
    let mut base = Base::new(sim.base, start, Rng::fork(seed, 1));
    let mut events = Rng::fork(seed, 2);
    let mut docker = Docker::new(method, cfg.clone())?;
    perception.reset();
    let t_robot_camera = cfg.mount.t_robot_camera();
    let dt = 1.0 / sim.control_hz;
    let sub = dt / sim.substeps as f64;
    let mut in_flight: VecDeque<(f64, Command)> = VecDeque::new();
    let mut frames_pending: VecDeque<(usize, FrameResult)> = VecDeque::new();
    let mut active = Command::STOP;
    let (mut frames, mut detected, mut pixels, mut full_frames) = (0u32, 0u32, 0u64, 0u32);
    let mut trajectory = vec![[start.x as f32, start.y as f32]];
    let mut k = 0usize;
    let (phase, time_s) = loop {
        let t = k as f64 * dt;
        // 1. The camera exposes (unless the frame is lost on the way).
        // The window follows the robot's motion (odometry).
        perception.predict(&base.odometry, &t_robot_camera);
        let dropped = events.uniform() < sim.drop_rate;
        // A lost image never reaches the robot, which cannot ask about it.
        let read = !dropped && docker.wants_frame(t) && perception.will_read();
        let mut rendered = None;
        if !dropped && !read {
            // Nobody would read a pixel of this image: it is not rendered.
            perception.skip();
        } else if read {
            let t_world_camera = base.truth.to_pose(0.0) * t_robot_camera;
            let roi = perception.roi();
            let [wl, wr] = base.wheel_speeds();
            let (v, w) = ((wl + wr) / 2.0, (wr - wl) / sim.base.wheel_base);
            let frame_seed = Rng::fork(seed, 1000 + k as u64).next_u64();
            let bin = perception.binning_of(&roi);
            let img = world.render_binned(&t_world_camera, roi, bin, v, w, frame_seed)?;
            let result = perception.process_window(&img, roi, t);
            frames += 1;
            pixels += (img.width() * img.height()) as u64;
            full_frames += (roi == Roi::full(&sim.camera)) as u32;
            detected += result.dock.is_some() as u32;
            frames_pending.push_back((k + sim.frame_delay_steps, result));
            rendered = Some(roi);
        }
        // 2. The controller reads odometry and the newest delivered frame.
        let mut frame = None;
        while frames_pending.front().is_some_and(|(due, _)| *due <= k) {
            frame = frames_pending.pop_front().map(|(_, f)| f);
        }
        let input = Input {
            time: t,
            odometry: Some(base.odometry),
            frame,
        };
        let out = docker.step(&input);
        observe(&Step {
            t,
            goal,
            truth: base.truth,
            odometry: base.odometry,
            dropped,
            rendered,
            frame: input.frame.as_ref(),
            output: &out,
        });
        in_flight.push_back((t + sim.command_latency_s, out.command));
        if out.phase.is_final() {
            break (out.phase, t);
        }
        if t > sim.time_limit_s {
            break (Phase::Failed(Failure::Timeout { elapsed_s: t }), t);
        }
        // 3. The base moves under the commands that have landed.
        for i in 0..sim.substeps {
            let ts = t + i as f64 * sub;
            while in_flight.front().is_some_and(|(at, _)| *at <= ts + 1e-12) {
                active = in_flight.pop_front().map(|(_, c)| c).unwrap_or(active);
            }
            base.advance(&active, sub);
        }
        trajectory.push([base.truth.x as f32, base.truth.y as f32]);
        k += 1;
    };
    // Commands in flight still land; then the base stops.
    let coast_steps = (COAST_S / sub).ceil() as usize;
    for i in 0..coast_steps {
        let ts = time_s + i as f64 * sub;
        while in_flight.front().is_some_and(|(at, _)| *at <= ts + 1e-12) {
            active = in_flight.pop_front().map(|(_, c)| c).unwrap_or(active);
        }
        base.advance(&active, sub);
    }
    trajectory.push([base.truth.x as f32, base.truth.y as f32]);
    let end = base.truth;
    let position_error_m = (end.x - goal.x).hypot(end.y - goal.y);
    let heading_error_deg = wrap(end.theta - goal.theta).abs().to_degrees();
    let success = phase == Phase::Docked
        && position_error_m <= sim.success_position_m
        && heading_error_deg <= sim.success_heading_deg;
    Ok(RunResult {
        run,
        method,
        seed,
        start,
        end,
        goal,
        position_error_m,
        heading_error_deg,
        time_s,
        phase,
        success,
        frames,
        detected,
        pixels,
        full_frames,
        cpu_s: None,
        trajectory,
    })
}
