//! Replays single runs of a batch step by step (`sim::run_one_observed`, the batch's own
//! loop, with the same seeds, so a run here is the run of that index in
//! `tagtrail dock simulate`):
//! `cargo run --release -p tagtrail-dock --example trace -- SEED METHOD INDEX [INDEX...]`;
//! `... -- SEED METHOD scan RUNS` runs a batch (rayon pool; `RAYON_NUM_THREADS`) and lists
//! every run that did not succeed, with its index, for tracing.
//!
//! Each control step prints the true pose in the goal frame (mm, mm, deg), the odometry's
//! view of the same, the phase, the command, and the frame delivered (its measured goal
//! error in the robot frame, or `-` when the marker was not found, nothing when no frame).

use tagtrail_dock::frames::{Se2, dock_from_marker};
use tagtrail_dock::sim::batch::run_seed;
use tagtrail_dock::sim::world::World;
use tagtrail_dock::sim::{SimConfig, Step, run_one_observed, simulate, summarize};
use tagtrail_dock::{DockConfig, Method, Perception, PerceptionConfig, Roi};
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
    let t_robot_camera = cfg.mount.t_robot_camera();
    for a in &args[2..] {
        let index: usize = a.parse()?;
        println!("   t   | truth in goal (mm mm deg) | odom in goal | phase | v w | frame");
        let mut print = |s: &Step| print_step(s, &sim, &cfg, &t_robot_camera);
        let rs = run_seed(seed, index);
        let r = run_one_observed(
            &sim,
            &cfg,
            method,
            index,
            rs,
            &mut world,
            &mut perception,
            &mut print,
        )?;
        println!("final: {:?}", r.phase);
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

/// One line per control step.
fn print_step(
    s: &Step,
    sim: &SimConfig,
    cfg: &DockConfig,
    t_robot_camera: &tagtrail_geometry::Pose,
) {
    let note = match (s.dropped, s.rendered) {
        (true, _) => "dropped",
        (false, Some(roi)) if roi == Roi::full(&sim.camera) => "img(full)",
        (false, Some(_)) => "img",
        (false, None) => "",
    };
    let seen = s.frame.map(|f| match &f.dock {
        Some(m) => {
            let b = dock_from_marker(&(t_robot_camera * m.t_camera_marker));
            let g = b.compose(&cfg.dock.t_dock_goal());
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
    println!(
        "{:6.1} | {} | {} | {:11} | {:6.3} {:6.3} | {note:9} {}",
        s.t,
        rel(&s.goal, &s.truth),
        rel(&s.goal, &s.odometry),
        s.output.phase.name(),
        s.output.command.v,
        s.output.command.w,
        seen.unwrap_or_default()
    );
}
