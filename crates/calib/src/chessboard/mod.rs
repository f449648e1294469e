//! Chessboard inner-corner detection.
//!
//! ```text
//! image ─ (half resolution) ─ response.rs ChESS ─ candidates.rs peaks ─ grid.rs lattice growth
//!       ─ checker test ─ order.rs OpenCV order ─ subpix.rs refinement at full resolution
//! ```
//! The search runs coarse to fine: at quarter and half resolution while those levels are at
//! least 200 px on their shorter side (16x / 4x fewer pixels; the ChESS ring then spans ±20 /
//! ±10 px), then at full resolution if that fails, so small boards are found too. `cols`/`rows` count INNER corners, as OpenCV does.

/// Candidate X-junctions from the response.
pub mod candidates;
/// Lattice growth with the edge test.
pub mod grid;
/// OpenCV corner order.
pub mod order;
/// The ChESS response.
pub mod response;

use nalgebra::{Point2, Point3};
use serde::{Deserialize, Serialize};
use tagtrail_geometry::CameraModel;
use tagtrail_image::GrayImage;

use crate::CalibError;
use crate::observation::Correspondence;
use crate::subpix::{SubpixConfig, SubpixMethod, refine_corners, refine_corners_through};

/// Detector parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChessboardConfig {
    /// Candidates weaker than this fraction of the strongest response are ignored (default
    /// 0.03: a corner in a shadow at 1/5 of the contrast still passes, sensor noise does not).
    pub min_response_fraction: f64,
    /// Seeds tried per level before giving up (default 40).
    pub max_seeds: usize,
    /// Sub-pixel refinement.
    pub subpix: SubpixConfig,
    /// Caps the refinement's half window at this fraction of the smallest corner spacing
    /// (default 0.45), so the window never takes in a neighbouring corner's edges. `None`
    /// uses `subpix.half_window` as given, which is what OpenCV's sample does: on `left02.jpg`
    /// (21 px spacing) its 23 px window moves corners by up to 6 px and triples that view's
    /// RMS (1.18 px against 0.35 px with the cap).
    pub max_window_fraction: Option<f64>,
    /// Search the image at half and quarter resolution first, while the level's shorter side
    /// is at least 200 px (default true), then at full resolution if that fails.
    pub half_resolution_first: bool,
}

impl Default for ChessboardConfig {
    fn default() -> Self {
        ChessboardConfig {
            min_response_fraction: 0.03,
            max_seeds: 40,
            subpix: SubpixConfig {
                presmooth_sigma: 1.5,
                method: SubpixMethod::XJunction,
                ..SubpixConfig::default()
            },
            max_window_fraction: Some(0.45),
            half_resolution_first: true,
        }
    }
}

/// A found board.
#[derive(Debug, Clone, PartialEq)]
pub struct Chessboard {
    /// Inner corners, `cols` per row, row by row, in OpenCV's order (pixels, integer = pixel
    /// centre).
    pub corners: Vec<Point2<f64>>,
    /// Inner corners per row.
    pub cols: usize,
    /// Rows of inner corners.
    pub rows: usize,
    /// True when `cols + rows` is even: the board looks the same turned by 180° and corner 0
    /// is, by convention, the one nearest the image's top-left.
    pub symmetric: bool,
    /// Smallest distance between neighbouring corners, pixels.
    pub min_spacing: f64,
    /// Half window used for the sub-pixel refinement, pixels.
    pub subpix_half_window: usize,
}

impl Chessboard {
    /// The corners paired with the board's object points for squares of `square` metres
    /// ([`chessboard_object_points`]), point `id` = corner index.
    pub fn correspondences(&self, square: f64) -> Vec<Correspondence> {
        chessboard_object_points(self.cols, self.rows, square)
            .into_iter()
            .zip(&self.corners)
            .enumerate()
            .map(|(id, (object, image))| Correspondence {
                id,
                object,
                image: *image,
            })
            .collect()
    }

