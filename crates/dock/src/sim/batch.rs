//! Many runs in parallel, and their summary per method (the seed's Table 1 and more).

use std::collections::BTreeMap;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tagtrail_geometry::Rng;
use tagtrail_markers::Dictionary;

use crate::command::Phase;
use crate::config::DockConfig;
use crate::error::DockError;
use crate::frames::Se2;
use crate::method::Method;
use crate::perception::{Perception, PerceptionConfig, Roi};
use crate::sim::SimConfig;
use crate::sim::run::{RunResult, run_one};
use crate::sim::world::World;

/// The seed of run `index` of a batch seeded with `seed`: the same for every method and
/// every thread count.
pub fn run_seed(seed: u64, index: usize) -> u64 {
    Rng::fork(seed, index as u64).next_u64()
}

/// A clock of the CPU time used by the calling thread, seconds (the CLI passes the OS's
/// per-thread CPU clock): on a shared machine, wall time says little about the cost.
pub type ThreadClock = dyn Fn() -> f64 + Sync;

/// The OS's CPU clock of the calling thread, s (POSIX `CLOCK_THREAD_CPUTIME_ID`): the
/// [`ThreadClock`] the CLI and the examples pass.
pub fn thread_cpu() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// Runs `runs` dockings of `method` on the rayon pool. Also returns the wall time, s. With
/// `clock`, each run's `cpu_s` is the thread CPU time it took.
pub fn simulate(
    sim: &SimConfig,
    cfg: &DockConfig,
    perception: &PerceptionConfig,
    method: Method,
    runs: usize,
    seed: u64,
    clock: Option<&ThreadClock>,
) -> Result<(Vec<RunResult>, f64), DockError> {
    sim.validate()?;
    cfg.validate()?;
    let mut world = World::new(sim, &Se2::identity())?;
    let dictionary = Dictionary::predefined(&sim.dictionary)?;
    let perception = Perception::new(
        sim.camera,
        dictionary,
        cfg.dock.marker_id,
        cfg.dock.marker_side,
        perception.clone(),
    )?;
    // Solved once here (the binning validated above), the binned camera's rays are shared by
    // every thread's clone.
    world.prepare_binning(perception.binning_of(&Roi::full(&sim.camera)));
    let started = Instant::now();
    let results: Result<Vec<RunResult>, DockError> = (0..runs)
        .into_par_iter()
        .map_init(
            || (world.clone(), perception.clone()),
            |(w, p), i| {
                let t0 = clock.map(|c| c());
                let mut r = run_one(sim, cfg, method, i, run_seed(seed, i), w, p)?;
                if let (Some(c), Some(t0)) = (clock, t0) {
                    r.cpu_s = Some(c() - t0);
                }
                Ok(r)
            },
        )
        .collect();
    Ok((results?, started.elapsed().as_secs_f64()))
}

/// One method's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodSummary {
    /// Method name.
    pub method: String,
    /// Runs.
    pub runs: usize,
    /// Final position error over all runs, metres: mean, median, max.
    pub mean_error_m: f64,
    /// See `mean_error_m`.
    pub median_error_m: f64,
    /// See `mean_error_m`.
    pub max_error_m: f64,
    /// 95th percentile of the position error, metres.
    pub p95_error_m: f64,
    /// Final heading error, degrees: mean and max.
    pub mean_heading_error_deg: f64,
    /// See `mean_heading_error_deg`.
    pub max_heading_error_deg: f64,
    /// Fraction of runs docked within the success tolerances.
    pub success_rate: f64,
    /// Fraction of runs that ended docked (whatever the error).
    pub docked_rate: f64,
    /// Mean simulated docking time, s.
    pub mean_time_s: f64,
    /// `(control − this) / this · 100`, the seed's "improvement" (when control ran).
    pub improvement_pct: Option<f64>,
    /// Failure reasons and how often.
    pub failures: BTreeMap<String, usize>,
    /// Mean images rendered per run.
    pub mean_frames: f64,
    /// Mean rendered pixels per image (the region of interest at work).
    pub mean_pixels_per_frame: f64,
    /// Wall time of the batch, s.
    pub wall_s: f64,
    /// Threads of the pool.
    pub threads: usize,
    /// Simulated dockings per wall second per thread (only meaningful on an idle machine).
    pub dockings_per_wall_s_per_thread: f64,
    /// Simulated dockings per second of CPU time: per core, whatever else runs (when the
    /// runs were timed).
    pub dockings_per_s_per_core: Option<f64>,
    /// Mean CPU time of a docking, s (when timed).
    pub mean_cpu_s: Option<f64>,
}

