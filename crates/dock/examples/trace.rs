//! Replays single runs of a batch step by step (the same loop as `sim::run_one`, with the
//! same seeds, so a run here is the run of that index in `tagtrail dock simulate`):
//! `cargo run --release -p tagtrail-dock --example trace -- SEED METHOD INDEX [INDEX...]`;
//! `... -- SEED METHOD scan RUNS` runs a batch (rayon pool; `RAYON_NUM_THREADS`) and lists
//! every run that did not succeed, with its index, for tracing.
//!
//! Each control step prints the true pose in the goal frame (mm, mm, deg), the odometry's
//! view of the same, the phase, the command, and the frame delivered (its measured goal
//! error in the robot frame, or `-` when the marker was not found, nothing when no frame).

use std::collections::VecDeque;

use tagtrail_dock::frames::{Se2, dock_from_marker, wrap};
use tagtrail_dock::sim::batch::run_seed;
use tagtrail_dock::sim::kinematics::Base;
use tagtrail_dock::sim::run::start_pose;
use tagtrail_dock::sim::world::World;
use tagtrail_dock::sim::{SimConfig, run_one, simulate, summarize};
use tagtrail_dock::{
    Command, DockConfig, Docker, FrameResult, Input, Method, Perception, PerceptionConfig, Roi,
};
use tagtrail_geometry::Rng;
use tagtrail_markers::Dictionary;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err("usage: trace SEED METHOD INDEX [INDEX...]".into());
    }
    let seed: u64 = args[0].parse()?;
    let method: Method = args[1].parse()?;
    let (sim, cfg) = (SimConfig::default(), DockConfig::default());
    let mut world = World::new(&sim, &Se2::identity())?;
    let dictionary = Dictionary::predefined(&sim.dictionary)?;
    let mut perception = Perception::new(
        sim.camera,
        dictionary,
        cfg.dock.marker_id,
        cfg.dock.marker_side,
        PerceptionConfig::default(),
    )?;
    if args[2] == "scan" {
        let runs: usize = args.get(3).ok_or("scan RUNS")?.parse()?;
        let per = PerceptionConfig::default();
        let (results, _) = simulate(&sim, &cfg, &per, method, runs, seed, None)?;
        for r in results.iter().filter(|r| !r.success) {
            println!(
                "run {}: {:.2} mm {:.3} deg {:?} t {:.1} s",
                r.run,
                r.position_error_m * 1e3,
                r.heading_error_deg,
                r.phase,
                r.time_s
            );
        }
        let s = summarize(method, &results, 0.0, 1);
        println!(
            "mean {:.3} mm median {:.3} max {:.3} heading {:.3} deg success {:.4} time {:.2} s failures {:?}",
            s.mean_error_m * 1e3,
            s.median_error_m * 1e3,
            s.max_error_m * 1e3,
            s.mean_heading_error_deg,
            s.success_rate,
            s.mean_time_s,
            s.failures
        );
        return Ok(());
    }
    for a in &args[2..] {
        let index: usize = a.parse()?;
        let rs = run_seed(seed, index);
        trace(&sim, &cfg, method, rs, &mut world, &mut perception)?;
        let r = run_one(&sim, &cfg, method, index, rs, &mut world, &mut perception)?;
        println!(
            "run {index}: {:.2} mm {:.3} deg {:?} t {:.1} s success {}",
            r.position_error_m * 1e3,
            r.heading_error_deg,
            r.phase,
            r.time_s,
            r.success
        );
    }
    Ok(())
}

/// `p` in the goal frame: mm, mm, degrees.
fn rel(goal: &Se2, p: &Se2) -> String {
    let e = goal.inverse().compose(p);
    format!(
        "{:7.2} {:7.2} {:7.2}",
        e.x * 1e3,
        e.y * 1e3,
        e.theta.to_degrees()
    )
}

fn trace(
    sim: &SimConfig,
    cfg: &DockConfig,
    method: Method,
    seed: u64,
    world: &mut World,
    perception: &mut Perception,
) -> Result<(), Box<dyn std::error::Error>> {
    let t_world_dock = dock_from_marker(&world.t_world_marker);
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
    let mut pending: VecDeque<(usize, FrameResult)> = VecDeque::new();
    let mut active = Command::STOP;
    let mut last_theta = base.odometry.theta;
    // The odometry frame coincides with the world at the start.
    println!("   t   | truth in goal (mm mm deg) | odom in goal | phase | v w | frame");
    for k in 0.. {
        let t = k as f64 * dt;
        perception.predict_turn(wrap(base.odometry.theta - last_theta));
        last_theta = base.odometry.theta;
        let dropped = events.uniform() < sim.drop_rate;
        let read = docker.wants_frame(t) && perception.will_read();
        let mut note = String::new();
        if !dropped && !read {
            perception.skip();
        } else if !dropped {
            let t_world_camera = base.truth.to_pose(0.0) * t_robot_camera;
            let roi = perception.roi();
            let [wl, wr] = base.wheel_speeds();
            let (v, w) = ((wl + wr) / 2.0, (wr - wl) / sim.base.wheel_base);
            let frame_seed = Rng::fork(seed, 1000 + k as u64).next_u64();
            let img = world.render(&t_world_camera, roi, v, w, frame_seed)?;
            let result = perception.process_window(&img, roi, t);
            note = format!(
                "img{}",
                if roi == Roi::full(&sim.camera) {
                    "(full)"
                } else {
                    ""
                }
            );
            pending.push_back((k + sim.frame_delay_steps, result));
        } else {
            note = "dropped".into();
        }
        let mut frame = None;
        while pending.front().is_some_and(|(due, _)| *due <= k) {
            frame = pending.pop_front().map(|(_, f)| f);
        }
        let seen = frame.as_ref().map(|f| match &f.dock {
            Some(m) => {
                let g = dock_from_marker(&(t_robot_camera * m.t_camera_marker))
                    .compose(&cfg.dock.t_dock_goal());
                let b = dock_from_marker(&(t_robot_camera * m.t_camera_marker));
                format!(
                    "goal {:7.2} {:7.2} {:7.2} bearing {:6.1} amb {:.1}",
                    g.x * 1e3,
                    g.y * 1e3,
                    g.theta.to_degrees(),
                    b.y.atan2(b.x).to_degrees(),
                    m.ambiguity
                )
            }
            None => "-".into(),
        });
        let out = docker.step(&Input {
            time: t,
            odometry: Some(base.odometry),
            frame,
        });
        println!(
            "{t:6.1} | {} | {} | {:11} | {:6.3} {:6.3} | {note:9} {}",
            rel(&goal, &base.truth),
            rel(&goal, &base.odometry),
            out.phase.name(),
            out.command.v,
            out.command.w,
            seen.unwrap_or_default()
        );
        in_flight.push_back((t + sim.command_latency_s, out.command));
        if out.phase.is_final() {
            println!("final: {:?}", out.phase);
            break;
        }
        for i in 0..sim.substeps {
            let ts = t + i as f64 * sub;
            while in_flight.front().is_some_and(|(at, _)| *at <= ts + 1e-12) {
                active = in_flight.pop_front().map(|(_, c)| c).unwrap_or(active);
            }
            base.advance(&active, sub);
        }
        if t > sim.time_limit_s {
            break;
        }
    }
    Ok(())
}
