//! Built-in layouts, accepted wherever a layout file is: `builtin` (our arena, markers along
//! all four edges) and `eyantra2012` (the e-Yantra 2012 black-line arena as measured).

use std::f64::consts::{FRAC_PI_2, PI};

use crate::MarkersError;
use crate::layout::{
    Forward, GridSpec, Layout, MarkerPlacement, RobotMarker, Track, TrackElement, TrackPath,
};

/// Six feet in metres: the side of both built-in arenas.
pub const SIX_FEET: f64 = 1.8288;

/// Names accepted by [`by_name`].
pub const NAMES: &[&str] = &["builtin", "eyantra2012"];

/// A built-in layout by name.
pub fn by_name(name: &str) -> Option<Layout> {
    match name {
        "builtin" => Some(builtin_arena()),
        "eyantra2012" => Some(eyantra2012()),
        _ => None,
    }
}

fn robot() -> RobotMarker {
    RobotMarker {
        dictionary: "DICT_7X7_50".into(),
        id: 0,
        side: 0.09,
        height: 0.105,
        forward: Forward::Up,
        offset: [0.0, 0.0],
    }
}

/// Our arena: 6x6 ft, 28 DICT_5X5_250 markers of 6 cm spread along all four edges (so the
/// camera pose is constrained from every side of the floor, not just from one strip), and a
/// track with straights, curves, a loop split in two branches, and a grid.
pub fn builtin_arena() -> Layout {
    let side = 0.06;
    let inset = 0.05; // marker centre from the sheet edge
    let per_edge = 7;
    let span = SIX_FEET - 2.0 * inset;
    let mut markers = Vec::new();
    // Counter-clockwise from the bottom-left corner; each edge owns its first corner.
    let corners = [
        [inset, inset],
        [SIX_FEET - inset, inset],
        [SIX_FEET - inset, SIX_FEET - inset],
        [inset, SIX_FEET - inset],
    ];
    for e in 0..4 {
        let a = corners[e];
        let b = corners[(e + 1) % 4];
        for k in 0..per_edge {
            let t = k as f64 / per_edge as f64;
            markers.push(MarkerPlacement {
                id: markers.len(),
                side,
                center: [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t],
                // Markers read upright from the arena's centre.
                angle: e as f64 * FRAC_PI_2,
            });
        }
    }
    debug_assert!((span / per_edge as f64) > side);

    let line = |pts: &[[f64; 2]]| TrackElement::Line(pts.to_vec());
    let arc = |cx: f64, cy: f64, r: f64, start: f64, sweep: f64| TrackElement::Arc {
        center: [cx, cy],
        radius: r,
        start,
        sweep,
    };
    let path = |from, to, elements| TrackPath { from, to, elements };
    let paths = vec![
        // 1 start → 2: straight along the bottom.
        path(1, 2, vec![line(&[[0.30, 0.25], [1.20, 0.25]])]),
        // 2 → 3: quarter turn to the left, then up.
        path(
            2,
            3,
            vec![
                arc(1.20, 0.55, 0.30, -FRAC_PI_2, FRAC_PI_2),
                line(&[[1.50, 0.55], [1.50, 0.95]]),
            ],
        ),
        // 3 → 4: the loop, its right and left halves as two branches.
        path(3, 4, vec![arc(1.50, 1.10, 0.15, -FRAC_PI_2, PI)]),
        path(3, 4, vec![arc(1.50, 1.10, 0.15, -FRAC_PI_2, -PI)]),
        // 4 → 5: up, then left along the top to the grid's top-right node.
        path(
            4,
            5,
            vec![
                line(&[[1.50, 1.25], [1.50, 1.40]]),
                arc(1.35, 1.40, 0.15, 0.0, FRAC_PI_2),
                line(&[[1.35, 1.55], [0.90, 1.55]]),
            ],
        ),
        // The grid: nodes 5..13 on x = 0.3/0.6/0.9, y = 1.55/1.25/0.95.
        path(5, 6, vec![line(&[[0.90, 1.55], [0.60, 1.55]])]),
        path(6, 7, vec![line(&[[0.60, 1.55], [0.30, 1.55]])]),
        path(8, 9, vec![line(&[[0.90, 1.25], [0.60, 1.25]])]),
        path(9, 10, vec![line(&[[0.60, 1.25], [0.30, 1.25]])]),
        path(11, 12, vec![line(&[[0.90, 0.95], [0.60, 0.95]])]),
        path(12, 13, vec![line(&[[0.60, 0.95], [0.30, 0.95]])]),
        path(5, 8, vec![line(&[[0.90, 1.55], [0.90, 1.25]])]),
        path(8, 11, vec![line(&[[0.90, 1.25], [0.90, 0.95]])]),
        path(6, 9, vec![line(&[[0.60, 1.55], [0.60, 1.25]])]),
        path(9, 12, vec![line(&[[0.60, 1.25], [0.60, 0.95]])]),
        path(7, 10, vec![line(&[[0.30, 1.55], [0.30, 1.25]])]),
        path(10, 13, vec![line(&[[0.30, 1.25], [0.30, 0.95]])]),
        // 13 → 14 finish: down, a right turn, and a straight to the finish.
        path(
            13,
            14,
            vec![
                line(&[[0.30, 0.95], [0.30, 0.60]]),
                arc(0.45, 0.60, 0.15, PI, FRAC_PI_2),
                line(&[[0.45, 0.45], [0.85, 0.45]]),
            ],
        ),
    ];
    Layout {
        name: "tagtrail built-in arena (6x6 ft, markers on all four edges)".into(),
        dictionary: "DICT_5X5_250".into(),
        size: [SIX_FEET, SIX_FEET],
        border_bits: 1,
        markers,
        grids: vec![],
        charuco: None,
        track: Some(Track {
            width: 0.02,
            paths,
            start: Some(1),
            finish: Some(14),
        }),
        robot: Some(robot()),
    }
}

