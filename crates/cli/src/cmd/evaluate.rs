//! `tagtrail evaluate`: judge runs from their trace files against an ideal path, rank them,
//! and write the metrics (JSON, CSV) and the judge's page.
//!
//! Contract: `--json` holds `{"runs":[{"file","rank","finished","completion",
//! "mean_deviation_cm","max_deviation_cm","off_track_s","skipped_cm","time_s",...}]}` in
//! rank order (see `tagtrail_report::metrics_doc`). A trace that cannot be read or judged is
//! reported on stderr and listed with `"rank": null` and an `"error"`; the others are still
//! judged and ranked, and the exit status is 1. A broken ideal path is an error (status 2).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use tagtrail_evaluate::{
    EvaluateConfig, Evaluator, GraphOptions, RankRule, RunResult, Sample, Trace, TrackGraph, rank,
};
use tagtrail_geometry::nalgebra::Point2;
use tagtrail_io::trace::{
    IdealFormat, IdealOptions, LengthUnit, PixelFrame, read_ideal, read_trace,
};
use tagtrail_report::{RunEntry, Summary};

/// How the ideal path is read and the runs are judged (shared with `tagtrail rank`).
#[derive(clap::Args, Clone)]
pub struct JudgeArgs {
    /// The ideal path: an e-Yantra ideal file (x_cm y_cm prev next branch), its unsampled
    /// pixel file, a CSV or JSON polyline/graph, an SVG, or a layout with a track.
    #[arg(long, value_name = "FILE")]
    pub ideal: String,
    /// Format of --ideal: auto, eyantra, eyantra-pixels, csv, json, svg, layout.
    #[arg(long, default_value = "auto", value_name = "FORMAT")]
    pub ideal_format: IdealFormat,
    /// Width of the line for files that do not carry it, cm (the e-Yantra 2012 line measures
    /// 2.01 cm on the arena artwork).
    #[arg(long, default_value_t = 2.0, value_name = "CM")]
    pub line_width_cm: f64,
    /// Pixel files: centimetres per pixel.
    #[arg(long, default_value_t = 0.03527, value_name = "CM")]
    pub pixel_scale_cm: f64,
    /// Pixel files: pixel coordinates X,Y of the world origin (x right, pixel y down).
    #[arg(long, default_value = "1,4855", value_name = "X,Y")]
    pub pixel_origin: String,
    /// SVG ideal paths: width of the drawing's viewBox, cm (default: its own width/height).
    #[arg(long, value_name = "CM")]
    pub svg_width_cm: Option<f64>,
    /// Start node id (default: the file's first branch's first node).
    #[arg(long, value_name = "NODE")]
    pub start: Option<u32>,
    /// Finish node id (default: the file's last branch's last node).
    #[arg(long, value_name = "NODE")]
    pub finish: Option<u32>,
    /// Unit of the traces' coordinates when their header does not say.
    #[arg(long, default_value = "cm", value_name = "UNIT")]
    pub trace_units: LengthUnit,
    /// On-track tolerance, cm (default: half the line width + --localization-cm).
    #[arg(long, value_name = "CM")]
    pub tolerance_cm: Option<f64>,
    /// Localisation uncertainty added to the half-width for the default tolerance, cm.
    #[arg(long, default_value_t = 1.0, value_name = "CM")]
    pub localization_cm: f64,
    /// Half-width of the following corridor, cm: track counts as covered where a sample
    /// projects onto it from at most this far, and is skipped only where the run leaves the
    /// corridor and comes back farther along (default: two line widths, at least the
    /// tolerance).
    #[arg(long, value_name = "CM")]
    pub corridor_cm: Option<f64>,
    /// Excursions shorter than this are not episodes, s.
    #[arg(long, default_value_t = 0.2, value_name = "S")]
    pub min_episode_s: f64,
    /// Start zone: how far along the route the robot may stand at the start, cm; the clock
    /// starts when it leaves the zone.
    #[arg(long, default_value_t = 10.0, value_name = "CM")]
    pub start_zone_cm: f64,
    /// Finish zone: a run is finished when it comes this close to the finish node, cm.
    #[arg(long, default_value_t = 10.0, value_name = "CM")]
    pub finish_zone_cm: f64,
    /// The point judged relative to the robot marker, FORWARD[,LEFT] cm in the robot frame
    /// (e.g. its line sensor ahead of the marker); uses each sample's heading.
    #[arg(long, value_name = "F[,L]", allow_hyphen_values = true)]
    pub reference_offset_cm: Option<String>,
    /// Correct every trace by its registration (similarity fit onto the line) before judging.
    #[arg(long)]
    pub register: bool,
    /// Warn when the registration moves the track by more than this, cm.
    #[arg(long, default_value_t = 0.5, value_name = "CM")]
    pub register_warn_cm: f64,
    /// Ranking rule inside the finished / unfinished groups: keys in order
    /// (skipped, error, time, mean_deviation, off_track, completion), or
    /// `weighted:skipped=1,error=0.05,time=0.5` (weights per cm, cm·s, s).
    #[arg(long, default_value = "skipped,error,time", value_name = "RULE")]
    pub rank_rule: RankRule,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Trace files (e-Yantra CSV `frame, heading_deg, x_cm, y_cm, time_s`, with or without
    /// a header row).
    #[arg(required = true, value_name = "TRACES")]
    pub traces: Vec<PathBuf>,
}

/// Arguments of `tagtrail evaluate`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    judge: JudgeArgs,
    /// Write the metrics JSON here (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write the metrics CSV here.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Write the judge's page (self-contained HTML) here.
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
}

