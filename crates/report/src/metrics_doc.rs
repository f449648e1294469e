//! The metrics of all runs as JSON (the CLI contract) and CSV. Centimetres, seconds,
//! degrees; fractions in 0..1.
//!
//! JSON: `{"generator", "ideal", "route_length_cm", "tolerance_cm", "rank_rule",
//! "registration_applied", "runs": [{"file", "rank", "finished", "completion",
//! "mean_deviation_cm", "max_deviation_cm", "off_track_s", "skipped_cm", "time_s", ...}]}`,
//! runs in rank order; a run that could not be evaluated has `"rank": null` and `"error"`.

use serde_json::{Value, json};
use tagtrail_evaluate::RunResult;

use crate::model::{RunEntry, Summary};

/// Rounds to `d` decimals (so the JSON shows the report's resolution, not float noise).
fn r(v: f64, d: i32) -> f64 {
    let k = 10f64.powi(d);
    (v * k).round() / k
}

fn cm(v: f64) -> f64 {
    r(v * 100.0, 3)
}

/// The JSON entry of one run.
pub fn run_json(e: &RunEntry) -> Value {
    let res: &RunResult = match e.outcome {
        Ok(res) => res,
        Err(ref msg) => {
            return json!({"file": e.file, "rank": null, "error": msg, "warnings": e.notes});
        }
    };
    let m = &res.metrics;
    let reg = res.registration.map(|f| {
        json!({
            "scale": r(f.transform.scale, 6),
            "rotation_deg": r(f.transform.rotation.to_degrees(), 4),
            "shift_cm": [cm(f.transform.translation[0]), cm(f.transform.translation[1])],
            "max_shift_cm": cm(f.max_shift_m),
            "mean_before_cm": cm(f.mean_before_m),
            "mean_after_cm": cm(f.mean_after_m),
            "samples": f.samples_used,
            "warn": f.warn,
            "applied": res.registered,
        })
    });
    let episodes: Vec<Value> = res
        .episodes
        .iter()
        .map(|ep| {
            json!({
                "start_s": r(ep.start_s, 3),
                "end_s": r(ep.end_s, 3),
                "duration_s": r(ep.duration_s(), 3),
                "max_deviation_cm": cm(ep.max_deviation_m),
                "area_cm2": r(ep.area_m2 * 1e4, 2),
                "skipped_cm": cm(ep.skipped_m),
                "leave_progress_cm": ep.leave_progress_m.map(cm),
                "rejoin_progress_cm": ep.rejoin_progress_m.map(cm),
                "leave_cm": [cm(ep.leave_point.x), cm(ep.leave_point.y)],
                "rejoin_cm": [cm(ep.rejoin_point.x), cm(ep.rejoin_point.y)],
            })
        })
        .collect();
    let skips: Vec<Value> = res
        .skips
        .iter()
        .map(|sk| {
            json!({
                "kind": sk.kind,
                "from_progress_cm": cm(sk.from_m),
                "to_progress_cm": cm(sk.to_m),
                "length_cm": cm(sk.length_m()),
                "leave_s": r(sk.leave_s, 3),
                "rejoin_s": r(sk.rejoin_s, 3),
            })
        })
        .collect();
    let gaps: Vec<Value> = res
        .gaps
        .iter()
        .map(|g| json!({"start_s": r(g.start_s, 3), "end_s": r(g.end_s, 3), "missing_frames": g.missing_frames}))
        .collect();
    let mut doc = json!({
        "file": e.file,
        "rank": e.ranked.as_ref().map(|k| k.rank),
        "tied": e.ranked.as_ref().is_some_and(|k| k.tied),
        "tier": e.ranked.as_ref().map(|k| k.tier),
        "score": e.ranked.as_ref().and_then(|k| k.score).map(|s| r(s, 3)),
        "finished": m.finished,
        "completion": r(m.completion, 4),
        "max_progress": r(m.max_progress, 4),
        "start_valid": m.start_valid,
        "start_note": m.start_note,
        "mean_deviation_cm": cm(m.mean_deviation_m),
        "rms_deviation_cm": cm(m.rms_deviation_m),
        "p95_deviation_cm": cm(m.p95_deviation_m),
        "max_deviation_cm": cm(m.max_deviation_m),
        "tolerance_cm": cm(m.tolerance_m),
        "on_track_s": r(m.on_track_s, 3),
        "off_track_s": r(m.off_track_s, 3),
        "off_track_episodes": m.episodes,
        "brief_excursions": m.brief_excursions,
        "accumulated_error_cm_s": r(m.accumulated_error_m_s * 100.0, 2),
        "off_track_area_cm2": r(m.off_track_area_m2 * 1e4, 2),
        "skipped_cm": cm(m.skipped_m),
        "skipped_in_jumps_cm": cm(m.skipped_in_jumps_m),
        "covered_cm": cm(m.covered_m),
        "route_length_cm": cm(m.route_length_m),
        "time_s": r(m.time_s, 3),
        "start_time_s": r(m.start_time_s, 3),
        "finish_time_s": m.finish_time_s.map(|t| r(t, 3)),
        "trace_duration_s": r(m.trace_duration_s, 3),
        "samples": m.samples,
        "glitches": m.glitches,
        "lost_samples": m.lost_samples,
        "gaps": m.gaps,
        "gap_time_s": r(m.gap_time_s, 3),
        "missing_frames": m.missing_frames,
        "jitter_cm": m.jitter_m.map(cm),
        "registration": reg,
        "off_track": episodes,
        "trace_gaps": gaps,
        "warnings": e.warnings(),
    });
    // Added after: one json! of everything exceeds the macro's recursion limit.
    doc["corridor_cm"] = json!(cm(m.corridor_m));
    doc["skips"] = Value::Array(skips);
    doc
}

