//! `tagtrail demo`: a whole competition judged end to end on the built-in example, with the
//! same subcommands a user runs (`markers arena`, `calibrate arena`, `localize`, `rank`), and
//! every stage checked against the renderer's exact truth.
//!
//! Exit codes: 0 every check passed; 1 the demo ran but a check failed (printed); 2 error.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Parser;
use serde_json::json;
use tagtrail_demo::{RobotPose, RunKind, Scenario, camera_error, film, trace_error};
use tagtrail_io::trace::{TraceRow, write_trace};

use super::evaluate::{JudgeArgs, judge};

/// Arguments of `tagtrail demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder (created; its demo files are overwritten).
    #[arg(long, default_value = "tagtrail-demo", value_name = "DIR")]
    out: PathBuf,
    /// Runs to film, 1–4, in this order: good, wobbling, shortcut, stops.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u8).range(1..=4))]
    runs: u8,
    /// Smaller and shorter videos (960x540 at 4 fps): about a minute on 2 cores.
    #[arg(long)]
    quick: bool,
}

/// What each stage must reach against the truth for the demo to pass. Localization: the
/// issue's clean-render targets (mean 0.07 cm, max 0.2 cm, heading 0.1°) loosened for the
/// demo's phone-like noise, blur and low-bitrate H.264; calibration: an arena seen only at its
/// edges pins the principal point to about a pixel.
struct Limits {
    focal_rel: f64,
    principal_px: f64,
    model_mean_px: f64,
    mean_cm: f64,
    max_cm: f64,
    heading_deg: f64,
    completion: f64,
    skipped_cm: f64,
}

const LIMITS: Limits = Limits {
    focal_rel: 0.005,
    principal_px: 2.0,
    model_mean_px: 1.5,
    mean_cm: 0.1,
    max_cm: 0.5,
    heading_deg: 0.2,
    completion: 0.01,
    skipped_cm: 2.0,
};

/// Runs a subcommand's `run` with its arguments as typed on the command line (`argv[0]` is
/// the subcommand's name).
fn sub<A: clap::Args>(argv: &[String], run: fn(A) -> Result<i32>) -> Result<i32> {
    let cmd = A::augment_args(clap::Command::new("tagtrail"));
    let matches = cmd
        .try_get_matches_from(argv.iter().cloned())
        .with_context(|| format!("demo: arguments {argv:?}"))?;
    let args = A::from_arg_matches(&matches)?;
    eprintln!("\n$ tagtrail {}", argv.join(" "));
    run(args)
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn bar(len: usize, what: &str) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::new(len as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:>24} [{elapsed_precise}] {wide_bar} {pos}/{len} frames {per_sec} ETA {eta}",
        )
        .expect("valid template"),
    );
    b.set_message(what.to_string());
    b
}

fn film_to(spec: tagtrail_render::SequenceSpec, what: &str, out: &Path) -> Result<Vec<RobotPose>> {
    let total = spec.frames.unwrap_or(0);
    let b = bar(total, what);
    let (written, robot) = film(spec, what, out, &mut |done, _| b.set_position(done as u64))?;
    b.finish_and_clear();
    eprintln!(
        "tagtrail: filmed {} ({} frames, {:.1} Mbit/s H.264)",
        out.display(),
        written.frames,
        written.bitrate_bps / 1e6
    );
    Ok(robot)
}

/// Wall time of each stage, printed as it ends and kept for the summary.
struct Clock {
    t0: std::time::Instant,
    last: std::time::Instant,
    stages: Vec<(&'static str, f64)>,
}

impl Clock {
    fn new() -> Self {
        let now = std::time::Instant::now();
        Clock {
            t0: now,
            last: now,
            stages: vec![],
        }
    }

    fn end(&mut self, stage: &'static str) {
        let now = std::time::Instant::now();
        let s = (now - self.last).as_secs_f64();
        self.last = now;
        eprintln!("  ({stage}: {s:.1} s)");
        self.stages.push((stage, s));
    }
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    let mut clock = Clock::new();
    let t0 = clock.t0;
    let out = &args.out;
    for d in ["videos", "traces", "truth"] {
        std::fs::create_dir_all(out.join(d))
            .with_context(|| format!("creating {}", out.join(d).display()))?;
    }
    let scenario = Scenario::new(args.quick);
    let kinds = &RunKind::ALL[..args.runs as usize];
    let mut failures: Vec<String> = vec![];
    let mut check = |ok: bool, what: String| {
        eprintln!("  {} {what}", if ok { "ok  " } else { "FAIL" });
        if !ok {
            failures.push(what);
        }
    };

