//! Deviation against time: the tolerance, the off-track episodes shaded and numbered, gaps
//! in the trace, and the start and finish crossings.

use tagtrail_evaluate::RunResult;

use crate::svg::{Svg, n, tick_step};

/// Draws the chart, `width`×`height` pixels.
pub fn deviation_plot(run: &RunResult, title: &str, width: f64, height: f64) -> String {
    let (left, right, top, bottom) = (52.0, 14.0, 30.0, 36.0);
    let (w, h) = (width - left - right, height - top - bottom);
    let s = &run.samples;
    let t0 = s.first().map_or(0.0, |x| x.t);
    let t1 = s.last().map_or(1.0, |x| x.t).max(t0 + 1e-6);
    let tol = run.metrics.tolerance_m * 100.0;
    // The y range holds the tolerance twice and the 99th percentile; higher samples are
    // clipped and marked.
    let mut devs: Vec<f64> = s
        .iter()
        .filter(|x| !x.glitch)
        .map(|x| x.deviation * 100.0)
        .collect();
    devs.sort_by(f64::total_cmp);
    let p99 = devs
        .get(((devs.len() as f64 * 0.99) as usize).min(devs.len().saturating_sub(1)))
        .copied()
        .unwrap_or(0.0);
    let ymax = (2.0 * tol).max(p99 * 1.1).max(1.0);
    let px = |t: f64| left + (t - t0) / (t1 - t0) * w;
    let py = |d: f64| top + h * (1.0 - (d / ymax).min(1.0));
    let mut svg = Svg::new(width, height, title);
    svg.text(left, 18.0, 13.0, "start", "#222", title);
    svg.rect(
        left,
        top,
        w,
        h,
        "#fbfbf8",
        r##"stroke="#c8c8c8" stroke-width="1""##,
    );
    for g in &run.gaps {
        svg.rect(
            px(g.start_s),
            top,
            px(g.end_s) - px(g.start_s),
            h,
            "#d9d9d9",
            r#"fill-opacity="0.8""#,
        );
    }
    for (i, e) in run.episodes.iter().enumerate() {
        let (a, b) = (px(e.start_s), px(e.end_s).max(px(e.start_s) + 1.0));
        svg.rect(a, top, b - a, h, "#f4a582", r#"fill-opacity="0.45""#);
        if run.episodes.len() <= 40 || e.skipped_m >= 0.05 {
            svg.text(
                (a + b) / 2.0,
                top + 10.0,
                9.0,
                "middle",
                "#b2182b",
                &format!("{}", i + 1),
            );
        }
    }
    // Axes.
    let ys = tick_step(ymax, 5.0);
    let mut v = 0.0;
    while v <= ymax + 1e-9 {
        svg.line((left, py(v)), (left + w, py(v)), "#ececec", 1.0, "");
        svg.text(left - 5.0, py(v) + 3.5, 10.0, "end", "#666", &n(v));
        v += ys;
    }
    let xs = tick_step(t1 - t0, 10.0);
    let mut v = (t0 / xs).ceil() * xs;
    while v <= t1 + 1e-9 {
        svg.line((px(v), top + h), (px(v), top + h + 4.0), "#888", 1.0, "");
        svg.text(px(v), top + h + 15.0, 10.0, "middle", "#666", &n(v));
        v += xs;
    }
    svg.text(
        left + w / 2.0,
        height - 6.0,
        11.0,
        "middle",
        "#444",
        "time (s)",
    );
    svg.raw(&format!(
        r##"<text x="14" y="{}" font-size="11" fill="#444" text-anchor="middle" transform="rotate(-90 14 {})">deviation (cm)</text>"##,
        n(top + h / 2.0),
        n(top + h / 2.0)
    ));
    // Tolerance, crossings.
    svg.line(
        (left, py(tol)),
        (left + w, py(tol)),
        "#d6604d",
        1.2,
        r#"stroke-dasharray="6 4""#,
    );
    svg.raw(&format!(
        r##"<text x="{}" y="{}" font-size="10" fill="#b2182b" stroke="#ffffff" stroke-width="3" paint-order="stroke">tolerance {} cm</text>"##,
        n(left + 6.0),
        n(py(tol) - 4.0),
        n(tol)
    ));
    let m = &run.metrics;
    let marks = [
        (Some(m.start_time_s), "start line", "#1a7f37"),
        (m.finish_time_s, "finish line", "#111111"),
    ];
    for (t, label, c) in marks {
        if let Some(t) = t {
            svg.line((px(t), top), (px(t), top + h), c, 1.2, "");
            // Labels near the right edge go to the left of their line.
            let (x, anchor) = if px(t) > left + w - 70.0 {
                (px(t) - 3.0, "end")
            } else {
                (px(t) + 3.0, "start")
            };
            svg.text(x, top + h - 4.0, 9.0, anchor, c, label);
        }
    }
    // The deviation, broken at gaps.
    let mut seg: Vec<(f64, f64)> = Vec::new();
    let gap_after: std::collections::HashSet<usize> = run.gaps.iter().map(|g| g.after).collect();
    for (i, x) in s.iter().enumerate() {
        if x.glitch {
            continue;
        }
        seg.push((px(x.t), py(x.deviation * 100.0)));
        if gap_after.contains(&i) {
            svg.polyline(&seg, "#2166ac", 1.1, "");
            seg.clear();
        }
        if x.deviation * 100.0 > ymax {
            svg.raw(&format!(
                r##"<path d="M{} {}l-3 5h6z" fill="#b2182b"/>"##,
                n(px(x.t)),
                n(top)
            ));
        }
    }
    svg.polyline(&seg, "#2166ac", 1.1, "");
    svg.finish()
}