/// The e-Yantra 2012 arena: its 22x2 GridBoard strip (DICT_5X5_250, 6 cm markers, nominal
/// 1 cm gaps) placed as measured on the artwork (`marker_layout.csv` of the shared data): the
/// printed pitch is 7.0335 cm along the strip (not 7.00) and 7.02 cm between the rows, and the
/// strip's bottom-left corner is at (2.944, 3.100) cm from the artwork's bottom-left corner
/// (least-squares fit of the 44 measured centres, max residual 0.026 cm). The track is not
/// built in: import `Ideal_File.txt` with [`import_eyantra_ideal`] (see its note on frames).
pub fn eyantra2012() -> Layout {
    Layout {
        name: "e-Yantra 2012 black-line arena (6x6 ft, 22x2 marker strip as measured)".into(),
        dictionary: "DICT_5X5_250".into(),
        size: [SIX_FEET, SIX_FEET],
        border_bits: 1,
        markers: vec![],
        grids: vec![GridSpec {
            markers_x: 22,
            markers_y: 2,
            marker: 0.06,
            separation: 0.01,
            origin: [0.029440, 0.031000],
            first_id: 0,
            pitch: Some([0.070335, 0.070200]),
        }],
        charuco: None,
        track: None,
        robot: Some(robot()),
    }
}

