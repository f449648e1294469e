//! The ideal line from an image of the arena, as a track graph.
//!
//! Steps, one file each: `raster` (average down to a working resolution, threshold),
//! `components` (keep the line's connected drawing), `distance` (local half-width),
//! `skeleton` (1-pixel centre-line), `skel_graph` (nodes and pixel chains; prune spurs,
//! drop what is not line: bars and blobs), `refine` (sub-pixel centre-line on the
//! full-resolution image, junctions at the intersection of their branches, ends at the end
//! of the ink). Image pixels follow the project's convention (integer = pixel centre); the
//! image spans the arena, so pixel `(qx, qy)` is at `x = (qx + 0.5)·s`, `y = H - (qy + 0.5)·s`.

mod components;
mod distance;
mod raster;
mod refine;
mod skel_graph;
mod skeleton;

use nalgebra::{Point2, Vector2};
use serde::Serialize;
use tagtrail_image::GrayImage;
use tagtrail_markers::layout::{Track, TrackElement, TrackPath};

use crate::EvaluateError;
use refine::{
    Curve, Profiler, Refined, fill_corners, find_end, fit_line, intersect, meet, refine_branch,
};
use skel_graph::PixGraph;

/// Settings of the extraction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExtractConfig {
    /// Working resolution for the topology (thinning), pixels per centimetre. Default 10:
    /// a 2 cm line is ~20 px wide, enough for a clean skeleton; the centre-line itself is
    /// measured on the full image.
    pub px_per_cm: f64,
    /// Gray level between ink and paper; `None` (default): Otsu's threshold.
    pub threshold: Option<f64>,
    /// Connected drawings smaller than this fraction of the largest are not track
    /// (corner squares, markers, specks). Default 0.05.
    pub min_component: f64,
    /// A branch whose median half-width exceeds this many times the line's is not line (a
    /// start/finish bar). Default 1.6 (a crossing of two lines is √2 ≈ 1.41 times wider).
    pub thick_ratio: f64,
    /// Spacing of the centre-line points, metres. Default 0.005.
    pub step_m: f64,
}

impl Default for ExtractConfig {
    fn default() -> Self {
        ExtractConfig {
            px_per_cm: 10.0,
            threshold: None,
            min_component: 0.05,
            thick_ratio: 1.6,
            step_m: 0.005,
        }
    }
}

/// The extracted line and what the extraction saw.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Extraction {
    /// The track: nodes numbered from 1 top-left to bottom-right, branches by node.
    pub track: Track,
    /// Median width of the line, metres.
    pub line_width_m: f64,
    /// 5th and 95th percentile of the measured width, metres.
    pub width_range_m: [f64; 2],
    /// Gray level used between ink and paper.
    pub threshold: f64,
    /// Mean gray of the ink and of the paper.
    pub levels: [f64; 2],
    /// Full-resolution pixels per working pixel.
    pub factor: usize,
    /// Drawings left out as not track.
    pub dropped_components: usize,
    /// Thinning spurs pruned.
    pub spurs_pruned: usize,
    /// Branches left out as thicker than line (bars).
    pub thick_removed: usize,
    /// Nodes where the line ends at a blob (the start/finish bars), ids.
    pub blob_end_nodes: Vec<u32>,
    /// Centre-line points measured, and those whose profile was rejected (near junctions,
    /// blobs or the image border).
    pub refined_points: usize,
    /// See `refined_points`.
    pub rejected_points: usize,
    /// Sharp corners restored as the meeting point of their legs' centre-lines.
    pub corners: usize,
}

/// Pixel to world mapping of an image spanning the arena.
#[derive(Debug, Clone, Copy)]
struct Frame {
    s: f64,
    height_m: f64,
}

impl Frame {
    fn world(&self, q: Point2<f64>) -> [f64; 2] {
        [(q.x + 0.5) * self.s, self.height_m - (q.y + 0.5) * self.s]
    }
}