    /// The same board with every corner fitted again, from its current position, as the
    /// crossing of the arcs that `lens` (a camera estimate) makes of the board's straight
    /// edges: the second pass of a calibration (`bend.rs`). Only the X-junction fit models the
    /// bend; a corner it refuses keeps its position. With the bend modelled a wider window no
    /// longer pays for its curvature, so this pass uses [`REFIT_HALF_WINDOW`] (still capped at
    /// `max_window_fraction` of the corner spacing).
    pub fn refit_through(
        &self,
        img: &GrayImage,
        config: &ChessboardConfig,
        lens: &CameraModel,
    ) -> Chessboard {
        let half_window = match config.max_window_fraction {
            Some(f) => REFIT_HALF_WINDOW
                .max(config.subpix.half_window)
                .min((f * self.min_spacing).floor() as usize)
                .max(self.subpix_half_window),
            None => self.subpix_half_window,
        };
        let sub = SubpixConfig {
            half_window,
            ..config.subpix
        };
        let mut corners = self.corners.clone();
        refine_corners_through(img, &mut corners, &sub, lens);
        Chessboard {
            corners,
            subpix_half_window: half_window,
            ..self.clone()
        }
    }
}

/// Half window of the second pass, pixels. On the 20-view renders (seed 11, 16x16
/// supersampled, noise 1 DN) the fitted corners lie 0.0053 / 0.0042 / 0.0035 px (mean) from
/// the truth at half windows 11 / 14 / 17 with the bend modelled.
pub const REFIT_HALF_WINDOW: usize = 17;

/// The board's inner corners in its own frame, in the order of [`Chessboard::corners`]:
/// `(c·square, r·square, 0)` with x along a row and y down the rows (OpenCV's object points).
pub fn chessboard_object_points(cols: usize, rows: usize, square: f64) -> Vec<Point3<f64>> {
    let mut out = Vec::with_capacity(cols * rows);
    for r in 0..rows {
        for c in 0..cols {
            out.push(Point3::new(c as f64 * square, r as f64 * square, 0.0));
        }
    }
    out
}

/// The smallest image side searched.
const MIN_SIDE: usize = 2 * response::BORDER + 8;
/// A pyramid level is searched when its shorter side is at least this (so a 640x480 image is
/// searched at 320x240 first, 1280x960 at 320x240 then 640x480).
const MIN_LEVEL_SIDE: usize = 200;

/// Finds a `cols × rows` inner-corner chessboard; `Ok(None)` when there is none (or not all of
/// it is visible).
pub fn find_chessboard(
    img: &GrayImage,
    cols: usize,
    rows: usize,
    config: &ChessboardConfig,
) -> Result<Option<Chessboard>, CalibError> {
    if cols < 2 || rows < 2 {
        return Err(CalibError::InvalidConfig {
            field: "cols/rows",
            expected: "at least 2 inner corners each",
            value: format!("{cols}x{rows}"),
        });
    }
    if !(config.min_response_fraction.is_finite()
        && (0.0..1.0).contains(&config.min_response_fraction))
    {
        return Err(CalibError::InvalidConfig {
            field: "min_response_fraction",
            expected: "in [0, 1)",
            value: config.min_response_fraction.to_string(),
        });
    }
    if img.width() < MIN_SIDE || img.height() < MIN_SIDE {
        return Ok(None);
    }
    // Coarse to fine: a level is tried when its image is at least MIN_LEVEL_SIDE on its
    // shorter side; each halving makes the search 4x cheaper and the ChESS ring twice as wide.
    let mut pyramid: Vec<GrayImage> = vec![];
    if config.half_resolution_first {
        let mut cur: Option<&GrayImage> = Some(img);
        while let Some(im) = cur {
            if im.width().min(im.height()) / 2 < MIN_LEVEL_SIDE || pyramid.len() == 2 {
                break;
            }
            let (d, w, h) = response::half(im.as_bytes(), im.width(), im.height());
            pyramid.push(
                GrayImage::from_vec(w, h, d).map_err(|e| CalibError::Failed {
                    reason: e.to_string(),
                })?,
            );
            cur = pyramid.last();
        }
    }
    for level in (0..=pyramid.len()).rev() {
        let im = if level == 0 { img } else { &pyramid[level - 1] };
        let scale = (1u32 << level) as f64;
        // Pixel i of level L covers full-resolution pixels 2^L·i … 2^L·i + 2^L − 1.
        let offset = (scale - 1.0) / 2.0;
        let found = search(im, cols, rows, config).map(|(w, h, g)| {
            let g = g
                .into_iter()
                .map(|p| Point2::new(scale * p.x + offset, scale * p.y + offset))
                .collect::<Vec<_>>();
            (w, h, g)
        });
        let Some((w, h, grid)) = found else { continue };
        let Some(ordered) = order::order(img, w, h, grid, cols, rows) else {
            continue;
        };
        let mut corners = ordered.corners;
        let min_spacing = min_spacing(&corners, cols, rows);
        let half_window = match config.max_window_fraction {
            Some(f) => config
                .subpix
                .half_window
                .min((f * min_spacing).floor() as usize),
            None => config.subpix.half_window,
        }
        .max(2);
        let sub = SubpixConfig {
            half_window,
            ..config.subpix
        };
        refine_corners(img, &mut corners, &sub);
        return Ok(Some(Chessboard {
            corners,
            cols,
            rows,
            symmetric: ordered.symmetric,
            min_spacing,
            subpix_half_window: half_window,
        }));
    }
    Ok(None)
}

