//! `tagtrail rank`: judge and rank many runs and write a report directory: `index.html`
//! (the judge's page), `metrics.json`, `metrics.csv`, and per run `plots/NN-NAME-map.svg`
//! and `-deviation.svg` (and PNGs unless `--no-png`). Exit status as `tagtrail evaluate`.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::evaluate::{JudgeArgs, judge, table, write_out};

/// Arguments of `tagtrail rank`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    judge: JudgeArgs,
    /// The report directory (created).
    #[arg(long, value_name = "DIR")]
    report: PathBuf,
    /// Only SVG plots (PNGs take ~0.1 s per run to rasterise).
    #[arg(long)]
    no_png: bool,
    /// Plots for at most this many runs (the best ranked), in the page and in plots/.
    #[arg(long, default_value_t = 100)]
    max_plots: usize,
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    let j = judge(&args.judge)?;
    let entries = j.entries();
    let summary = j.summary(&args.judge);
    print!("{}", table(&j));
    let dir = &args.report;
    std::fs::create_dir_all(dir.join("plots"))
        .with_context(|| format!("creating {}", dir.display()))?;
    write_out(
        &dir.join("index.html"),
        &tagtrail_report::report_html(&summary, &entries, args.max_plots),
    )?;
    write_out(
        &dir.join("metrics.json"),
        &tagtrail_report::metrics_json(&summary, &entries),
    )?;
    write_out(
        &dir.join("metrics.csv"),
        &tagtrail_report::metrics_csv(&entries),
    )?;
    for (k, e) in entries.iter().enumerate().take(args.max_plots) {
        let Ok(r) = e.outcome else { continue };
        let stem = std::path::Path::new(&e.file)
            .file_stem()
            .map_or("run".into(), |s| s.to_string_lossy().into_owned());
        let base = format!("{:02}-{stem}", k + 1);
        let map = tagtrail_report::track_plot(
            summary.graph,
            r,
            &format!("{}: trace coloured by deviation", e.file),
            900.0,
        );
        let dev = tagtrail_report::deviation_plot(
            r,
            &format!("{}: deviation from the line", e.file),
            1200.0,
            300.0,
        );
        for (name, svg) in [("map", &map), ("deviation", &dev)] {
            let p = dir.join("plots").join(format!("{base}-{name}.svg"));
            write_out(&p, svg)?;
            if !args.no_png {
                let png = tagtrail_report::svg_to_png(svg, 1.5, name)?;
                let p = p.with_extension("png");
                std::fs::write(&p, png).with_context(|| format!("writing {}", p.display()))?;
            }
        }
    }
    eprintln!("tagtrail: wrote {}", dir.join("index.html").display());
    Ok(if j.failed() > 0 { 1 } else { 0 })
}
