//! The map of a run: the track (to scale, line width included), the trace coloured by its
//! deviation, the off-track episodes numbered and outlined, the skipped track, start and
//! finish, a colour bar.

use tagtrail_evaluate::{RunResult, TrackGraph};

use crate::colormap::{BINS, bin, color};
use crate::svg::{Svg, n, tick_step};

/// Draws the map, `size` pixels wide.
pub fn track_plot(graph: &TrackGraph, run: &RunResult, title: &str, size: f64) -> String {
    let (lo, hi) = graph.bounds();
    // The view: the track and the trace, with a margin.
    let (mut x0, mut y0, mut x1, mut y1) = (lo.x, lo.y, hi.x, hi.y);
    for s in run.samples.iter().filter(|s| !s.glitch) {
        x0 = x0.min(s.p[0]);
        y0 = y0.min(s.p[1]);
        x1 = x1.max(s.p[0]);
        y1 = y1.max(s.p[1]);
    }
    let pad = 0.04 * (x1 - x0).max(y1 - y0).max(0.1);
    let (x0, y0, x1, y1) = (x0 - pad, y0 - pad, x1 + pad, y1 + pad);
    let (left, top, bar) = (48.0, 34.0, 84.0);
    let plot_w = size - left - bar - 12.0;
    let scale = plot_w / (x1 - x0);
    let plot_h = (y1 - y0) * scale;
    let height = top + plot_h + 40.0;
    let px = |x: f64, y: f64| (left + (x - x0) * scale, top + (y1 - y) * scale);
    let mut svg = Svg::new(size, height, title);
    svg.text(left, 20.0, 14.0, "start", "#222", title);
    svg.rect(
        left,
        top,
        plot_w,
        plot_h,
        "#fbfbf8",
        r##"stroke="#c8c8c8" stroke-width="1""##,
    );
    // Grid in centimetres.
    let step = tick_step((x1 - x0) * 100.0, 8.0);
    let mut v = ((x0 * 100.0) / step).ceil() * step;
    while v <= x1 * 100.0 {
        let (x, _) = px(v / 100.0, y0);
        svg.line((x, top), (x, top + plot_h), "#ececec", 1.0, "");
        svg.text(x, top + plot_h + 14.0, 10.0, "middle", "#666", &n(v));
        v += step;
    }
    let mut v = ((y0 * 100.0) / step).ceil() * step;
    while v <= y1 * 100.0 {
        let (_, y) = px(x0, v / 100.0);
        svg.line((left, y), (left + plot_w, y), "#ececec", 1.0, "");
        svg.text(left - 4.0, y + 3.5, 10.0, "end", "#666", &n(v));
        v += step;
    }
    svg.text(
        left + plot_w / 2.0,
        top + plot_h + 30.0,
        11.0,
        "middle",
        "#444",
        "x (cm)",
    );
    // The track: the line to scale, with its centre-line.
    let lw = (graph.width() * scale).max(1.5);
    for b in graph.branches() {
        let pts: Vec<(f64, f64)> = b.points.iter().map(|p| px(p.x, p.y)).collect();
        svg.polyline(&pts, "#cfcfcf", lw, "");
    }
    for b in graph.branches() {
        let pts: Vec<(f64, f64)> = b.points.iter().map(|p| px(p.x, p.y)).collect();
        svg.polyline(&pts, "#7a7a7a", 0.7, "");
    }
    // The trace, one polyline per run of equal colour.
    let tol = run.metrics.tolerance_m;
    let pts: Vec<(usize, (f64, f64), usize)> = run
        .samples
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.glitch)
        .map(|(i, s)| (i, px(s.p[0], s.p[1]), bin(s.deviation, tol)))
        .collect();
    let mut k = 0;
    while k + 1 < pts.len() {
        let c = pts[k + 1].2.max(pts[k].2);
        let mut run_pts = vec![pts[k].1, pts[k + 1].1];
        let mut j = k + 1;
        while j + 1 < pts.len() && pts[j + 1].2.max(pts[j].2) == c {
            j += 1;
            run_pts.push(pts[j].1);
        }
        svg.polyline(&run_pts, &color(c), 1.6, "");
        k = j;
    }
    for s in run.samples.iter().filter(|s| s.glitch) {
        let (x, y) = px(s.p[0], s.p[1]);
        svg.raw(&format!(
            r##"<path d="M{} {}l4 4m0-4l-4 4" stroke="#888" stroke-width="1"/>"##,
            n(x - 2.0),
            n(y - 2.0)
        ));
    }
    // Episodes: outlined, numbered at their farthest point.
    for (e_no, e) in run.episodes.iter().enumerate() {
        let seg: Vec<(f64, f64)> = (e.first..=e.last)
            .filter(|&i| !run.samples[i].glitch)
            .map(|i| px(run.samples[i].p[0], run.samples[i].p[1]))
            .collect();
        svg.polyline(&seg, "#b2182b", 5.0, r#"stroke-opacity="0.28""#);
        let far = (e.first..=e.last)
            .filter(|&i| !run.samples[i].glitch)
            .max_by(|&a, &b| {
                run.samples[a]
                    .deviation
                    .total_cmp(&run.samples[b].deviation)
            });
        if let Some(i) = far {
            let (x, y) = px(run.samples[i].p[0], run.samples[i].p[1]);
            let big = e.skipped_m >= 0.05 || e.max_deviation_m >= 2.0 * tol;
            if big || run.episodes.len() <= 30 {
                svg.circle(
                    (x, y),
                    7.0,
                    "none",
                    r##"stroke="#b2182b" stroke-width="1.3""##,
                );
                let label = format!("{}", e_no + 1);
                // Labels near the right edge go to the left of their mark.
                let (lx, anchor) = if x > left + plot_w - 110.0 {
                    (x - 8.0, "end")
                } else {
                    (x + 8.0, "start")
                };
                svg.raw(&format!(
                    r##"<text x="{}" y="{}" font-size="10" text-anchor="{anchor}" fill="#b2182b" stroke="#ffffff" stroke-width="3" paint-order="stroke">{}</text>"##,
                    n(lx),
                    n(y - 6.0),
                    crate::svg::esc(&label)
                ));
            }
        }
    }
    // Skipped track: the stretch of line the robot got past without covering it, drawn
    // over the line and labelled at its middle.
    for sk in &run.skips {
        if sk.track.len() < 2 {
            continue;
        }
        let pts: Vec<(f64, f64)> = sk.track.iter().map(|p| px(p[0], p[1])).collect();
        svg.polyline(
            &pts,
            "#7b3294",
            (lw * 0.7).max(3.0),
            r#"stroke-opacity="0.75""#,
        );
        if sk.length_m() >= 0.02 {
            let (x, y) = pts[pts.len() / 2];
            let (lx, anchor) = if x > left + plot_w - 110.0 {
                (x - 9.0, "end")
            } else {
                (x + 9.0, "start")
            };
            svg.raw(&format!(
                r##"<text x="{}" y="{}" font-size="10" font-weight="bold" text-anchor="{anchor}" fill="#7b3294" stroke="#ffffff" stroke-width="3" paint-order="stroke">skipped {:.0} cm</text>"##,
                n(lx),
                n(y + 12.0),
                sk.length_m() * 100.0
            ));
        }
    }
    // Start and finish.
    let node = |i: usize| graph.nodes()[i].position;
    let (sx, sy) = px(node(graph.start()).x, node(graph.start()).y);
    svg.circle(
        (sx, sy),
        5.5,
        "#1a7f37",
        r##"stroke="#ffffff" stroke-width="1.5""##,
    );
    svg.raw(&format!(
        r##"<text x="{}" y="{}" font-size="11" fill="#1a7f37" stroke="#ffffff" stroke-width="3" paint-order="stroke">start</text>"##,
        n(sx + 8.0),
        n(sy + 14.0)
    ));
    let (fx, fy) = px(node(graph.finish()).x, node(graph.finish()).y);
    svg.rect(
        fx - 5.0,
        fy - 5.0,
        10.0,
        10.0,
        "#111111",
        r##"stroke="#ffffff" stroke-width="1.5""##,
    );
    svg.raw(&format!(
        r##"<text x="{}" y="{}" font-size="11" fill="#111" stroke="#ffffff" stroke-width="3" paint-order="stroke">finish</text>"##,
        n(fx + 8.0),
        n(fy - 8.0)
    ));
    // Colour bar: 0 .. 2·tolerance.
    let (bx, by, bh) = (left + plot_w + 14.0, top + 24.0, (plot_h - 40.0).min(260.0));
    for b in 0..BINS {
        let y = by + bh * (1.0 - (b + 1) as f64 / BINS as f64);
        svg.rect(bx, y, 14.0, bh / BINS as f64 + 0.5, &color(b), "");
    }
    svg.rect(
        bx,
        by,
        14.0,
        bh,
        "none",
        r##"stroke="#888" stroke-width="0.8""##,
    );
    for (frac, label) in [
        (0.0, "0".to_string()),
        (0.5, format!("{:.1} tol.", tol * 100.0)),
        (1.0, format!("≥ {:.1}", 2.0 * tol * 100.0)),
    ] {
        let y = by + bh * (1.0 - frac);
        svg.line((bx + 14.0, y), (bx + 18.0, y), "#555", 1.0, "");
        svg.text(bx + 20.0, y + 3.5, 10.0, "start", "#333", &label);
    }
    svg.text(bx, by - 16.0, 10.0, "start", "#333", "deviation");
    svg.text(bx, by - 5.0, 10.0, "start", "#333", "(cm)");
    // Legend of the overlays.
    let ly = by + bh + 24.0;
    svg.line(
        (bx, ly),
        (bx + 16.0, ly),
        "#7b3294",
        4.0,
        r#"stroke-opacity="0.75""#,
    );
    svg.text(bx + 20.0, ly + 3.5, 10.0, "start", "#333", "skipped");
    svg.line(
        (bx, ly + 16.0),
        (bx + 16.0, ly + 16.0),
        "#b2182b",
        5.0,
        r#"stroke-opacity="0.28""#,
    );
    svg.text(bx + 20.0, ly + 19.5, 10.0, "start", "#333", "off track");
    svg.finish()
}