/// The judged runs, in rank order, ready for the report.
pub struct Judged {
    /// The evaluator (track, route, config).
    pub evaluator: Evaluator,
    /// One per trace: file, outcome, reader warnings.
    pub runs: Vec<(String, Result<RunResult, String>, Vec<String>)>,
    /// Ranks, by index into `runs`.
    pub ranks: Vec<Option<tagtrail_evaluate::Ranked>>,
    /// The order to show them in.
    pub order: Vec<usize>,
    /// Graph warnings.
    pub graph_warnings: Vec<String>,
}

impl Judged {
    /// The report's view.
    pub fn entries(&self) -> Vec<RunEntry<'_>> {
        self.order
            .iter()
            .map(|&i| {
                let (file, outcome, notes) = &self.runs[i];
                RunEntry {
                    file: file.clone(),
                    outcome: outcome.as_ref().map_err(|e| e.clone()),
                    ranked: self.ranks[i].clone(),
                    notes: notes.clone(),
                }
            })
            .collect()
    }

    /// The report's summary.
    pub fn summary(&self, a: &JudgeArgs) -> Summary<'_> {
        Summary {
            title: "tagtrail: line-follower runs judged".into(),
            ideal: a.ideal.clone(),
            graph: self.evaluator.graph(),
            route_length_m: self.evaluator.route().length(),
            tolerance_m: self.evaluator.tolerance(),
            corridor_m: self.evaluator.corridor(),
            rule: a.rank_rule.to_string(),
            registration_applied: a.register,
            generator: format!("tagtrail {}", env!("CARGO_PKG_VERSION")),
            graph_warnings: self.graph_warnings.clone(),
        }
    }

    /// Number of traces that could not be judged.
    pub fn failed(&self) -> usize {
        self.runs.iter().filter(|r| r.1.is_err()).count()
    }
}

/// Loads the ideal path into a graph (errors name the file).
pub fn load_graph(a: &JudgeArgs) -> Result<(TrackGraph, Vec<String>)> {
    let (ox, oy) = parse_pair(&a.pixel_origin).context("--pixel-origin")?;
    let opts = IdealOptions {
        format: a.ideal_format,
        line_width_m: a.line_width_cm / 100.0,
        pixels: PixelFrame {
            cm_per_px: a.pixel_scale_cm,
            x0_px: ox,
            y0_px: oy,
        },
        svg_width_m: a.svg_width_cm.map(|w| w / 100.0),
        ..Default::default()
    };
    let ideal = read_ideal(&a.ideal, &opts)?;
    let mut graph = TrackGraph::from_track(
        &ideal.track,
        Some(&ideal.branch_ids),
        GraphOptions::default(),
    )
    .with_context(|| format!("{}: the ideal path", a.ideal))?;
    if a.start.is_some() || a.finish.is_some() {
        let s = a.start.unwrap_or(graph.nodes()[graph.start()].id);
        let f = a.finish.unwrap_or(graph.nodes()[graph.finish()].id);
        graph = graph
            .with_course(s, f)
            .with_context(|| format!("{}: --start/--finish", a.ideal))?;
    }
    let mut warnings = ideal.warnings;
    warnings.extend(graph.warnings().iter().cloned());
    Ok((graph, warnings))
}

