//! Where a simulated frame's time goes: `cargo run --release -p tagtrail-dock --example timing`.

use std::time::Instant;

use tagtrail_dock::frames::Se2;
use tagtrail_dock::sim::SimConfig;
use tagtrail_dock::sim::world::World;
use tagtrail_dock::{DockConfig, Perception, PerceptionConfig, Roi};
use tagtrail_markers::Dictionary;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut sim = SimConfig::default();
    if std::env::var("NODIST").is_ok() {
        sim.camera.distortion = tagtrail_geometry::Distortion::None;
    }
    if let Ok(s) = std::env::var("AA") {
        sim.antialias_samples = s.parse()?;
    }
    let cfg = DockConfig::default();
    let mut world = World::new(&sim, &Se2::identity())?;
    let mut per = Perception::new(
        sim.camera,
        Dictionary::predefined(&sim.dictionary)?,
        7,
        0.08,
        PerceptionConfig::default(),
    )?;
    for range in [0.9, 0.5, 0.3] {
        let robot = Se2::new(range, 0.02, std::f64::consts::PI + 0.05);
        let t_world_camera = robot.to_pose(0.0) * cfg.mount.t_robot_camera();
        per.reset();
        let full = Roi::full(&sim.camera);
        let n = 5;
        let t0 = Instant::now();
        let mut img = world.render(&t_world_camera, full, 0.0, 0.0, 1)?;
        for _ in 1..n {
            img = world.render(&t_world_camera, full, 0.0, 0.0, 1)?;
        }
        let render_full = t0.elapsed().as_secs_f64() / n as f64;
        let t0 = Instant::now();
        let mut r = per.process_window(&img, full, 0.0);
        for _ in 1..n {
            per.reset();
            r = per.process_window(&img, full, 0.0);
        }
        let detect_full = t0.elapsed().as_secs_f64() / n as f64;
        let roi = per.roi();
        let t0 = Instant::now();
        let mut crop = world.render(&t_world_camera, roi, 0.0, 0.0, 1)?;
        for _ in 1..n {
            crop = world.render(&t_world_camera, roi, 0.0, 0.0, 1)?;
        }
        let render_roi = t0.elapsed().as_secs_f64() / n as f64;
        let t0 = Instant::now();
        for _ in 0..n {
            per.process_window(&crop, roi, 0.0);
        }
        let detect_roi = t0.elapsed().as_secs_f64() / n as f64;
        println!(
            "range {range}: found {} roi {}x{}; render full {:.1} ms roi {:.1} ms; detect full {:.2} ms roi {:.2} ms",
            r.dock.is_some(),
            roi.width,
            roi.height,
            render_full * 1e3,
            render_roi * 1e3,
            detect_full * 1e3,
            detect_roi * 1e3
        );
    }
    Ok(())
}