/// The whole JSON document.
pub fn metrics_json(summary: &Summary, runs: &[RunEntry]) -> String {
    let doc = json!({
        "generator": summary.generator,
        "ideal": summary.ideal,
        "route_length_cm": cm(summary.route_length_m),
        "tolerance_cm": cm(summary.tolerance_m),
        "corridor_cm": cm(summary.corridor_m),
        "rank_rule": summary.rule,
        "registration_applied": summary.registration_applied,
        "track": {
            "nodes": summary.graph.nodes().len(),
            "branches": summary.graph.branches().len(),
            "length_cm": cm(summary.graph.total_length()),
            "line_width_cm": cm(summary.graph.width()),
            "warnings": summary.graph_warnings,
        },
        "runs": runs.iter().map(run_json).collect::<Vec<_>>(),
    });
    serde_json::to_string_pretty(&doc).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
}

/// Columns of the CSV, in order.
pub const CSV_COLUMNS: [&str; 24] = [
    "file",
    "rank",
    "tied",
    "finished",
    "completion",
    "max_progress",
    "start_valid",
    "mean_deviation_cm",
    "rms_deviation_cm",
    "p95_deviation_cm",
    "max_deviation_cm",
    "on_track_s",
    "off_track_s",
    "off_track_episodes",
    "accumulated_error_cm_s",
    "off_track_area_cm2",
    "skipped_cm",
    "time_s",
    "trace_duration_s",
    "gaps",
    "glitches",
    "registration_shift_cm",
    "registration_scale",
    "error",
];

/// One row per run, the scalar metrics (CSV with a header; text fields quoted).
pub fn metrics_csv(runs: &[RunEntry]) -> String {
    let q = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    let mut out = CSV_COLUMNS.join(",");
    out.push('\n');
    for e in runs {
        let j = run_json(e);
        let field = |k: &str| -> String {
            match k {
                "registration_shift_cm" => j["registration"]["max_shift_cm"].to_string(),
                "registration_scale" => j["registration"]["scale"].to_string(),
                _ => match &j[k] {
                    Value::Null => String::new(),
                    Value::String(s) => q(s),
                    v => v.to_string(),
                },
            }
        };
        let row: Vec<String> = CSV_COLUMNS
            .iter()
            .map(|k| {
                let v = field(k);
                if v == "null" { String::new() } else { v }
            })
            .collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}
