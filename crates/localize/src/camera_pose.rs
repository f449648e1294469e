//! Camera pose from every visible arena marker together, robust to misdetections:
//! each of the largest markers seeds hypotheses (both IPPE solutions of its square), a
//! hypothesis is scored by how many markers reproject within a loose bound (RANSAC over
//! markers, exhaustive since there are few), and the winner is refined with
//! Levenberg-Marquardt on the corners of all inliers, then once more after dropping the
//! markers that still disagree.

use tagtrail_geometry::nalgebra::{Matrix6, Point2, Point3};
use tagtrail_geometry::{CameraModel, Pose};
use tagtrail_pose::lm::refine_pose;
use tagtrail_pose::pnp::solve_planar_both;
use tagtrail_pose::{RefineConfig, reprojection_errors, rms};

use crate::ArenaMap;
use crate::config::ArenaPoseConfig;

/// One detected arena marker: id and corners TL, TR, BR, BL in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerSighting {
    /// Marker id.
    pub id: usize,
    /// Corners, pixels.
    pub corners: [Point2<f64>; 4],
}

/// The camera pose of one frame (or of a still period).
#[derive(Debug, Clone, PartialEq)]
pub struct ArenaPose {
    /// `T_camera_world`.
    pub t_camera_world: Pose,
    /// Ids of the markers the pose rests on.
    pub inliers: Vec<usize>,
    /// Ids of detected markers that disagreed and were left out.
    pub outliers: Vec<usize>,
    /// RMS reprojection error of the inlier corners, pixels.
    pub rms: f64,
    /// Covariance of `(δω, δt)` (left perturbation in the camera frame), from the residuals;
    /// `None` with too few corners.
    pub covariance: Option<Matrix6<f64>>,
}

/// Object and image points of the sightings that are arena markers.
pub fn correspondences(
    map: &ArenaMap,
    sightings: &[MarkerSighting],
) -> (Vec<Point3<f64>>, Vec<Point2<f64>>) {
    let mut object = Vec::with_capacity(sightings.len() * 4);
    let mut image = Vec::with_capacity(sightings.len() * 4);
    for s in sightings {
        if let Some(c) = map.corners(s.id) {
            object.extend_from_slice(c);
            image.extend_from_slice(&s.corners);
        }
    }
    (object, image)
}

/// Corner RMS of one marker under a pose, pixels (infinite if a corner does not project).
pub fn marker_rms(
    camera: &CameraModel,
    t_camera_world: &Pose,
    world: &[Point3<f64>; 4],
    s: &MarkerSighting,
) -> f64 {
    rms(&reprojection_errors(
        camera,
        t_camera_world,
        world,
        &s.corners,
    ))
}

fn quad_area(c: &[Point2<f64>; 4]) -> f64 {
    let mut a = 0.0;
    for k in 0..4 {
        let (p, q) = (c[k], c[(k + 1) % 4]);
        a += p.x * q.y - q.x * p.y;
    }
    a.abs() / 2.0
}

/// LM on the corners of the sightings in `ids`.
fn refine_on(
    camera: &CameraModel,
    map: &ArenaMap,
    sightings: &[MarkerSighting],
    ids: &[usize],
    start: &Pose,
) -> Option<(Pose, f64, Option<Matrix6<f64>>)> {
    let chosen: Vec<MarkerSighting> = sightings
        .iter()
        .filter(|s| ids.contains(&s.id))
        .copied()
        .collect();
    let (object, image) = correspondences(map, &chosen);
    refine_pooled(camera, &object, &image, start)
}

/// The robust camera pose of a frame, or `None` when no arena marker gives one.
pub fn estimate_arena_pose(
    camera: &CameraModel,
    map: &ArenaMap,
    sightings: &[MarkerSighting],
    config: &ArenaPoseConfig,
) -> Option<ArenaPose> {
    let known: Vec<(&MarkerSighting, &[Point3<f64>; 4])> = sightings
        .iter()
        .filter_map(|s| map.corners(s.id).map(|c| (s, c)))
        .collect();
    if known.is_empty() {
        return None;
    }
    // Seeds: the largest markers in the image give the best single-marker poses.
    let mut order: Vec<usize> = (0..known.len()).collect();
    order.sort_by(|&a, &b| {
        quad_area(&known[b].0.corners).total_cmp(&quad_area(&known[a].0.corners))
    });
    order.truncate(config.max_hypotheses);
    let mut best: Option<(usize, f64, Pose)> = None;
    for &k in &order {
        let (s, world) = known[k];
        let Ok(sols) = solve_planar_both(camera, world, &s.corners) else {
            continue;
        };
        for sol in sols {
            let pose = sol.t_camera_object;
            let mut count = 0;
            let mut cost = 0.0;
            for (o, w) in &known {
                let e = marker_rms(camera, &pose, w, o);
                if e < config.hypothesis_inlier_px {
                    count += 1;
                    cost += e;
                }
            }
            let better = match &best {
                None => true,
                Some((c, e, _)) => count > *c || (count == *c && cost < *e),
            };
            if better {
                best = Some((count, cost, pose));
            }
        }
    }
    let (_, _, seed) = best?;
    let inliers_of = |pose: &Pose, bound: f64| -> Vec<usize> {
        known
            .iter()
            .filter(|(o, w)| marker_rms(camera, pose, w, o) < bound)
            .map(|(o, _)| o.id)
            .collect()
    };
    let mut ids = inliers_of(&seed, config.hypothesis_inlier_px);
    let (mut pose, mut err, mut cov) = refine_on(camera, map, sightings, &ids, &seed)?;
    // Tighten: drop markers that still disagree after the joint refinement (a misdetection
    // pulls the pose a little towards itself, so the first bound must be loose).
    for _ in 0..2 {
        let tight = inliers_of(&pose, config.final_inlier_px);
        if tight.is_empty() || tight == ids {
            break;
        }
        ids = tight;
        (pose, err, cov) = refine_on(camera, map, sightings, &ids, &pose)?;
    }
    let outliers = known
        .iter()
        .map(|(o, _)| o.id)
        .filter(|id| !ids.contains(id))
        .collect();
    Some(ArenaPose {
        t_camera_world: pose,
        inliers: ids,
        outliers,
        rms: err,
        covariance: cov,
    })
}

/// LM from `start` on any set of corners (one frame's, or many frames' of a still camera):
/// the pose, the corner RMS and the covariance.
pub fn refine_pooled(
    camera: &CameraModel,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
    start: &Pose,
) -> Option<(Pose, f64, Option<Matrix6<f64>>)> {
    if object.len() < 4 {
        return None;
    }
    let r = refine_pose(camera, start, object, image, &RefineConfig::default()).ok()?;
    let errors = reprojection_errors(camera, &r.pose, object, image);
    let dof = 2 * object.len() as i64 - 6;
    let covariance = (dof > 0)
        .then(|| r.jtj.try_inverse().map(|inv| inv * (r.cost / dof as f64)))
        .flatten();
    Some((r.pose, rms(&errors), covariance))
}
