//! Where a docking's CPU goes, by phase: `cargo run --release -p tagtrail-dock --example
//! phase_cost -- RUNS METHOD [SEED]` runs the batch's runs `0..RUNS` of `SEED` (default 1) on
//! one thread and attributes the thread CPU time of each control step (its image's render
//! and detection) to the phase the controller was in, whole-image searches apart.
//! Prints per docking: CPU seconds, control steps with an image, pixels per image.

use std::collections::BTreeMap;

use tagtrail_dock::frames::Se2;
use tagtrail_dock::sim::batch::run_seed;
use tagtrail_dock::sim::world::World;
use tagtrail_dock::sim::{SimConfig, Step, run_one_observed, thread_cpu};
use tagtrail_dock::{DockConfig, Method, Perception, PerceptionConfig, Roi};
use tagtrail_markers::Dictionary;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: phase_cost RUNS METHOD [SEED]";
    let runs: usize = args.first().ok_or(usage)?.parse()?;
    let method: Method = args.get(1).ok_or(usage)?.parse()?;
    let seed: u64 = args.get(2).map_or(Ok(1), |s| s.parse())?;
    let (sim, cfg) = (SimConfig::default(), DockConfig::default());
    let per = PerceptionConfig::default();
    let search_binning = per.search_binning as u64;
    let mut world = World::new(&sim, &Se2::identity())?;
    world.prepare_binning(per.search_binning);
    let dictionary = Dictionary::predefined(&sim.dictionary)?;
    let mut perception = Perception::new(
        sim.camera,
        dictionary,
        cfg.dock.marker_id,
        cfg.dock.marker_side,
        per,
    )?;
    let full = Roi::full(&sim.camera);
    // Phase → (CPU s, steps with an image, pixels rendered).
    let mut by_phase: BTreeMap<String, (f64, u64, u64)> = BTreeMap::new();
    let (mut error_m, mut docked) = (0.0, 0);
    let started = thread_cpu();
    for i in 0..runs {
        let mut last = thread_cpu();
        let mut observe = |s: &Step| {
            let now = thread_cpu();
            if let Some(roi) = s.rendered {
                let phase = if roi == full {
                    "whole image".to_string()
                } else {
                    s.output.phase.name().to_string()
                };
                let e = by_phase.entry(phase).or_default();
                e.0 += now - last;
                e.1 += 1;
                // A whole-image search renders the binned image.
                let b = if roi == full { search_binning } else { 1 };
                e.2 += roi.area() as u64 / (b * b);
            }
            last = thread_cpu();
        };
        let r = run_one_observed(
            &sim,
            &cfg,
            method,
            i,
            run_seed(seed, i),
            &mut world,
            &mut perception,
            &mut observe,
        )?;
        error_m += r.position_error_m;
        docked += r.success as usize;
    }
    let n = runs.max(1) as f64;
    println!(
        "{runs} {} runs of seed {seed}: {:.4} CPU-s per docking, mean error {:.2} mm, {docked} succeeded",
        method.name(),
        (thread_cpu() - started) / n,
        error_m / n * 1e3
    );
    println!("phase        | CPU s/docking | images/docking | px/image | ms/image");
    for (phase, (cpu, steps, px)) in &by_phase {
        println!(
            "{phase:12} | {:13.4} | {:14.1} | {:8.0} | {:8.2}",
            cpu / n,
            *steps as f64 / n,
            *px as f64 / (*steps).max(1) as f64,
            cpu / (*steps).max(1) as f64 * 1e3
        );
    }
    Ok(())
}
