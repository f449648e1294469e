//! The simulator's report: one self-contained HTML page (inline SVG, no scripts) with the
//! table of figures, top-down trajectories of a sample of runs per method, and the error
//! distributions. Returned as a string; the caller writes it.

use std::fmt::Write;

use crate::command::Phase;
use crate::sim::batch::MethodSummary;
use crate::sim::run::RunResult;

/// Colour of each method, in `Method::ALL` order, then repeating.
const COLOURS: [&str; 5] = ["#888888", "#d95f02", "#7570b3", "#1b9e77", "#e7298a"];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The table of figures as rows of text cells: a header row then one row per quantity,
/// one column per method (the layout of the seed's Table 1).
pub fn table_rows(summaries: &[MethodSummary]) -> Vec<Vec<String>> {
    let mut rows = vec![{
        let mut h = vec!["".to_string()];
        h.extend(summaries.iter().map(|s| s.method.clone()));
        h
    }];
    let mut row = |name: &str, f: &dyn Fn(&MethodSummary) -> String| {
        let mut r = vec![name.to_string()];
        r.extend(summaries.iter().map(f));
        rows.push(r);
    };
    row("runs", &|s| s.runs.to_string());
    row("mean error [m]", &|s| format!("{:.4}", s.mean_error_m));
    row("median error [m]", &|s| format!("{:.4}", s.median_error_m));
    row("max error [m]", &|s| format!("{:.4}", s.max_error_m));
    row("mean heading error [deg]", &|s| {
        format!("{:.2}", s.mean_heading_error_deg)
    });
    row("success rate", &|s| format!("{:.3}", s.success_rate));
    row("mean time [s]", &|s| format!("{:.1}", s.mean_time_s));
    row("improvement [%]", &|s| {
        s.improvement_pct.map_or("-".into(), |p| format!("{p:.1}"))
    });
    row("CPU s per docking", &|s| match s.mean_cpu_s {
        Some(c) if s.mean_frames > 0.0 => format!("{c:.3}"),
        _ => "-".into(),
    });
    row("dockings/s/core", &|s| match s.dockings_per_s_per_core {
        Some(d) if s.mean_frames > 0.0 => format!("{d:.2}"),
        _ => "-".into(),
    });
    rows
}

/// The page: `summaries` and, per method, its runs (same order).
pub fn report_html(
    summaries: &[MethodSummary],
    runs: &[Vec<RunResult>],
    sample: usize,
    title: &str,
) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{t}</title><style>\
         body{{font-family:sans-serif;margin:2em;color:#222}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}\
         th:first-child,td:first-child{{text-align:left}}figure{{display:inline-block;margin:0.5em}}\
         figcaption{{font-size:90%}}</style></head><body><h1>{t}</h1>",
        t = esc(title)
    );
    h.push_str("<h2>Figures</h2><table>");
    for (i, r) in table_rows(summaries).iter().enumerate() {
        h.push_str("<tr>");
        for c in r {
            let tag = if i == 0 { "th" } else { "td" };
            let _ = write!(h, "<{tag}>{}</{tag}>", esc(c));
        }
        h.push_str("</tr>");
    }
    h.push_str("</table>");
    h.push_str(
        "<p>Errors are measured on the true final pose of every run (failed runs included): \
         distance from the robot origin to the goal, and the heading difference. Success: \
         docked within the simulator's tolerances.</p>",
    );
    let failures: Vec<String> = summaries
        .iter()
        .filter(|s| !s.failures.is_empty())
        .map(|s| format!("{}: {:?}", s.method, s.failures))
        .collect();
    if !failures.is_empty() {
        let _ = write!(h, "<p>Failures: {}</p>", esc(&failures.join("; ")));
    }
    h.push_str("<h2>Error distributions</h2>");
    h.push_str(&cdf_plot(
        summaries,
        runs,
        |r| r.position_error_m * 1000.0,
        "position error [mm]",
        0.01,
    ));
    h.push_str(&cdf_plot(
        summaries,
        runs,
        |r| r.heading_error_deg,
        "heading error [deg]",
        0.001,
    ));
    h.push_str("<h2>Trajectories (top-down)</h2>");
    for (i, (s, rs)) in summaries.iter().zip(runs).enumerate() {
        h.push_str(&trajectory_plot(
            &s.method,
            rs,
            sample,
            COLOURS[i % COLOURS.len()],
        ));
    }
    h.push_str("</body></html>\n");
    h
}