    // 1. The arena: a printable PDF at its exact size, and its layout file.
    eprintln!("== 1. arena");
    let arena = out.join("arena.toml");
    let layout = scenario.layout();
    tagtrail_io::layout::save_layout(&arena, &layout)?;
    sub(
        &[
            "markers".into(),
            "arena".into(),
            s(&arena),
            "--full-size".into(),
            "-o".into(),
            s(&out.join("arena.pdf")),
        ],
        super::markers::run,
    )?;

    // 2. Film: the calibration sweep and one tripod video per run.
    clock.end("arena");
    eprintln!("\n== 2. filming ({} camera, 65° across)", {
        let c = &scenario.camera;
        format!("{}x{}", c.width, c.height)
    });
    let calib_video = out.join("videos/calibration.mp4");
    film_to(scenario.sweep_spec(), "calibration sweep", &calib_video)?;
    let mut runs = vec![];
    for (i, &kind) in kinds.iter().enumerate() {
        let (path, frames) = scenario.design(kind)?;
        let video = out.join(format!("videos/run-{}-{}.mp4", i + 1, kind.name()));
        let truth = film_to(
            scenario.tripod_spec(&path, frames, i),
            &format!("run {} ({})", i + 1, kind.name()),
            &video,
        )?;
        // The truth as a trace file, judged like the others for the evaluation check.
        let truth_csv = out.join(format!("truth/run-{}-{}.csv", i + 1, kind.name()));
        let rows: Vec<TraceRow> = truth
            .iter()
            .map(|r| TraceRow {
                line: 0,
                frame: r.frame as i64,
                heading: r.heading,
                x: r.x,
                y: r.y,
                t: r.t,
            })
            .collect();
        write_trace(&truth_csv, &rows)?;
        runs.push((kind, video, truth, truth_csv));
    }

    // 3. Calibrate the phone from the arena markers of the sweep.
    clock.end("filming");
    eprintln!("\n== 3. calibration");
    let camera_yml = out.join("camera.yml");
    sub(
        &[
            "calibrate".into(),
            "arena".into(),
            "--layout".into(),
            s(&arena),
            "-o".into(),
            s(&camera_yml),
            s(&calib_video),
        ],
        super::calibrate::run,
    )?;
    let est = tagtrail_io::camera::read_camera(&camera_yml, None)?.camera;
    let ce = camera_error(&scenario.camera, &est);
    eprintln!("against the true camera:");
    check(
        ce.fx_rel.abs().max(ce.fy_rel.abs()) <= LIMITS.focal_rel,
        format!(
            "focal length {:+.3}% / {:+.3}% (fx / fy; limit {}%)",
            ce.fx_rel * 100.0,
            ce.fy_rel * 100.0,
            LIMITS.focal_rel * 100.0
        ),
    );
    check(
        ce.cx_px.abs().max(ce.cy_px.abs()) <= LIMITS.principal_px
            && ce.mean_model_px <= LIMITS.model_mean_px,
        format!(
            "principal point {:+.2} / {:+.2} px (limit {} px); whole model mean {:.3} px (limit {} px), max {:.3} px over the image",
            ce.cx_px,
            ce.cy_px,
            LIMITS.principal_px,
            ce.mean_model_px,
            LIMITS.model_mean_px,
            ce.max_model_px
        ),
    );

    // 4. Localize every run (fixed camera: the tripod).
    clock.end("calibration");
    eprintln!("\n== 4. localization");
    let mut traces = vec![];
    let mut loc_errors = vec![];
    for (i, (kind, video, truth, _)) in runs.iter().enumerate() {
        let csv = out.join(format!("traces/run-{}-{}.csv", i + 1, kind.name()));
        let json_path = out.join(format!("traces/run-{}-{}.json", i + 1, kind.name()));
        sub(
            &[
                "localize".into(),
                "--arena".into(),
                s(&arena),
                "--camera".into(),
                s(&camera_yml),
                "--fixed-camera".into(),
                "--video".into(),
                s(video),
                "-o".into(),
                s(&csv),
                "--json".into(),
                s(&json_path),
            ],
            super::localize::run,
        )?;
        let text = std::fs::read_to_string(&json_path)
            .with_context(|| format!("reading {}", json_path.display()))?;
        let trace: tagtrail_localize::Trace = serde_json::from_str(&text)
            .with_context(|| format!("reading {}", json_path.display()))?;
        let located: Vec<(u64, f64, f64, f64)> = trace
            .ok_estimates()
            .map(|(r, e)| (r.frame, e.x, e.y, e.heading))
            .collect();
        let te = trace_error(truth, &located);
        check(
            te.located == te.frames
                && te.mean_m * 100.0 <= LIMITS.mean_cm
                && te.max_m * 100.0 <= LIMITS.max_cm
                && te.heading_mean_rad.to_degrees() <= LIMITS.heading_deg,
            format!(
                "run {} ({}): {}/{} frames located; position error mean {:.3} cm, max {:.3} cm; heading mean {:.3}°, max {:.3}°",
                i + 1,
                kind.name(),
                te.located,
                te.frames,
                te.mean_m * 100.0,
                te.max_m * 100.0,
                te.heading_mean_rad.to_degrees(),
                te.heading_max_rad.to_degrees()
            ),
        );
        loc_errors.push(te);
        traces.push(csv);
    }