fn min_spacing(g: &[Point2<f64>], cols: usize, rows: usize) -> f64 {
    let mut m = f64::INFINITY;
    for r in 0..rows {
        for c in 0..cols {
            let p = g[r * cols + c];
            if c + 1 < cols {
                m = m.min((g[r * cols + c + 1] - p).norm());
            }
            if r + 1 < rows {
                m = m.min((g[(r + 1) * cols + c] - p).norm());
            }
        }
    }
    m
}

/// One level: candidates, lattice growth from the strongest seeds, shape and checker tests.
/// Returns the lattice's width, height (`cols × rows` or `rows × cols`) and row-major
/// positions in `img` pixels.
fn search(
    img: &GrayImage,
    cols: usize,
    rows: usize,
    config: &ChessboardConfig,
) -> Option<(usize, usize, Vec<Point2<f64>>)> {
    let (w, h) = (img.width(), img.height());
    let resp = response::chess_response(img.as_bytes(), w, h);
    let cands = candidates::find_candidates(
        &resp,
        w,
        h,
        config.min_response_fraction,
        8 * cols * rows + 400,
    );
    if cands.len() < cols * rows {
        return None;
    }
    let pos: Vec<Point2<f64>> = cands.iter().map(|c| c.pos).collect();
    let score: Vec<f64> = cands.iter().map(|c| c.score).collect();
    let mut tried = vec![false; pos.len()];
    let mut seeds = 0;
    for seed in 0..pos.len() {
        if seeds >= config.max_seeds {
            break;
        }
        if tried[seed] {
            continue;
        }
        seeds += 1;
        let Some(mut lattice) = grid::grow(img, &pos, seed) else {
            continue;
        };
        // Whatever this seed grew, its members would grow the same lattice again.
        for &k in lattice.values() {
            tried[k] = true;
        }
        grid::keep_x_junctions(img, &mut lattice, &pos);
        if lattice.is_empty() {
            continue;
        }
        let Some((lw, lh, idx)) = grid::find_window(&lattice, &score, cols, rows) else {
            continue;
        };
        let g: Vec<Point2<f64>> = idx.iter().map(|&k| pos[k]).collect();
        if checker_consistent(img, &g, lw, lh) {
            return Some((lw, lh, g));
        }
    }
    None
}

/// Adjacent squares must alternate dark/light everywhere (compared locally, so a lighting
/// gradient across the board does not matter).
fn checker_consistent(img: &GrayImage, g: &[Point2<f64>], w: usize, h: usize) -> bool {
    let cell = |i: usize, j: usize| {
        let c = (g[j * w + i].coords
            + g[j * w + i + 1].coords
            + g[(j + 1) * w + i].coords
            + g[(j + 1) * w + i + 1].coords)
            / 4.0;
        img.sample_bilinear(c.x, c.y)
    };
    let (cw, ch) = (w - 1, h - 1);
    let mut v = vec![0.0; cw * ch];
    for j in 0..ch {
        for i in 0..cw {
            v[j * cw + i] = cell(i, j);
        }
    }
    let mut sign = 0.0;
    for j in 0..ch {
        for i in 0..cw {
            let parity = if (i + j) % 2 == 0 { 1.0 } else { -1.0 };
            let mut check = |other: f64| {
                let d = parity * (v[j * cw + i] - other);
                if d.abs() < 4.0 {
                    return false;
                }
                if sign == 0.0 {
                    sign = d.signum();
                }
                d.signum() == sign
            };
            if i + 1 < cw && !check(v[j * cw + i + 1]) {
                return false;
            }
            if j + 1 < ch && !check(v[(j + 1) * cw + i]) {
                return false;
            }
        }
    }
    true
}