/// Cumulative distribution of `value` per method, on a log axis from `floor` up.
fn cdf_plot(
    summaries: &[MethodSummary],
    runs: &[Vec<RunResult>],
    value: impl Fn(&RunResult) -> f64,
    label: &str,
    floor: f64,
) -> String {
    let (w, hgt, m) = (520.0, 300.0, 45.0);
    let all: Vec<f64> = runs.iter().flatten().map(&value).collect();
    let hi = all.iter().cloned().fold(floor * 10.0, f64::max) * 1.2;
    let lo = floor;
    let (l0, l1) = (lo.log10(), hi.log10());
    let px = |v: f64| m + (v.max(lo).log10() - l0) / (l1 - l0) * (w - 2.0 * m);
    let py = |f: f64| hgt - m - f * (hgt - 2.0 * m);
    let mut s = format!(
        "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{hgt}\" \
         font-size=\"11\"><rect width=\"{w}\" height=\"{hgt}\" fill=\"white\"/>"
    );
    for d in (l0.floor() as i32)..=(l1.ceil() as i32) {
        let v = 10f64.powi(d);
        if v < lo || v > hi {
            continue;
        }
        let x = px(v);
        let _ = write!(
            s,
            "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/>\
             <text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{v}</text>",
            py(0.0),
            py(1.0),
            py(0.0) + 14.0
        );
    }
    for f in [0.0, 0.5, 1.0] {
        let _ = write!(
            s,
            "<line x1=\"{m}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{f}</text>",
            w - m,
            m - 4.0,
            py(f) + 4.0,
            y = py(f)
        );
    }
    for (i, (sm, rs)) in summaries.iter().zip(runs).enumerate() {
        let mut v: Vec<f64> = rs.iter().map(&value).collect();
        v.sort_by(f64::total_cmp);
        let n = v.len().max(1) as f64;
        let pts: Vec<String> = v
            .iter()
            .enumerate()
            .flat_map(|(k, &x)| {
                [
                    format!("{:.1},{:.1}", px(x), py(k as f64 / n)),
                    format!("{:.1},{:.1}", px(x), py((k + 1) as f64 / n)),
                ]
            })
            .collect();
        let c = COLOURS[i % COLOURS.len()];
        let _ = write!(
            s,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{c}\" stroke-width=\"1.8\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" fill=\"{c}\">{}</text>",
            pts.join(" "),
            m + 6.0,
            m + 12.0 * i as f64 + 4.0,
            esc(&sm.method)
        );
    }
    let _ = write!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text></svg>\
         <figcaption>Fraction of runs with {} at most x (log axis).</figcaption></figure>",
        w / 2.0,
        hgt - 8.0,
        esc(label),
        esc(label)
    );
    s
}

/// Top-down view of up to `sample` runs: the dock face, the goal, each path from its start
/// (dot) to its end (cross; red when the run failed).
fn trajectory_plot(method: &str, runs: &[RunResult], sample: usize, colour: &str) -> String {
    let (w, hgt) = (360.0, 360.0);
    // World window: the dock at x = 0 facing +x; starts lie within ~1.1 m.
    let (x0, x1, y0, y1) = (-0.1, 1.2, -0.65, 0.65);
    let sx = |x: f64| (x - x0) / (x1 - x0) * w;
    let sy = |y: f64| hgt - (y - y0) / (y1 - y0) * hgt;
    let mut s = format!(
        "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{hgt}\" \
         font-size=\"11\"><rect width=\"{w}\" height=\"{hgt}\" fill=\"white\" stroke=\"#ccc\"/>\
         <line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\" stroke-width=\"4\"/>",
        sx(0.0),
        sy(-0.25),
        sx(0.0),
        sy(0.25)
    );
    if let Some(r) = runs.first() {
        let _ = write!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"5\" fill=\"none\" stroke=\"black\"/>",
            sx(r.goal.x),
            sy(r.goal.y)
        );
    }
    for r in runs.iter().take(sample) {
        let pts: Vec<String> = r
            .trajectory
            .iter()
            .map(|p| format!("{:.1},{:.1}", sx(p[0] as f64), sy(p[1] as f64)))
            .collect();
        let failed = matches!(r.phase, Phase::Failed(_));
        let _ = write!(
            s,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1\" opacity=\"0.7\"/>\
             <circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"2\" fill=\"{colour}\"/>",
            pts.join(" "),
            if failed { "#d00" } else { colour },
            sx(r.start.x),
            sy(r.start.y)
        );
        let (ex, ey) = (sx(r.end.x), sy(r.end.y));
        let _ = write!(
            s,
            "<path d=\"M{:.1},{:.1}L{:.1},{:.1}M{:.1},{:.1}L{:.1},{:.1}\" stroke=\"{}\"/>",
            ex - 3.0,
            ey - 3.0,
            ex + 3.0,
            ey + 3.0,
            ex - 3.0,
            ey + 3.0,
            ex + 3.0,
            ey - 3.0,
            if failed { "#d00" } else { "black" }
        );
    }
    let _ = write!(
        s,
        "<text x=\"6\" y=\"14\">{}</text></svg><figcaption>{}: {} of {} runs; dock face \
         (black bar) at x = 0, goal circled; 1.3 m across.</figcaption></figure>",
        esc(method),
        esc(method),
        sample.min(runs.len()),
        runs.len()
    );
    s
}