/// `X,Y` as two numbers.
pub fn parse_pair(s: &str) -> Result<(f64, f64)> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("`{s}` is not X,Y"))?;
    if v.len() != 2 {
        bail!("`{s}` is not X,Y");
    }
    Ok((v[0], v[1]))
}

fn config(a: &JudgeArgs) -> Result<EvaluateConfig> {
    let mut c = EvaluateConfig {
        tolerance_m: a.tolerance_cm.map(|t| t / 100.0),
        localization_m: a.localization_cm / 100.0,
        corridor_m: a.corridor_cm.map(|c| c / 100.0),
        min_episode_s: a.min_episode_s,
        ..Default::default()
    };
    c.course.start_zone_m = a.start_zone_cm / 100.0;
    c.course.finish_zone_m = a.finish_zone_cm / 100.0;
    c.registration.apply = a.register;
    c.registration.warn_m = a.register_warn_cm / 100.0;
    if let Some(o) = &a.reference_offset_cm {
        let (f, l) = if o.contains(',') {
            parse_pair(o).context("--reference-offset-cm")?
        } else {
            (
                o.trim()
                    .parse()
                    .with_context(|| format!("--reference-offset-cm: `{o}` is not a number"))?,
                0.0,
            )
        };
        c.trace.reference_offset_m = [f / 100.0, l / 100.0];
    }
    Ok(c)
}

/// Reads one trace file into a trace (reader warnings name its lines).
fn load_trace(path: &Path, unit: LengthUnit) -> Result<(Trace, Vec<String>), String> {
    let f = read_trace(path, unit).map_err(|e| e.to_string())?;
    let samples = f
        .rows
        .iter()
        .map(|r| Sample {
            frame: r.frame,
            t: r.t,
            p: Point2::new(r.x, r.y),
            heading: r.heading,
        })
        .collect();
    let trace = Trace::new(samples).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((trace, f.warnings))
}

/// Judges every trace (in parallel) and ranks them.
pub fn judge(a: &JudgeArgs) -> Result<Judged> {
    let (graph, graph_warnings) = load_graph(a)?;
    for w in &graph_warnings {
        eprintln!("tagtrail: {}: {w}", a.ideal);
    }
    let evaluator = Evaluator::new(graph, config(a)?)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()?;
    let runs: Vec<(String, Result<RunResult, String>, Vec<String>)> = pool.install(|| {
        use rayon::prelude::*;
        a.traces
            .par_iter()
            .map(|p| {
                let file = p.display().to_string();
                match load_trace(p, a.trace_units) {
                    Ok((trace, notes)) => {
                        let r = evaluator
                            .evaluate(&trace)
                            .map_err(|e| format!("{file}: {e}"));
                        (file, r, notes)
                    }
                    Err(e) => (file, Err(e), vec![]),
                }
            })
            .collect()
    });
    for (file, r, notes) in &runs {
        for n in notes {
            eprintln!("tagtrail: {file}: {n}");
        }
        match r {
            Ok(res) => {
                res.warnings
                    .iter()
                    .for_each(|w| eprintln!("tagtrail: {file}: {w}"));
                if let Some(fit) = res.registration.filter(|f| f.warn) {
                    let t = fit.transform;
                    eprintln!(
                        "tagtrail: {file}: the trace and the ideal path differ by a similarity (scale {:.4}, rotation {:.2} deg, shift ({:.2}, {:.2}) cm) that moves the track by up to {:.1} cm: {}",
                        t.scale,
                        t.rotation.to_degrees(),
                        t.translation[0] * 100.0,
                        t.translation[1] * 100.0,
                        fit.max_shift_m * 100.0,
                        if res.registered {
                            "corrected"
                        } else {
                            "not corrected (a mis-registered ideal file? --register corrects it)"
                        }
                    );
                }
            }
            Err(e) => eprintln!("tagtrail: error: {e}"),
        }
    }
    let ok: Vec<usize> = (0..runs.len()).filter(|&i| runs[i].1.is_ok()).collect();
    let metrics: Vec<&tagtrail_evaluate::RunMetrics> = ok
        .iter()
        .map(|&i| &runs[i].1.as_ref().expect("ok").metrics)
        .collect();
    let ranked = rank(&metrics, &a.rank_rule);
    let mut ranks = vec![None; runs.len()];
    let mut order = Vec::with_capacity(runs.len());
    for r in ranked {
        let i = ok[r.index];
        order.push(i);
        ranks[i] = Some(r);
    }
    order.extend((0..runs.len()).filter(|i| runs[*i].1.is_err()));
    Ok(Judged {
        evaluator,
        runs,
        ranks,
        order,
        graph_warnings,
    })
}

