//! ChArUco corners from detected markers. Each inner chessboard corner touches two white
//! squares, each holding a marker. The markers found among those neighbours give a local
//! homography (board plane → image) from their corners, which predicts the chessboard corner
//! to a fraction of a pixel even through lens distortion (the neighbourhood is small); the
//! prediction is then refined on the image (`subpix.rs`) with a window that stays clear of
//! the markers' own corners. Works for the current (OpenCV ≥ 4.6) and the legacy pattern,
//! since the marker squares come from `CharucoSpec::has_marker`.

use std::collections::HashMap;

use nalgebra::Point2;
use serde::{Deserialize, Serialize};
use tagtrail_geometry::Homography;
use tagtrail_image::GrayImage;
use tagtrail_markers::layout::CharucoSpec;

use crate::observation::{Correspondence, MarkerObservation};
use crate::subpix::{SubpixConfig, refine_corners};

/// Interpolation parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CharucoConfig {
    /// Adjacent markers that must be found for a corner (1 or 2; default 2, OpenCV's
    /// `minMarkers`).
    pub min_markers: usize,
    /// Refinement (default: pre-smoothing σ 1.5 px, which on renders lowers the median corner
    /// error from 0.038-0.050 to 0.021-0.023 px and the worst from 0.08-0.11 to 0.05-0.08 px).
    pub subpix: SubpixConfig,
    /// The half window is capped at this fraction of the distance (pixels) from the
    /// predicted corner to the nearest corner of an adjacent marker (default 0.5: the marker
    /// corners, which lie on the window's diagonals, then stay outside it).
    pub window_fraction: f64,
    /// OpenCV's window instead (`CharucoDetector`, and `interpolateCornersCharuco` before it):
    /// half window `min(10, ⌊d − 2⌋)` (at least 1) for the distance `d` to the nearest marker
    /// corner, ignoring `window_fraction` and `subpix.half_window`. With
    /// [`CharucoConfig::opencv`] (no pre-smoothing) the corners are OpenCV 5.1's to
    /// 0.013 px (mean) on its ChArUco tutorial photos, for comparisons with OpenCV's
    /// calibrations (default false).
    #[serde(default)]
    pub opencv_window: bool,
}

impl Default for CharucoConfig {
    fn default() -> Self {
        CharucoConfig {
            min_markers: 2,
            subpix: SubpixConfig {
                presmooth_sigma: 1.5,
                ..SubpixConfig::default()
            },
            window_fraction: 0.5,
            opencv_window: false,
        }
    }
}

impl CharucoConfig {
    /// OpenCV's refinement: its window rule ([`CharucoConfig::opencv_window`]) and no
    /// pre-smoothing; iterated to convergence (OpenCV stops at 0.1 px movement, which leaves
    /// its corners dependent on its marker corners; converged, they match its output better:
    /// 0.013 against 0.019 px mean on the tutorial photos).
    pub fn opencv() -> Self {
        CharucoConfig {
            subpix: SubpixConfig::default(),
            opencv_window: true,
            ..CharucoConfig::default()
        }
    }
}

/// Marker id of each white square `(x, y)` (counted from the top-left), in OpenCV's order.
fn square_ids(spec: &CharucoSpec) -> HashMap<(usize, usize), usize> {
    let mut out = HashMap::new();
    let mut id = spec.first_id;
    for y in 0..spec.squares_y {
        for x in 0..spec.squares_x {
            if spec.has_marker(x, y) {
                out.insert((x, y), id);
                id += 1;
            }
        }
    }
    out
}

/// The board's chessboard corners found in `img` from the detected `markers`: `id` is the
/// ChArUco corner id (row by row from the top-left inner corner), `object` its position in
/// the layout frame.
pub fn interpolate_corners(
    img: &GrayImage,
    spec: &CharucoSpec,
    markers: &[MarkerObservation],
    config: &CharucoConfig,
) -> Vec<Correspondence> {
    let squares = square_ids(spec);
    let placed: HashMap<usize, [nalgebra::Point3<f64>; 4]> = spec
        .placed_markers()
        .into_iter()
        .map(|m| (m.id, m.corners))
        .collect();
    // Markers seen exactly once (a repeated id is ambiguous and not used).
    let mut seen: HashMap<usize, Option<&MarkerObservation>> = HashMap::new();
    for m in markers {
        seen.entry(m.id)
            .and_modify(|e| *e = None)
            .or_insert(Some(m));
    }
    let board_corners = spec.chessboard_corners();
    let cols = spec.squares_x - 1;
    let mut out = vec![];
    for (id, p) in board_corners.iter().enumerate() {
        let (cx, cy) = (id % cols + 1, id / cols + 1);
        let mut src = vec![];
        let mut dst = vec![];
        for (sx, sy) in [(cx - 1, cy - 1), (cx, cy - 1), (cx - 1, cy), (cx, cy)] {
            let Some(mid) = squares.get(&(sx, sy)) else {
                continue;
            };
            let (Some(Some(obs)), Some(obj)) = (seen.get(mid), placed.get(mid)) else {
                continue;
            };
            for (o, q) in obj.iter().zip(&obs.corners) {
                src.push(Point2::new(o.x, o.y));
                dst.push(*q);
            }
        }
        if src.len() / 4 < config.min_markers.max(1) {
            continue;
        }
        let h = if src.len() == 4 {
            Homography::from_4_points(
                &[src[0], src[1], src[2], src[3]],
                &[dst[0], dst[1], dst[2], dst[3]],
            )
        } else {
            Homography::estimate(&src, &dst)
        };
        let Ok(h) = h else { continue };
        let Some(q) = h.apply(&Point2::new(p.x, p.y)) else {
            continue;
        };
        if !(q.x >= 0.0
            && q.y >= 0.0
            && q.x <= img.width() as f64 - 1.0
            && q.y <= img.height() as f64 - 1.0)
        {
            continue;
        }
        let nearest = dst
            .iter()
            .map(|d| (d - q).norm())
            .fold(f64::INFINITY, f64::min);
        let half = if config.opencv_window {
            // OpenCV: int(minDist - 2), 0 -> 1, capped at 10.
            ((nearest - 2.0).max(0.0) as usize).clamp(1, 10)
        } else {
            let half = config
                .subpix
                .half_window
                .min((config.window_fraction * nearest).floor() as usize);
            if half < 2 {
                continue;
            }
            half
        };
        let mut c = [q];
        refine_corners(
            img,
            &mut c,
            &SubpixConfig {
                half_window: half,
                ..config.subpix
            },
        );
        out.push(Correspondence {
            id,
            object: *p,
            image: c[0],
        });
    }
    out
}