/// Summarises one batch.
pub fn summarize(method: Method, runs: &[RunResult], wall_s: f64, threads: usize) -> MethodSummary {
    let n = runs.len().max(1) as f64;
    let mut errors: Vec<f64> = runs.iter().map(|r| r.position_error_m).collect();
    errors.sort_by(f64::total_cmp);
    let pick = |q: f64| {
        if errors.is_empty() {
            return 0.0;
        }
        let i = ((errors.len() - 1) as f64 * q).round() as usize;
        errors[i]
    };
    let median = if errors.is_empty() {
        0.0
    } else if errors.len() % 2 == 1 {
        errors[errors.len() / 2]
    } else {
        (errors[errors.len() / 2 - 1] + errors[errors.len() / 2]) / 2.0
    };
    let mut failures = BTreeMap::new();
    for r in runs {
        if let Phase::Failed(f) = &r.phase {
            let key = serde_json::to_value(f)
                .ok()
                .and_then(|v| v.get("reason").and_then(|s| s.as_str()).map(String::from))
                .unwrap_or_else(|| "failed".into());
            *failures.entry(key).or_insert(0) += 1;
        }
    }
    let frames: f64 = runs.iter().map(|r| r.frames as f64).sum();
    let cpu: Option<f64> = runs.iter().map(|r| r.cpu_s).sum();
    let pixels: f64 = runs.iter().map(|r| r.pixels as f64).sum();
    MethodSummary {
        method: method.name().into(),
        runs: runs.len(),
        mean_error_m: errors.iter().sum::<f64>() / n,
        median_error_m: median,
        max_error_m: errors.last().copied().unwrap_or(0.0),
        p95_error_m: pick(0.95),
        mean_heading_error_deg: runs.iter().map(|r| r.heading_error_deg).sum::<f64>() / n,
        max_heading_error_deg: runs.iter().map(|r| r.heading_error_deg).fold(0.0, f64::max),
        success_rate: runs.iter().filter(|r| r.success).count() as f64 / n,
        docked_rate: runs.iter().filter(|r| r.phase == Phase::Docked).count() as f64 / n,
        mean_time_s: runs.iter().map(|r| r.time_s).sum::<f64>() / n,
        improvement_pct: None,
        failures,
        mean_frames: frames / n,
        mean_pixels_per_frame: if frames > 0.0 { pixels / frames } else { 0.0 },
        wall_s,
        threads,
        dockings_per_wall_s_per_thread: if wall_s > 0.0 {
            runs.len() as f64 / wall_s / threads.max(1) as f64
        } else {
            0.0
        },
        dockings_per_s_per_core: cpu.filter(|c| *c > 0.0).map(|c| runs.len() as f64 / c),
        mean_cpu_s: cpu.map(|c| c / n),
    }
}

/// Fills `improvement_pct` from the control method's mean error, when it is in the list.
pub fn add_improvements(summaries: &mut [MethodSummary]) {
    let Some(control) = summaries
        .iter()
        .find(|s| s.method == Method::Control.name())
        .map(|s| s.mean_error_m)
    else {
        return;
    };
    for s in summaries.iter_mut() {
        s.improvement_pct =
            (s.mean_error_m > 0.0).then(|| (control - s.mean_error_m) / s.mean_error_m * 100.0);
    }
}
