//! A track graph drawn with its node ids, optionally over a reference graph (for comparing an
//! extracted line with an ideal file).

use tagtrail_evaluate::TrackGraph;

use crate::svg::{Svg, n};

/// Draws `graph` (blue, node ids) over `reference` (red, if given), `size` pixels wide.
pub fn graph_plot(
    graph: &TrackGraph,
    reference: Option<&TrackGraph>,
    title: &str,
    size: f64,
) -> String {
    let (mut lo, mut hi) = graph.bounds();
    if let Some(r) = reference {
        let (a, b) = r.bounds();
        lo = lo.inf(&a);
        hi = hi.sup(&b);
    }
    let pad = 0.03 * (hi - lo).amax().max(0.1);
    let (x0, y1) = (lo.x - pad, hi.y + pad);
    let (top, left) = (30.0, 10.0);
    let scale = (size - 2.0 * left) / ((hi.x - lo.x) + 2.0 * pad);
    let height = top + ((hi.y - lo.y) + 2.0 * pad) * scale + 10.0;
    let px = |x: f64, y: f64| (left + (x - x0) * scale, top + (y1 - y) * scale);
    let mut svg = Svg::new(size, height, title);
    svg.text(left, 20.0, 14.0, "start", "#222", title);
    if let Some(r) = reference {
        for b in r.branches() {
            let pts: Vec<(f64, f64)> = b.points.iter().map(|p| px(p.x, p.y)).collect();
            svg.polyline(&pts, "#d6604d", 3.0, r#"stroke-opacity="0.6""#);
        }
    }
    for b in graph.branches() {
        let pts: Vec<(f64, f64)> = b.points.iter().map(|p| px(p.x, p.y)).collect();
        svg.polyline(&pts, "#2166ac", 1.2, "");
    }
    for nd in graph.nodes() {
        let (x, y) = px(nd.position.x, nd.position.y);
        svg.circle((x, y), 2.5, "#2166ac", "");
        svg.raw(&format!(
            r##"<text x="{}" y="{}" font-size="9" fill="#10305a" stroke="#ffffff" stroke-width="2.5" paint-order="stroke">{}</text>"##,
            n(x + 3.0),
            n(y - 3.0),
            nd.id
        ));
    }
    svg.finish()
}
