//! What a layout holds, in numbers: marker count, ids and sizes, the extent of the markers,
//! the track's length and nodes. For summaries before printing (`tagtrail arena show`) and
//! for checking a print against its layout.

use std::collections::BTreeSet;

use tagtrail_markers::layout::{Layout, TrackElement};

/// Numbers describing a layout.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutSummary {
    /// Number of markers on the floor or sheet (singles, grids and ChArUco together).
    pub markers: usize,
    /// Smallest and largest id, if any marker.
    pub id_range: Option<(usize, usize)>,
    /// Distinct marker sides, metres, ascending.
    pub sides: Vec<f64>,
    /// Bounding box of all marker corners `[x0, y0, x1, y1]`, metres.
    pub marker_extent: Option<[f64; 4]>,
    /// Branches of the track.
    pub track_paths: usize,
    /// Distinct node ids of the track.
    pub track_nodes: usize,
    /// Length of the track's centre line, metres (arcs exactly; pieces that do not meet are
    /// joined by straight steps, as they are drawn).
    pub track_length: f64,
    /// Corners of the ChArUco chessboard (inner corners), if any.
    pub charuco_corners: usize,
}

/// Summarises a layout.
pub fn summarize(layout: &Layout) -> LayoutSummary {
    let placed = layout.placed_markers();
    let mut sides: Vec<f64> = placed.iter().map(|m| m.side).collect();
    sides.sort_by(f64::total_cmp);
    sides.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let marker_extent =
        placed
            .iter()
            .flat_map(|m| m.corners)
            .fold(None, |b: Option<[f64; 4]>, c| {
                Some(match b {
                    None => [c.x, c.y, c.x, c.y],
                    Some(b) => [b[0].min(c.x), b[1].min(c.y), b[2].max(c.x), b[3].max(c.y)],
                })
            });
    let (mut length, mut nodes, mut paths) = (0.0, BTreeSet::new(), 0);
    if let Some(t) = &layout.track {
        paths = t.paths.len();
        for p in &t.paths {
            nodes.insert(p.from);
            nodes.insert(p.to);
            // Length of the straight steps between consecutive points of the branch.
            let mut last: Option<[f64; 2]> = None;
            let step = |to: [f64; 2], last: &mut Option<[f64; 2]>| {
                let d = last.map_or(0.0, |l| (to[0] - l[0]).hypot(to[1] - l[1]));
                *last = Some(to);
                d
            };
            for e in &p.elements {
                match e {
                    TrackElement::Line(pts) => {
                        for &q in pts {
                            length += step(q, &mut last);
                        }
                    }
                    TrackElement::Arc {
                        center,
                        radius,
                        start,
                        sweep,
                    } => {
                        let at =
                            |a: f64| [center[0] + radius * a.cos(), center[1] + radius * a.sin()];
                        length += step(at(*start), &mut last) + radius * sweep.abs();
                        last = Some(at(start + sweep));
                    }
                }
            }
        }
    }
    LayoutSummary {
        markers: placed.len(),
        id_range: placed
            .first()
            .map(|f| (f.id, placed.last().map_or(f.id, |l| l.id))),
        sides,
        marker_extent,
        track_paths: paths,
        track_nodes: nodes.len(),
        track_length: length,
        charuco_corners: layout
            .charuco
            .as_ref()
            .map_or(0, |c| c.chessboard_corners().len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;
    use tagtrail_markers::builtin;

    #[test]
    fn builtin_arena_numbers() {
        let s = summarize(&builtin::builtin_arena());
        assert_eq!(s.markers, 28);
        assert_eq!(s.id_range, Some((0, 27)));
        assert_eq!(s.sides, vec![0.06]);
        assert_eq!((s.track_paths, s.track_nodes), (18, 14));
        // Straights and arcs of the built-in track, added by hand.
        let straights = 0.90 + 0.40 + 0.15 + 0.45 + 6.0 * 0.30 + 6.0 * 0.30 + 0.35 + 0.40;
        let arcs = 0.30 * PI / 2.0 + 2.0 * 0.15 * PI + 0.15 * PI / 2.0 + 0.15 * PI / 2.0;
        assert!(
            (s.track_length - (straights + arcs)).abs() < 1e-9,
            "{}",
            s.track_length
        );
        let e = s.marker_extent.unwrap();
        assert!((e[0] - 0.02).abs() < 1e-12 && (e[2] - (builtin::SIX_FEET - 0.02)).abs() < 1e-12);
        let strip = summarize(&builtin::eyantra2012());
        assert_eq!(
            (strip.markers, strip.track_paths, strip.track_length),
            (44, 0, 0.0)
        );
    }
}