/// The ranking as a table for the terminal.
pub fn table(j: &Judged) -> String {
    let mut s = format!(
        "route {:.1} cm, tolerance {:.2} cm, corridor {:.1} cm\n{:>4}  {:<28} {:>8} {:>6} {:>9} {:>9} {:>9} {:>8} {:>7} {:>7} {:>7} {:>4}\n",
        j.evaluator.route().length() * 100.0,
        j.evaluator.tolerance() * 100.0,
        j.evaluator.corridor() * 100.0,
        "rank",
        "run",
        "finished",
        "start",
        "complete",
        "skip cm",
        "err cm.s",
        "time s",
        "mean",
        "max",
        "off s",
        "epis"
    );
    for &i in &j.order {
        let (file, r, _) = &j.runs[i];
        match r {
            Ok(res) => {
                let m = &res.metrics;
                let k = j.ranks[i].as_ref().map_or("-".into(), |k| {
                    format!("{}{}", k.rank, if k.tied { "=" } else { "" })
                });
                s.push_str(&format!(
                    "{k:>4}  {file:<28} {:>8} {:>6} {:>8.1}% {:>9.1} {:>9.1} {:>8.2} {:>7.2} {:>7.2} {:>7.1} {:>4}\n",
                    if m.finished { "yes" } else { "no" },
                    if m.start_valid { "ok" } else { "bad" },
                    m.completion * 100.0,
                    m.skipped_m * 100.0,
                    m.accumulated_error_m_s * 100.0,
                    m.time_s,
                    m.mean_deviation_m * 100.0,
                    m.max_deviation_m * 100.0,
                    m.off_track_s,
                    m.episodes
                ));
            }
            Err(_) => s.push_str(&format!(
                "{:>4}  {file:<28} not evaluated (see above)\n",
                "-"
            )),
        }
    }
    s
}

/// Writes text to a file, or stdout for `-`.
pub fn write_out(path: &Path, text: &str) -> Result<()> {
    if path.as_os_str() == "-" {
        println!("{text}");
        return Ok(());
    }
    if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    let j = judge(&args.judge)?;
    let entries = j.entries();
    let summary = j.summary(&args.judge);
    if args.json.as_ref().is_none_or(|p| p.as_os_str() != "-") {
        print!("{}", table(&j));
    }
    if let Some(p) = &args.json {
        write_out(p, &tagtrail_report::metrics_json(&summary, &entries))?;
    }
    if let Some(p) = &args.csv {
        write_out(p, &tagtrail_report::metrics_csv(&entries))?;
    }
    if let Some(p) = &args.report {
        write_out(p, &tagtrail_report::report_html(&summary, &entries, 100))?;
        eprintln!("tagtrail: wrote {}", p.display());
    }
    Ok(if j.failed() > 0 { 1 } else { 0 })
}
