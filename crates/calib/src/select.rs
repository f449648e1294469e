//! Choosing frames from a video: no key presses, the frames that make a good calibration.
//!
//! 1. **Sharp.** Each candidate's sharpness is the mean, over its points, of the steepest
//!    gradient near the point divided by the local contrast (1/edge width, px⁻¹, so lighting
//!    does not matter). Candidates under half the median sharpness are motion-blurred or out of
//!    focus and are dropped.
//! 2. **Diverse and covering.** Greedy: start from the candidate with most points, then
//!    repeatedly add the one that covers most image cells not yet covered plus most new board
//!    orientation (its angle, degrees / 10, to the nearest chosen board normal, from a rough
//!    pinhole pose), until `max_frames` are chosen or nothing new is added.

use nalgebra::{Point2, Vector3};
use serde::{Deserialize, Serialize};
use tagtrail_geometry::{CameraModel, Distortion};
use tagtrail_image::GrayImage;

use crate::observation::View;

/// Selection parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelectConfig {
    /// Most frames chosen (default 40).
    pub max_frames: usize,
    /// Candidates with fewer points are not considered (default 8).
    pub min_points: usize,
    /// Coverage grid `[cols, rows]` (default 8x6).
    pub grid: [usize; 2],
}

impl Default for SelectConfig {
    fn default() -> Self {
        SelectConfig {
            max_frames: 40,
            min_points: 8,
            grid: [8, 6],
        }
    }
}

/// Sharpness of the image around the points (see the module notes); 0 without points.
pub fn sharpness(img: &GrayImage, points: &[Point2<f64>]) -> f64 {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let mut sum = 0.0;
    let mut n = 0usize;
    for p in points {
        let (cx, cy) = (p.x.round() as i64, p.y.round() as i64);
        if cx < 5 || cy < 5 || cx >= w - 5 || cy >= h - 5 {
            continue;
        }
        let (mut lo, mut hi, mut g) = (255.0f64, 0.0f64, 0.0f64);
        for y in cy - 4..=cy + 4 {
            for x in cx - 4..=cx + 4 {
                let v = img.get(x as usize, y as usize) as f64;
                lo = lo.min(v);
                hi = hi.max(v);
                let gx = img.get(x as usize + 1, y as usize) as f64
                    - img.get(x as usize - 1, y as usize) as f64;
                let gy = img.get(x as usize, y as usize + 1) as f64
                    - img.get(x as usize, y as usize - 1) as f64;
                g = g.max(0.5 * (gx * gx + gy * gy).sqrt());
            }
        }
        if hi - lo > 10.0 {
            sum += g / (hi - lo);
            n += 1;
        }
    }
    if n == 0 { 0.0 } else { sum / n as f64 }
}

fn cells(view: &View, cfg: &SelectConfig) -> Vec<usize> {
    let mut c: Vec<usize> = view
        .points
        .iter()
        .filter_map(|p| {
            let fx = (p.image.x + 0.5) / view.width as f64;
            let fy = (p.image.y + 0.5) / view.height as f64;
            ((0.0..1.0).contains(&fx) && (0.0..1.0).contains(&fy)).then(|| {
                (fy * cfg.grid[1] as f64) as usize * cfg.grid[0]
                    + (fx * cfg.grid[0] as f64) as usize
            })
        })
        .collect();
    c.sort_unstable();
    c.dedup();
    c
}

/// The board normal in the camera frame under a rough camera (60° field of view, no
/// distortion): enough to tell orientations apart.
fn normal(view: &View) -> Option<Vector3<f64>> {
    let cam = CameraModel::from_fov(
        view.width,
        view.height,
        60f64.to_radians(),
        Distortion::None,
    );
    let obj: Vec<_> = view.points.iter().map(|c| c.object).collect();
    let img: Vec<_> = view.points.iter().map(|c| c.image).collect();
    let s = tagtrail_pose::solve_pnp(&cam, &obj, &img).ok()?;
    Some(s.t_camera_object.rotation * Vector3::z())
}

/// Indices of the chosen candidates, in the order chosen. `sharpness[i]` belongs to
/// `candidates[i]`.
pub fn select_views(candidates: &[View], sharpness: &[f64], config: &SelectConfig) -> Vec<usize> {
    let mut sharp: Vec<f64> = sharpness.to_vec();
    sharp.sort_by(f64::total_cmp);
    let median = sharp.get(sharp.len() / 2).copied().unwrap_or(0.0);
    let pool: Vec<(usize, Vec<usize>, Vector3<f64>)> = candidates
        .iter()
        .enumerate()
        .filter(|(i, v)| {
            v.points.len() >= config.min_points
                && sharpness.get(*i).copied().unwrap_or(0.0) >= 0.5 * median
        })
        .filter_map(|(i, v)| normal(v).map(|n| (i, cells(v, config), n)))
        .collect();
    let mut chosen: Vec<usize> = vec![];
    let mut covered = vec![false; config.grid[0] * config.grid[1]];
    let mut normals: Vec<Vector3<f64>> = vec![];
    let mut taken = vec![false; pool.len()];
    while chosen.len() < config.max_frames {
        let mut best: Option<(f64, usize)> = None;
        for (k, (i, c, n)) in pool.iter().enumerate() {
            if taken[k] {
                continue;
            }
            let new_cells = c.iter().filter(|&&x| !covered[x]).count() as f64;
            let angle = normals
                .iter()
                .map(|m| m.dot(n).clamp(-1.0, 1.0).acos().to_degrees())
                .fold(180.0f64, f64::min);
            let score = if chosen.is_empty() {
                candidates[*i].points.len() as f64
            } else {
                new_cells + angle / 10.0
            };
            if best.is_none_or(|b| score > b.0) {
                best = Some((score, k));
            }
        }
        let Some((score, k)) = best else { break };
        if !chosen.is_empty() && score < 0.5 {
            break;
        }
        taken[k] = true;
        chosen.push(pool[k].0);
        for &x in &pool[k].1 {
            covered[x] = true;
        }
        normals.push(pool[k].2);
    }
    chosen
}