    // 5. Judge and rank: the report, then the same judging of the true paths as a check.
    clock.end("localization");
    eprintln!("\n== 5. judging");
    let report = out.join("report");
    let mut argv: Vec<String> = vec![
        "rank".into(),
        "--ideal".into(),
        s(&arena),
        "--report".into(),
        s(&report),
    ];
    argv.extend(traces.iter().map(|p| s(p)));
    sub(&argv, super::rank::run)?;
    let judge_files = |files: Vec<String>| -> Result<_> {
        let mut argv = vec!["tagtrail".to_string(), "--ideal".into(), s(&arena)];
        argv.extend(files);
        let a = JudgeWrap::try_parse_from(argv)?.judge;
        judge(&a)
    };
    let video_j = judge_files(traces.iter().map(|p| s(p)).collect())?;
    let truth_j = judge_files(runs.iter().map(|r| s(&r.3)).collect())?;
    eprintln!("\nagainst the judging of the true paths:");
    let mut ranking = vec![];
    for (i, (kind, ..)) in runs.iter().enumerate() {
        let (Ok(v), Ok(t)) = (&video_j.runs[i].1, &truth_j.runs[i].1) else {
            bail!("run {} could not be judged", i + 1);
        };
        let (v, t) = (&v.metrics, &t.metrics);
        check(
            v.finished == t.finished
                && (v.completion - t.completion).abs() <= LIMITS.completion
                && (v.skipped_m - t.skipped_m).abs() * 100.0 <= LIMITS.skipped_cm,
            format!(
                "run {} ({}): finished {} (truth {}), completion {:.1}% (truth {:.1}%), skipped {:.1} cm (truth {:.1}), mean deviation {:.2} cm (truth {:.2})",
                i + 1,
                kind.name(),
                v.finished,
                t.finished,
                v.completion * 100.0,
                t.completion * 100.0,
                v.skipped_m * 100.0,
                t.skipped_m * 100.0,
                v.mean_deviation_m * 100.0,
                t.mean_deviation_m * 100.0
            ),
        );
        ranking.push(video_j.ranks[i].as_ref().map(|r| r.rank));
    }
    let designed: Vec<Option<usize>> = (1..=runs.len()).map(Some).collect();
    check(
        ranking == designed,
        format!(
            "ranking {:?} is the designed order {:?} ({})",
            ranking,
            designed,
            kinds
                .iter()
                .map(|k| k.describe())
                .collect::<Vec<_>>()
                .join("; ")
        ),
    );

    clock.end("judging");

    // 6. Summary.
    let summary = json!({
        "quick": args.quick,
        "camera": {"truth": scenario.camera, "estimate": est, "error": ce},
        "runs": runs.iter().enumerate().map(|(i, (kind, video, _, truth_csv))| json!({
            "run": i + 1,
            "kind": kind.name(),
            "video": s(video),
            "trace": s(&traces[i]),
            "truth": s(truth_csv),
            "rank": ranking[i],
            "localization_error": loc_errors[i],
        })).collect::<Vec<_>>(),
        "failures": failures,
        "seconds": t0.elapsed().as_secs_f64(),
        "stage_seconds": clock.stages.iter().map(|(k, v)| json!({"stage": k, "seconds": v})).collect::<Vec<_>>(),
    });
    let summary_path = out.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", summary_path.display()))?;
    eprintln!(
        "\n== done in {:.0} s: {}\n  arena      {}  (print at 100%) and {}\n  videos     {}\n  camera     {}\n  traces     {}\n  report     {}\n  summary    {}",
        t0.elapsed().as_secs_f64(),
        if failures.is_empty() {
            "every check passed".to_string()
        } else {
            format!("{} check(s) FAILED", failures.len())
        },
        out.join("arena.pdf").display(),
        arena.display(),
        out.join("videos").display(),
        camera_yml.display(),
        out.join("traces").display(),
        report.join("index.html").display(),
        summary_path.display()
    );
    Ok(if failures.is_empty() { 0 } else { 1 })
}

#[derive(Parser)]
struct JudgeWrap {
    #[command(flatten)]
    judge: JudgeArgs,
}
