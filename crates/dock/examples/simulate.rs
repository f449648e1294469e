//! Runs a small batch of every method and prints the summary:
//! `cargo run --release -p tagtrail-dock --example simulate -- [runs] [seed] [method]
//! [reference]` (`reference`: `SimConfig::fast_render` off, the reference renderer).

use tagtrail_dock::sim::{SimConfig, batch, simulate, summarize, thread_cpu};
use tagtrail_dock::{DockConfig, Method, PerceptionConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let runs: usize = args.next().map_or(Ok(20), |s| s.parse())?;
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let methods: Vec<Method> = match args.next() {
        Some(m) => vec![m.parse()?],
        None => Method::ALL.to_vec(),
    };
    let (mut sim, cfg, per) = (
        SimConfig::default(),
        DockConfig::default(),
        PerceptionConfig::default(),
    );
    if let Some(r) = args.next() {
        if r != "reference" {
            return Err(format!("unknown argument {r}").into());
        }
        sim.fast_render = false;
    }
    let threads = rayon::current_num_threads();
    let mut summaries = Vec::new();
    for m in methods {
        let (results, wall) = simulate(&sim, &cfg, &per, m, runs, seed, Some(&thread_cpu))?;
        for r in results.iter().filter(|r| !r.success).take(3) {
            println!(
                "  {} run {}: {:.4} m {:.2} deg {:?} t={:.1}s frames {} det {}",
                m.name(),
                r.run,
                r.position_error_m,
                r.heading_error_deg,
                r.phase,
                r.time_s,
                r.frames,
                r.detected
            );
        }
        let full: u32 = results.iter().map(|r| r.full_frames).sum();
        let n = results.len().max(1) as f64;
        println!(
            "  {}: whole-image renders per run {:.2}",
            m.name(),
            full as f64 / n
        );
        summaries.push(summarize(m, &results, wall, threads));
    }
    batch::add_improvements(&mut summaries);
    for s in &summaries {
        println!(
            "{:10} mean {:.4} med {:.4} max {:.4} head {:.2} succ {:.3} time {:.1} frames {:.0} px/frame {:.0} dock/s/core {:.2} fail {:?}",
            s.method,
            s.mean_error_m,
            s.median_error_m,
            s.max_error_m,
            s.mean_heading_error_deg,
            s.success_rate,
            s.mean_time_s,
            s.mean_frames,
            s.mean_pixels_per_frame,
            s.dockings_per_s_per_core.unwrap_or(0.0),
            s.failures
        );
    }
    Ok(())
}