/// Reads an e-Yantra ideal file (`x_cm y_cm prev_node next_node branch`, tab or space
/// separated) into a track whose branches are the file's branches, in metres. The 2012 file
/// is in the original tool's frame (origin at the marker strip), which differs from the
/// artwork's frame by a scale of ≈1.0048 and a shift of ≈(1.69, 2.75) cm; `scale` and
/// `offset_m` map file coordinates into the layout frame: `p = scale·p_file + offset`.
pub fn import_eyantra_ideal(
    text: &str,
    width: f64,
    scale: f64,
    offset_m: [f64; 2],
) -> Result<Track, MarkersError> {
    let mut paths: Vec<TrackPath> = Vec::new();
    let mut current: Option<(u32, u32, u32)> = None;
    let mut points: Vec<[f64; 2]> = Vec::new();
    let flush =
        |paths: &mut Vec<TrackPath>, key: Option<(u32, u32, u32)>, points: &mut Vec<[f64; 2]>| {
            if let Some((from, to, _)) = key
                && points.len() >= 2
            {
                paths.push(TrackPath {
                    from,
                    to,
                    elements: vec![TrackElement::Line(std::mem::take(points))],
                });
            }
            points.clear();
        };
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line
            .split(['\t', ',', ' '])
            .filter(|s| !s.is_empty())
            .collect();
        let bad = |what: &str| {
            MarkersError::Layout(format!("ideal file line {}: {what}: `{line}`", n + 1))
        };
        if f.len() != 5 {
            return Err(bad(
                "expected 5 fields (x_cm y_cm prev_node next_node branch)",
            ));
        }
        let x: f64 = f[0].parse().map_err(|_| bad("x is not a number"))?;
        let y: f64 = f[1].parse().map_err(|_| bad("y is not a number"))?;
        if !(x.is_finite() && y.is_finite()) {
            return Err(bad("x/y not finite"));
        }
        let ints: Result<Vec<u32>, _> = f[2..].iter().map(|s| s.parse::<u32>()).collect();
        let ints = ints.map_err(|_| bad("node and branch ids must be non-negative integers"))?;
        let key = (ints[0], ints[1], ints[2]);
        if current != Some(key) {
            flush(&mut paths, current, &mut points);
            current = Some(key);
        }
        points.push([
            scale * x / 100.0 + offset_m[0],
            scale * y / 100.0 + offset_m[1],
        ]);
    }
    flush(&mut paths, current, &mut points);
    if paths.is_empty() {
        return Err(MarkersError::Layout(
            "ideal file has no branch with 2 or more points".into(),
        ));
    }
    Ok(Track {
        width,
        start: paths.first().map(|p| p.from),
        finish: paths.last().map(|p| p.to),
        paths,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_validate_and_round_trip_through_toml() {
        for name in NAMES {
            let l = by_name(name).unwrap();
            l.validate().unwrap();
            assert_eq!(
                Layout::from_toml_str(&l.to_toml_string()).unwrap(),
                l,
                "{name}"
            );
        }
        assert!(by_name("nope").is_none());
    }

    #[test]
    fn builtin_markers_lie_inside_the_floor_and_apart() {
        let l = builtin_arena();
        let m = l.placed_markers();
        assert_eq!(m.len(), 28);
        for a in &m {
            for c in &a.corners {
                assert!(c.x > 0.0 && c.y > 0.0 && c.x < SIX_FEET && c.y < SIX_FEET);
            }
            for b in &m {
                if a.id != b.id {
                    assert!((a.center - b.center).norm() > 0.1);
                }
            }
        }
    }

    #[test]
    fn builtin_track_is_connected_at_its_nodes() {
        let l = builtin_arena();
        let t = l.track.as_ref().unwrap();
        let mut node_pos: std::collections::BTreeMap<u32, nalgebra::Point2<f64>> =
            Default::default();
        for p in &t.paths {
            let pts = p.polyline(0.005);
            for (node, q) in [(p.from, pts[0]), (p.to, *pts.last().unwrap())] {
                let known = *node_pos.entry(node).or_insert(q);
                assert!((known - q).norm() < 1e-9, "node {node} at {known} and {q}");
            }
            for w in p.elements.windows(2) {
                let end = *w[0].sample(0.005).last().unwrap();
                let start = w[1].sample(0.005)[0];
                assert!(
                    (end - start).norm() < 1e-9,
                    "pieces of {}->{} join",
                    p.from,
                    p.to
                );
            }
        }
        assert_eq!(node_pos.len(), 14);
    }

    #[test]
    fn eyantra_strip_matches_the_measured_centres() {
        // Spot values of marker_layout.csv (measured centres, cm): id 0 (5.97, 13.12),
        // id 21 top-right, id 43 (153.64, 6.10).
        let m = eyantra2012().placed_markers();
        let at = |id: usize| m.iter().find(|p| p.id == id).unwrap().center * 100.0;
        assert!((at(0) - nalgebra::Point2::new(5.97, 13.12)).norm() < 0.05);
        assert!((at(43) - nalgebra::Point2::new(153.64, 6.10)).norm() < 0.05);
    }

    #[test]
    fn ideal_file_import() {
        let text = "1.0\t2.0\t1\t2\t1\n2.0\t2.0\t1\t2\t1\n2.0\t3.0\t2\t3\t2\n2.0\t4.0\t2\t3\t2\n";
        let t = import_eyantra_ideal(text, 0.02, 1.0, [0.0, 0.0]).unwrap();
        assert_eq!(t.paths.len(), 2);
        assert_eq!((t.paths[1].from, t.paths[1].to), (2, 3));
        assert_eq!(
            t.paths[0].polyline(1.0)[1],
            nalgebra::Point2::new(0.02, 0.02)
        );
        let e = import_eyantra_ideal("1.0\tx\t1\t2\t1\n", 0.02, 1.0, [0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("line 1"), "{e}");
    }
}
