//! The judge's page: one self-contained HTML file (inline CSS and SVG, no script, no
//! network) with the ranking table, then per run its metrics, warnings, map, deviation
//! chart and episodes, and at the end what every number means.

use std::fmt::Write;

use tagtrail_evaluate::{RunResult, SkipKind};

use crate::model::{RunEntry, Summary};
use crate::svg::{esc, n};
use crate::{deviation_plot, track_plot};

const STYLE: &str = r#"
body{font-family:"DejaVu Sans",Verdana,system-ui,sans-serif;margin:24px auto;max-width:1180px;color:#1d1d1f;background:#fff;padding:0 16px;line-height:1.4}
h1{font-size:24px;margin:0 0 4px}h2{font-size:19px;margin:34px 0 8px;border-bottom:1px solid #ddd;padding-bottom:4px}
h3{font-size:15px;margin:16px 0 6px}.sub{color:#555;font-size:13px;margin-bottom:16px}
table{border-collapse:collapse;font-size:13px;margin:6px 0 12px}.scroll{overflow-x:auto}th,td{padding:4px 9px;border-bottom:1px solid #e4e4e4;text-align:right;white-space:nowrap}
th{background:#f3f3f1;font-weight:600}td.l,th.l{text-align:left}td.l{white-space:normal;word-break:break-all;min-width:12em}tr.fail td{color:#9a1c1c}
.ok{color:#1a7f37;font-weight:600}.no{color:#b2182b;font-weight:600}.tie{color:#8a5a00;font-size:11px}
.warn{background:#fff7e0;border-left:4px solid #e0a800;padding:6px 10px;margin:6px 0;font-size:13px}
.err{background:#fdecea;border-left:4px solid #b2182b;padding:6px 10px;margin:6px 0;font-size:13px}
.plots{display:flex;flex-wrap:wrap;gap:10px;align-items:flex-start}.plots svg{max-width:100%;height:auto;border:1px solid #eee}
.kv{display:grid;grid-template-columns:repeat(4,minmax(140px,1fr));gap:4px 18px;font-size:13px;margin:6px 0 10px}
.kv div span{color:#666}dl{font-size:13px}dt{font-weight:600;margin-top:6px}dd{margin-left:16px;color:#333}
"#;

fn anchor(i: usize) -> String {
    format!("run-{}", i + 1)
}

fn yes_no(b: bool) -> &'static str {
    if b {
        r#"<span class="ok">yes</span>"#
    } else {
        r#"<span class="no">no</span>"#
    }
}

/// The page. `plots_max` runs (in rank order) get plots; the others only numbers.
pub fn report_html(summary: &Summary, runs: &[RunEntry], plots_max: usize) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body>",
        esc(&summary.title)
    );
    let _ = write!(
        h,
        "<h1>{}</h1><div class=\"sub\">Ideal path <b>{}</b>: {} nodes, {} branches, route {} cm, line {} cm wide; on-track tolerance {} cm; following corridor ±{} cm (track outside it is skipped); ranking rule <b>{}</b>; registration {}. Made by {}.</div>",
        esc(&summary.title),
        esc(&summary.ideal),
        summary.graph.nodes().len(),
        summary.graph.branches().len(),
        n(summary.route_length_m * 100.0),
        n(summary.graph.width() * 100.0),
        n(summary.tolerance_m * 100.0),
        n(summary.corridor_m * 100.0),
        esc(&summary.rule),
        if summary.registration_applied {
            "applied to every trace"
        } else {
            "estimated, not applied"
        },
        esc(&summary.generator)
    );
    for w in &summary.graph_warnings {
        let _ = write!(h, "<div class=\"warn\">Track: {}</div>", esc(w));
    }
    // Ranking table.
    h.push_str("<h2>Ranking</h2><div class=\"scroll\"><table><tr><th>rank</th><th class=\"l\">run</th><th>finished</th><th>start</th><th>completion</th><th>skipped cm</th><th>error cm·s</th><th>time s</th><th>mean dev. cm</th><th>max dev. cm</th><th>off s</th><th>episodes</th><th>reg. shift cm</th></tr>");
    for (i, e) in runs.iter().enumerate() {
        match e.outcome {
            Ok(r) => {
                let m = &r.metrics;
                let rank = e.ranked.as_ref().map_or("".into(), |k| {
                    format!(
                        "{}{}",
                        k.rank,
                        if k.tied {
                            " <span class=\"tie\">tie</span>"
                        } else {
                            ""
                        }
                    )
                });
                let _ = write!(
                    h,
                    "<tr><td>{rank}</td><td class=\"l\"><a href=\"#{}\">{}</a></td><td>{}</td><td>{}</td><td>{}%</td><td>{:.1}</td><td>{:.1}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td><td>{:.1}</td><td>{}</td><td>{}</td></tr>",
                    anchor(i),
                    esc(&e.file),
                    yes_no(m.finished),
                    yes_no(m.start_valid),
                    n(m.completion * 100.0),
                    m.skipped_m * 100.0,
                    m.accumulated_error_m_s * 100.0,
                    m.time_s,
                    m.mean_deviation_m * 100.0,
                    m.max_deviation_m * 100.0,
                    m.off_track_s,
                    m.episodes,
                    r.registration.map_or("—".into(), |f| format!(
                        "{:.2}{}",
                        f.max_shift_m * 100.0,
                        if f.warn { " ⚠" } else { "" }
                    )),
                );
            }
            Err(ref msg) => {
                let _ = write!(
                    h,
                    "<tr class=\"fail\"><td>—</td><td class=\"l\"><a href=\"#{}\">{}</a></td><td colspan=\"11\" class=\"l\">not evaluated: {}</td></tr>",
                    anchor(i),
                    esc(&e.file),
                    esc(msg)
                );
            }
        }
    }
    h.push_str("</table></div>");
    // Runs.
    for (i, e) in runs.iter().enumerate() {
        let _ = write!(h, "<h2 id=\"{}\">{}</h2>", anchor(i), esc(&e.file));
        match e.outcome {
            Err(ref msg) => {
                let _ = write!(h, "<div class=\"err\">Not evaluated: {}</div>", esc(msg));
                for w in &e.notes {
                    let _ = write!(h, "<div class=\"warn\">{}</div>", esc(w));
                }
            }
            Ok(r) => run_section(&mut h, summary, e, r, i < plots_max),
        }
    }
    definitions(&mut h);
    h.push_str("</body></html>\n");
    h
}

fn run_section(h: &mut String, summary: &Summary, e: &RunEntry, r: &RunResult, plots: bool) {
    let m = &r.metrics;
    let rank = e.ranked.as_ref().map_or("—".to_string(), |k| {
        format!("{}{}", k.rank, if k.tied { " (tie)" } else { "" })
    });
    let kv = [
        ("rank", rank),
        (
            "finished",
            if m.finished {
                "yes".into()
            } else {
                "no".into()
            },
        ),
        ("completion", format!("{}%", n(m.completion * 100.0))),
        ("best progress", format!("{}%", n(m.max_progress * 100.0))),
        (
            "skipped",
            format!(
                "{:.1} cm in {} stretch(es) (corridor ±{:.1} cm)",
                m.skipped_m * 100.0,
                r.skips.iter().filter(|s| s.length_m() >= 0.005).count(),
                m.corridor_m * 100.0
            ),
        ),
        ("time", format!("{:.2} s", m.time_s)),
        (
            "accumulated error",
            format!("{:.1} cm·s", m.accumulated_error_m_s * 100.0),
        ),
        (
            "start valid",
            if m.start_valid {
                "yes".into()
            } else {
                "no".into()
            },
        ),
        (
            "mean / RMS deviation",
            format!(
                "{:.2} / {:.2} cm",
                m.mean_deviation_m * 100.0,
                m.rms_deviation_m * 100.0
            ),
        ),
        (
            "p95 / max deviation",
            format!(
                "{:.2} / {:.2} cm",
                m.p95_deviation_m * 100.0,
                m.max_deviation_m * 100.0
            ),
        ),
        (
            "on / off track",
            format!("{:.1} / {:.1} s", m.on_track_s, m.off_track_s),
        ),
        (
            "episodes",
            format!("{} (+{} brief)", m.episodes, m.brief_excursions),
        ),
        (
            "samples",
            format!(
                "{} ({} glitches, {} lost)",
                m.samples, m.glitches, m.lost_samples
            ),
        ),
        (
            "gaps",
            format!(
                "{} ({:.2} s, {} frames missing)",
                m.gaps, m.gap_time_s, m.missing_frames
            ),
        ),
        (
            "trace",
            format!(
                "{:.2} s, jitter {}",
                m.trace_duration_s,
                m.jitter_m
                    .map_or("—".into(), |j| format!("{:.2} cm", j * 100.0))
            ),
        ),
        (
            "off-track area",
            format!("{:.0} cm²", m.off_track_area_m2 * 1e4),
        ),
    ];
    h.push_str("<div class=\"kv\">");
    for (k, v) in kv {
        let _ = write!(h, "<div><span>{k}</span> {}</div>", esc(&v));
    }
    h.push_str("</div>");
    if let Some(f) = &r.registration {
        let t = f.transform;
        let _ = write!(
            h,
            "<div class=\"{}\">Registration (trace → ideal): scale {:.4}, rotation {:.2}°, shift ({:.2}, {:.2}) cm; it moves the track's extent by up to {:.2} cm; mean distance {:.2} → {:.2} cm over {} samples; {}.</div>",
            if f.warn { "warn" } else { "sub" },
            t.scale,
            t.rotation.to_degrees(),
            t.translation[0] * 100.0,
            t.translation[1] * 100.0,
            f.max_shift_m * 100.0,
            f.mean_before_m * 100.0,
            f.mean_after_m * 100.0,
            f.samples_used,
            if r.registered {
                "applied"
            } else {
                "not applied"
            }
        );
    }
    for w in e.warnings() {
        let _ = write!(h, "<div class=\"warn\">{}</div>", esc(&w));
    }
    if plots {
        let _ = write!(
            h,
            "<div class=\"plots\">{}{}</div>",
            track_plot(
                summary.graph,
                r,
                &format!("{}: trace coloured by deviation", e.file),
                640.0
            ),
            deviation_plot(
                r,
                &format!("{}: deviation from the line", e.file),
                1080.0,
                250.0
            )
        );
    }
    if !r.episodes.is_empty() {
        h.push_str("<h3>Off-track episodes</h3><div class=\"scroll\"><table><tr><th>#</th><th>start s</th><th>end s</th><th>duration s</th><th>max dev. cm</th><th>area cm²</th><th>skipped cm</th><th>left at progress cm</th><th>back at progress cm</th><th class=\"l\">left at (x, y) cm</th><th class=\"l\">back at (x, y) cm</th></tr>");
        for (k, ep) in r.episodes.iter().enumerate() {
            let p = |v: Option<f64>| v.map_or("—".into(), |v| format!("{:.1}", v * 100.0));
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td><td>{:.1}</td><td>{:.0}</td><td>{:.1}</td><td>{}</td><td>{}</td><td class=\"l\">({:.0}, {:.0})</td><td class=\"l\">({:.0}, {:.0})</td></tr>",
                k + 1,
                ep.start_s,
                ep.end_s,
                ep.duration_s(),
                ep.max_deviation_m * 100.0,
                ep.area_m2 * 1e4,
                ep.skipped_m * 100.0,
                p(ep.leave_progress_m),
                p(ep.rejoin_progress_m),
                ep.leave_point.x * 100.0,
                ep.leave_point.y * 100.0,
                ep.rejoin_point.x * 100.0,
                ep.rejoin_point.y * 100.0
            );
        }
        h.push_str("</table></div>");
    }
    if !r.skips.is_empty() {
        h.push_str("<h3>Skipped track</h3><div class=\"scroll\"><table><tr><th>#</th><th class=\"l\">how</th><th>from progress cm</th><th>to progress cm</th><th>length cm</th><th>left s</th><th>back s</th><th class=\"l\">where (x, y) cm</th></tr>");
        for (k, sk) in r.skips.iter().enumerate() {
            let how = match sk.kind {
                SkipKind::Shortcut => "left the corridor, back farther along",
                SkipKind::Jump => "faster than the robot can drive",
                SkipKind::EndedOutside => "ended outside the corridor",
            };
            let mid = sk.track.get(sk.track.len() / 2).map_or("—".into(), |p| {
                format!("({:.0}, {:.0})", p[0] * 100.0, p[1] * 100.0)
            });
            let _ = write!(
                h,
                "<tr><td>{}</td><td class=\"l\">{how}</td><td>{:.1}</td><td>{:.1}</td><td>{:.1}</td><td>{:.2}</td><td>{:.2}</td><td class=\"l\">{mid}</td></tr>",
                k + 1,
                sk.from_m * 100.0,
                sk.to_m * 100.0,
                sk.length_m() * 100.0,
                sk.leave_s,
                sk.rejoin_s,
            );
        }
        h.push_str("</table></div>");
    }
}

fn definitions(h: &mut String) {
    h.push_str(r#"<h2>What the numbers mean</h2><dl>
<dt>deviation</dt><dd>distance from a sample to the nearest point of the line's centre; statistics over all samples except localisation glitches.</dd>
<dt>on / off track</dt><dd>on the line while the deviation is at most the tolerance (half the line width plus the localisation uncertainty); back on only below the tolerance minus a small hysteresis; excursions shorter than the minimum episode count as on track ("brief").</dd>
<dt>progress, route</dt><dd>the route runs from the start node to the finish node by the shortest way along the track; progress is how far along it the matched point is (map matching by a hidden Markov model over candidate points on every branch, decoded by Viterbi).</dd>
<dt>skipped</dt><dd>track the robot got past without covering it. A sample covers the route point it is matched to while it is within the following corridor (a few line widths: a marker riding 2–3 cm inside a curve still follows the line). Track is skipped where the run leaves the corridor and comes back farther along (a cut corner, a shortcut across a branch: measured along the graph), where progress grows faster than the maximum speed (gaps, jumps), or where the run ends outside the corridor farther along. Drawn in purple on the map. Being off track is not skipping.</dd>
<dt>completion</dt><dd>route covered in order within the corridor, as a fraction of the route (start and finish zones included for a run that starts and finishes in them); <b>finished</b>: the run reached the finish zone.</dd>
<dt>accumulated error</dt><dd>∫ deviation dt over the run, in cm·s (a time integral: the length of a localised path is inflated by its jitter).</dd>
<dt>time</dt><dd>from the start line (the end of the start zone) to the finish line (the start of the finish zone); to the last sample for a run that did not finish.</dd>
<dt>ranking</dt><dd>finished runs with a valid start first, then finished runs with an invalid start, then unfinished runs by completion; within a group by the rule (lexicographic keys or a weighted sum, no division); runs equal at the shown resolution share a rank and are marked tie.</dd>
<dt>registration</dt><dd>the similarity (scale, rotation, shift) that best lays the trace onto the line (robust point-to-line fit); a large one means the ideal file and the trace are in different frames, and judging without correcting it punishes the robot for the file.</dd>
</dl>"#);
}
