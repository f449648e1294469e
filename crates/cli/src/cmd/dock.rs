//! `tagtrail dock simulate`: closed-loop docking runs in the rendered simulator, the seed's
//! Table 1 and more.
//!
//! `tagtrail dock simulate --method straight|manhattan|curvature|best|all --runs N [--seed S]
//! [--json results.json] [--report dock.html] [--threads T]`. The SLAM-only `control` runs
//! with every choice. See `docs/dock.md`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use tagtrail_dock::sim::report::{report_html, table_rows};
use tagtrail_dock::sim::{SimConfig, batch, simulate, summarize, thread_cpu};
use tagtrail_dock::{DockConfig, Method, PerceptionConfig};

/// Arguments of `tagtrail dock`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    sub: Sub,
}

#[derive(clap::Subcommand)]
enum Sub {
    /// Simulate dockings: every frame rendered, detected and solved; slip, latency, drops.
    Simulate(SimulateArgs),
}

#[derive(clap::Args)]
struct SimulateArgs {
    /// Method: straight, manhattan, curvature, best or all (control always runs too).
    #[arg(long, default_value = "all")]
    method: String,
    /// Runs per method.
    #[arg(long, default_value_t = 100)]
    runs: usize,
    /// Seed of the batch (run i uses a seed derived from it; starts are shared by methods).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the summaries as JSON here.
    #[arg(long, value_name = "results.json")]
    json: Option<PathBuf>,
    /// Write an HTML report (table, trajectories, error distributions) here.
    #[arg(long, value_name = "dock.html")]
    report: Option<PathBuf>,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

/// Runs `tagtrail dock`.
pub fn run(args: Args) -> Result<i32> {
    match args.sub {
        Sub::Simulate(a) => simulate_cmd(a),
    }
}

fn simulate_cmd(a: SimulateArgs) -> Result<i32> {
    let methods: Vec<Method> = match a.method.as_str() {
        "all" => Method::ALL.to_vec(),
        name => {
            let m: Method = name.parse()?;
            if m == Method::Control {
                vec![m]
            } else {
                vec![Method::Control, m]
            }
        }
    };
    if a.runs == 0 {
        anyhow::bail!("--runs must be at least 1");
    }
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = a.threads {
        builder = builder.num_threads(t);
    }
    let pool = builder.build().context("starting the worker threads")?;
    let threads = pool.current_num_threads();
    let (sim, cfg, per) = (
        SimConfig::default(),
        DockConfig::default(),
        PerceptionConfig::default(),
    );
    let mut summaries = Vec::new();
    let mut all_runs = Vec::new();
    for m in methods {
        let (runs, wall) = pool
            .install(|| simulate(&sim, &cfg, &per, m, a.runs, a.seed, Some(&thread_cpu)))
            .with_context(|| format!("simulating {}", m.name()))?;
        summaries.push(summarize(m, &runs, wall, threads));
        all_runs.push(runs);
    }
    batch::add_improvements(&mut summaries);
    print_table(&table_rows(&summaries));
    for s in summaries.iter().filter(|s| !s.failures.is_empty()) {
        println!("failures of {}: {:?}", s.method, s.failures);
    }
    if let Some(path) = &a.json {
        let doc = serde_json::json!({
            "seed": a.seed,
            "runs": a.runs,
            "threads": threads,
            "methods": summaries,
            "sim": sim,
            "controller": cfg,
        });
        let text = serde_json::to_string_pretty(&doc)?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &a.report {
        let title = format!(
            "Docking simulation: {} runs per method, seed {}",
            a.runs, a.seed
        );
        let html = report_html(&summaries, &all_runs, 25, &title);
        std::fs::write(path, html).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(0)
}

fn print_table(rows: &[Vec<String>]) {
    let cols = rows.first().map_or(0, |r| r.len());
    let widths: Vec<usize> = (0..cols)
        .map(|c| rows.iter().map(|r| r[c].len()).max().unwrap_or(0))
        .collect();
    for r in rows {
        let line: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(c, v)| {
                if c == 0 {
                    format!("{v:<w$}", w = widths[c])
                } else {
                    format!("{v:>w$}", w = widths[c])
                }
            })
            .collect();
        println!("{}", line.join("  "));
    }
}
