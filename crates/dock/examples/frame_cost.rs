//! Thread-CPU cost of the simulator's frames, and their pixels against a saved set:
//! `cargo run --release -p tagtrail-dock --example frame_cost -- [REPS] [--reference]
//! [--no-noise] [--save DIR | --compare DIR]` (`--reference`: `SimConfig::fast_render` off;
//! `--no-noise` to compare the noiseless signal).
//!
//! Views: 0.9, 0.5 and 0.3 m from the dock (as `benches/frame.rs`), standing and moving
//! (0.15 m/s, 0.5 rad/s: motion blur), and one turned away (the marker out of view, a
//! search). Each is rendered whole and in its tracking window and detected. CPU time, not
//! wall time, so that other load on the machine counts less. `--save` writes the images,
//! `--compare` reports the mean and max absolute gray-level difference from saved ones.

use std::path::PathBuf;

use tagtrail_dock::frames::Se2;
use tagtrail_dock::sim::world::World;
use tagtrail_dock::sim::{SimConfig, thread_cpu};
use tagtrail_dock::{DockConfig, Perception, PerceptionConfig, Roi};
use tagtrail_image::GrayImage;
use tagtrail_markers::Dictionary;

/// Mean CPU seconds of `f` over `reps` calls.
fn cost<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut last = f();
    let t0 = thread_cpu();
    for _ in 0..reps {
        last = f();
    }
    ((thread_cpu() - t0) / reps as f64, last)
}

enum Mode {
    None,
    Save(PathBuf),
    Compare(PathBuf),
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut reps = 20usize;
    let mut mode = Mode::None;
    let mut sim = SimConfig::default();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--reference" => sim.fast_render = false,
            "--no-noise" => (sim.noise_sigma, sim.shot_noise) = (0.0, 0.0),
            "--save" => mode = Mode::Save(args.next().ok_or("--save DIR")?.into()),
            "--compare" => mode = Mode::Compare(args.next().ok_or("--compare DIR")?.into()),
            n => reps = n.parse()?,
        }
    }
    if let Mode::Save(d) = &mode {
        std::fs::create_dir_all(d)?;
    }
    let cfg = DockConfig::default();
    let mut world = World::new(&sim, &Se2::identity())?;
    // It measures rendering: every render rasterises.
    world.set_reuse(false);
    let mut per = Perception::new(
        sim.camera,
        Dictionary::predefined(&sim.dictionary)?,
        cfg.dock.marker_id,
        cfg.dock.marker_side,
        PerceptionConfig::default(),
    )?;
    let full = Roi::full(&sim.camera);
    let (mut diff_sum, mut diff_n, mut diff_max) = (0u64, 0u64, 0u8);
    let (mut full_px_s, mut full_n) = (0.0, 0);
    println!(
        "view                 | full render ms  ns/px | window        render ms  ns/px | detect full ms window ms"
    );
    for (name, range, turn, v, w) in [
        ("0.9 m", 0.9, 0.05, 0.0, 0.0),
        ("0.5 m", 0.5, 0.05, 0.0, 0.0),
        ("0.3 m", 0.3, 0.05, 0.0, 0.0),
        ("0.9 m moving", 0.9, 0.05, 0.15, 0.5),
        ("0.5 m moving", 0.5, 0.05, 0.15, 0.5),
        ("0.7 m turned away", 0.7, 1.2, 0.0, 0.5),
    ] {
        let robot = Se2::new(range, 0.02, std::f64::consts::PI + turn);
        let t_world_camera = robot.to_pose(0.0) * cfg.mount.t_robot_camera();
        let (full_s, img) = cost(reps, || {
            world
                .render(&t_world_camera, full, v, w, 1)
                .expect("renders")
        });
        per.reset();
        let (detect_full_s, _) = cost(reps, || {
            per.reset();
            per.process_window(&img, full, 0.0)
        });
        per.reset();
        let seen = per.process_window(&img, full, 0.0).dock.is_some();
        let roi = if seen { per.roi() } else { full };
        let (win_s, crop) = cost(reps, || {
            world
                .render(&t_world_camera, roi, v, w, 1)
                .expect("renders")
        });
        let (detect_win_s, _) = cost(reps, || per.process_window(&crop, roi, 0.0));
        full_px_s += full_s / full.area() as f64;
        full_n += 1;
        println!(
            "{name:20} | {:8.2} {:6.1} | {:4}x{:<4} {:8.2} {:6.1} | {:8.2} {:8.2}{}",
            full_s * 1e3,
            full_s * 1e9 / full.area() as f64,
            roi.width,
            roi.height,
            win_s * 1e3,
            win_s * 1e9 / roi.area() as f64,
            detect_full_s * 1e3,
            detect_win_s * 1e3,
            if seen { "" } else { "  (not seen)" }
        );
        for (tag, im) in [("full", &img), ("window", &crop)] {
            let file = format!("{}_{tag}.raw", name.replace(' ', "_"));
            match &mode {
                Mode::None => {}
                Mode::Save(d) => std::fs::write(d.join(&file), im.as_bytes())?,
                Mode::Compare(d) => {
                    let old = std::fs::read(d.join(&file))?;
                    if old.len() != im.as_bytes().len() {
                        // The window comes from detection on the whole image.
                        println!("    {tag:6} vs saved: another size (detection differs)");
                        continue;
                    }
                    let (mut s, mut m) = (0u64, 0u8);
                    for (a, b) in old.iter().zip(im.as_bytes()) {
                        let d = a.abs_diff(*b);
                        s += d as u64;
                        m = m.max(d);
                    }
                    println!(
                        "    {tag:6} vs saved: mean |diff| {:.3} max {m}",
                        s as f64 / old.len() as f64
                    );
                    diff_sum += s;
                    diff_n += old.len() as u64;
                    diff_max = diff_max.max(m);
                }
            }
        }
        let _: &GrayImage = &img;
    }
    println!(
        "mean whole-image render cost: {:.1} ns/px",
        full_px_s / full_n as f64 * 1e9
    );
    if diff_n > 0 {
        println!(
            "all images vs saved: mean |diff| {:.3} max {diff_max}",
            diff_sum as f64 / diff_n as f64
        );
    }
    Ok(())
}