/// Extracts the line drawn in `img`, an image of the whole arena of size `size_m`
/// (`[width, height]`, metres).
pub fn extract_track(
    img: &GrayImage,
    size_m: [f64; 2],
    cfg: &ExtractConfig,
) -> Result<Extraction, EvaluateError> {
    let bad = |reason: String| EvaluateError::Extraction { reason };
    if img.width() < 16 || img.height() < 16 {
        return Err(bad(format!(
            "the image is {}x{} px: too small",
            img.width(),
            img.height()
        )));
    }
    if !(size_m.iter().all(|v| v.is_finite() && *v > 0.0)) {
        return Err(EvaluateError::config(
            "arena size",
            "finite and > 0",
            size_m[0].min(size_m[1]),
        ));
    }
    let (sx, sy) = (
        size_m[0] / img.width() as f64,
        size_m[1] / img.height() as f64,
    );
    if (sx - sy).abs() > 0.01 * sx {
        return Err(bad(format!(
            "the arena ({:.1} x {:.1} cm) and the image ({} x {} px) have different aspect ratios",
            size_m[0] * 100.0,
            size_m[1] * 100.0,
            img.width(),
            img.height()
        )));
    }
    if !(cfg.px_per_cm.is_finite() && cfg.px_per_cm > 0.0) {
        return Err(EvaluateError::config(
            "px_per_cm",
            "finite and > 0",
            cfg.px_per_cm,
        ));
    }
    let frame = Frame {
        s: sx,
        height_m: size_m[1],
    };
    let full_per_cm = 0.01 / sx;
    let factor = ((full_per_cm / cfg.px_per_cm).round() as usize).max(1);
    // 1. Working raster and mask.
    let r = raster::downsample(img, factor);
    let level = cfg.threshold.map_or_else(|| raster::otsu(&r), |t| t as f32);
    let (ink, paper) = raster::levels(&r, level);
    if paper - ink < 40.0 {
        return Err(bad(format!(
            "no contrast between ink ({ink:.0}) and paper ({paper:.0})"
        )));
    }
    let mask: Vec<bool> = r.v.iter().map(|&v| v < level).collect();
    // 2. The line's drawing.
    let (mut mask, dropped) = components::keep_large(&mask, r.w, r.h, cfg.min_component);
    // 3. Half-widths, then 4. the skeleton.
    let edt = distance::distance_transform(&mask, r.w, r.h);
    skeleton::skeletonize(&mut mask, r.w, r.h);
    let mut on: Vec<f32> = (0..mask.len())
        .filter(|&i| mask[i])
        .map(|i| edt[i])
        .collect();
    if on.len() < 10 {
        return Err(bad("no line found (the skeleton is empty)".into()));
    }
    on.sort_by(f32::total_cmp);
    // A pixel centre on the middle of a line w px wide is w/2 + 1/2 from the paper's nearest
    // pixel centre.
    let h0 = on[on.len() / 2] as f64 - 0.5;
    if h0 < 2.0 {
        // Thinning breaks lines only a few pixels wide (Zhang-Suen erodes 2 px diagonals).
        return Err(bad(format!(
            "the line is only {:.1} px wide at {} px/cm: raise the working resolution (px_per_cm)",
            2.0 * h0,
            cfg.px_per_cm
        )));
    }
    // 5. Graph of pixel chains, cleaned.
    let mut g = PixGraph::trace(&mask, r.w, r.h, &edt);
    let cleaning = g.clean(&edt, h0, cfg.thick_ratio);
    // 6. Sub-pixel centre-line on the full image.
    let full = |p: (f64, f64)| {
        Point2::new(
            p.0 * factor as f64 + (factor as f64 - 1.0) / 2.0,
            p.1 * factor as f64 + (factor as f64 - 1.0) / 2.0,
        )
    };
    let prof = Profiler {
        img,
        level: (ink as f64 + paper as f64) / 2.0,
        half: h0 * factor as f64,
    };
    let step = cfg.step_m / sx;
    let clear = 3.0 * prof.half;
    let alive_nodes: Vec<usize> = (0..g.nodes.len())
        .filter(|&n| g.nodes[n].alive && g.degree(n) > 0)
        .collect();
    let edges: Vec<usize> = (0..g.edges.len()).filter(|&k| g.edges[k].alive).collect();
    let junction = |n: usize| g.degree(n) >= 3;
    let mut refined: Vec<Vec<Refined>> = Vec::new();
    let mut paths_full: Vec<Vec<Point2<f64>>> = Vec::new();
    let (mut n_ok, mut n_bad, mut corners) = (0, 0, 0);
    for &k in &edges {
        let e = &g.edges[k];
        let pts: Vec<Point2<f64>> = g.points(e).into_iter().map(full).collect();
        let ca = if junction(e.a) { clear } else { 0.0 };
        let cb = if junction(e.b) { clear } else { 0.0 };
        let (rf, rej) = refine_branch(&prof, &pts, step, ca, cb);
        n_bad += rej;
        refined.push(rf);
        paths_full.push(pts);
    }
    // A line of constant width: a point whose width differs from the median by more than
    // 8 % has its profile disturbed (the outer edge of a corner, a neighbouring blob).
    let mut all_w: Vec<f64> = refined.iter().flatten().map(|r| r.width).collect();
    all_w.sort_by(f64::total_cmp);
    let med = all_w
        .get(all_w.len() / 2)
        .copied()
        .unwrap_or(2.0 * prof.half);
    for rf in &mut refined {
        let before = rf.len();
        rf.retain(|r| (r.width - med).abs() <= 0.08 * med);
        n_bad += before - rf.len();
        n_ok += rf.len();
        corners += fill_corners(rf, step, 0.03 / sx, med);
    }
    let fit_len = 0.03 / sx;
    // Junctions: intersection of their branches' centre-lines near them.
    let mut pos: std::collections::HashMap<usize, Point2<f64>> = std::collections::HashMap::new();
    for &n in &alive_nodes {
        if !junction(n) {
            continue;
        }
        let mut lines = Vec::new();
        let mut curves = Vec::new();
        for (j, &k) in edges.iter().enumerate() {
            let e = &g.edges[k];
            let total = crate::graph::cumulative(&paths_full[j])
                .last()
                .copied()
                .unwrap_or(0.0);
            for at_a in [true, false] {
                if (at_a && e.a != n) || (!at_a && e.b != n) {
                    continue;
                }
                let near: Vec<Point2<f64>> = refined[j]
                    .iter()
                    .filter(|r| {
                        let d = if at_a { r.s } else { total - r.s };
                        d <= clear + fit_len
                    })
                    .map(|r| r.p)
                    .collect();
                if let (Some(l), Some(c)) = (fit_line(&near), Curve::fit(&near)) {
                    lines.push(l);
                    curves.push(c);
                }
            }
        }
        let skel = full(g.nodes[n].pos);
        let guess = intersect(&lines)
            .filter(|p| (p - skel).norm() < 2.0 * clear)
            .unwrap_or(skel);
        let p = meet(&curves, guess)
            .filter(|p| (p - skel).norm() < 2.0 * clear)
            .unwrap_or(guess);
        pos.insert(n, p);
    }
    // Ends: march to the end of the ink (or to where the line widens into a blob).
    for (j, &k) in edges.iter().enumerate() {
        let e = &g.edges[k];
        for at_a in [true, false] {
            let n = if at_a { e.a } else { e.b };
            if junction(n) || pos.contains_key(&n) {
                continue;
            }
            let rf = &refined[j];
            let (start, dir, skip) = if rf.len() >= 2 {
                let m = rf.len().min(((fit_len / step) as usize).max(2));
                let tail: Vec<Point2<f64>> = if at_a {
                    rf[..m].iter().rev().map(|r| r.p).collect()
                } else {
                    rf[rf.len() - m..].iter().map(|r| r.p).collect()
                };
                let (_, d) = fit_line(&tail).unwrap_or((tail[0], Vector2::x()));
                (*tail.last().expect("2+ points"), d, 0.0)
            } else {
                // A stub too short to refine: from its other node towards the skeleton end.
                let other = if at_a { e.b } else { e.a };
                let from = pos.get(&other).copied().unwrap_or(full(g.nodes[other].pos));
                let to = full(g.nodes[n].pos);
                let d = (to - from).try_normalize(1e-9).unwrap_or_else(Vector2::x);
                (from, d, clear)
            };
            pos.insert(
                n,
                find_end(&prof, start, dir, skip, skip + 4.0 * prof.half + step),
            );
        }
    }
    // 7. Numbering and the track.
    let mut order: Vec<usize> = pos.keys().copied().collect();
    order.sort_by(|a, b| {
        let (pa, pb) = (pos[a], pos[b]);
        (pa.y, pa.x)
            .partial_cmp(&(pb.y, pb.x))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let id_of: std::collections::HashMap<usize, u32> = order
        .iter()
        .enumerate()
        .map(|(i, &n)| (n, i as u32 + 1))
        .collect();
    let mut paths: Vec<TrackPath> = Vec::new();
    for (j, &k) in edges.iter().enumerate() {
        let e = &g.edges[k];
        let (Some(&pa), Some(&pb)) = (pos.get(&e.a), pos.get(&e.b)) else {
            continue;
        };
        let mut pts: Vec<[f64; 2]> = vec![frame.world(pa)];
        pts.extend(refined[j].iter().map(|r| frame.world(r.p)));
        pts.push(frame.world(pb));
        pts.dedup_by(|a, b| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9);
        if pts.len() < 2 {
            continue;
        }
        paths.push(TrackPath {
            from: id_of[&e.a],
            to: id_of[&e.b],
            elements: vec![TrackElement::Line(pts)],
        });
    }
    if paths.is_empty() {
        return Err(bad("no branch left after cleaning".into()));
    }
    paths.sort_by_key(|p| (p.from.min(p.to), p.from.max(p.to)));
    let mut widths: Vec<f64> = refined
        .iter()
        .flatten()
        .filter(|r| r.width.is_finite())
        .map(|r| r.width * sx)
        .collect();
    widths.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        widths
            .get(((widths.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(2.0 * h0 * factor as f64 * sx)
    };
    let mut blob_end_nodes: Vec<u32> = alive_nodes
        .iter()
        .filter(|&&n| g.nodes[n].in_blob)
        .filter_map(|n| id_of.get(n).copied())
        .collect();
    blob_end_nodes.sort_unstable();
    Ok(Extraction {
        track: Track {
            width: pct(0.5),
            paths,
            start: None,
            finish: None,
        },
        line_width_m: pct(0.5),
        width_range_m: [pct(0.05), pct(0.95)],
        threshold: level as f64,
        levels: [ink as f64, paper as f64],
        factor,
        dropped_components: dropped,
        spurs_pruned: cleaning.spurs,
        thick_removed: cleaning.thick,
        blob_end_nodes,
        refined_points: n_ok,
        rejected_points: n_bad,
        corners,
    })
}

/// Re-measures the centre of the line at every vertex of `track` that lies at least
/// `clear_m` from its branch's ends and is not a corner: the distance between the vertex and the midpoint of the
/// line's edges on a profile along the polyline's own normal, metres (an independent check
/// of a centre-line against the image).
pub fn centre_offsets(
    img: &GrayImage,
    size_m: [f64; 2],
    track: &Track,
    level: f64,
    clear_m: f64,
) -> Vec<f64> {
    let s = size_m[0] / img.width() as f64;
    let prof = Profiler {
        img,
        level,
        half: track.width / 2.0 / s,
    };
    let to_px = |p: &Point2<f64>| Point2::new(p.x / s - 0.5, (size_m[1] - p.y) / s - 0.5);
    let mut out = Vec::new();
    for path in &track.paths {
        let pts: Vec<Point2<f64>> = path.polyline(0.005).iter().map(to_px).collect();
        let cum = crate::graph::cumulative(&pts);
        let total = *cum.last().unwrap_or(&0.0);
        let clear = clear_m / s;
        for i in 1..pts.len().saturating_sub(1) {
            if cum[i] < clear || total - cum[i] < clear {
                continue;
            }
            // Across a corner the centre is not defined by one profile: skip vertices where
            // the polyline turns by more than 10 degrees.
            let (u, v) = (pts[i] - pts[i - 1], pts[i + 1] - pts[i]);
            if u.angle(&v) > 10f64.to_radians() {
                continue;
            }
            let t = (pts[i + 1] - pts[i - 1])
                .try_normalize(1e-12)
                .unwrap_or_else(Vector2::x);
            let n = Vector2::new(-t.y, t.x);
            if let Some((c, w)) = prof.centre(pts[i], n)
                && (w - 2.0 * prof.half).abs() < 0.3 * 2.0 * prof.half
            {
                out.push((c - pts[i]).norm() * s);
            }
        }
    }
    out
}
