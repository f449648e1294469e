//! A single square marker: IPPE gives two poses, both are refined, the one with the smaller
//! reprojection error is chosen and the ratio of the two errors is reported. A ratio near 1
//! means the image cannot tell them apart (a small or distant, nearly fronto-parallel
//! marker): the caller should then prefer other evidence, such as the previous frame.

use tagtrail_geometry::CameraModel;
use tagtrail_geometry::nalgebra::{Point2, Point3};

use crate::PoseError;
use crate::pnp::{PnpSolution, solve_planar_both};

/// The pose of one marker.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerPose {
    /// The solution with the smaller reprojection error.
    pub best: PnpSolution,
    /// The other IPPE solution, refined.
    pub alternative: PnpSolution,
    /// `alternative.rms / best.rms` (≥ 1; infinite when `best` is exact): how much better the
    /// chosen solution explains the corners.
    pub ambiguity: f64,
    /// Angle between the two rotations, radians (near 0: both starts converged to one pose).
    pub separation: f64,
}

/// The marker's corners TL, TR, BR, BL in its own frame (x right, y to its top edge, z out of
/// the printed face, origin at the centre), for a marker of side `side` (border included).
pub fn marker_object_points(side: f64) -> [Point3<f64>; 4] {
    let h = side / 2.0;
    [
        Point3::new(-h, h, 0.0),
        Point3::new(h, h, 0.0),
        Point3::new(h, -h, 0.0),
        Point3::new(-h, -h, 0.0),
    ]
}

/// `T_camera_marker` from the four detected corners (TL, TR, BR, BL, pixels).
pub fn solve_square(
    camera: &CameraModel,
    side: f64,
    corners: &[Point2<f64>; 4],
) -> Result<MarkerPose, PoseError> {
    if !(side.is_finite() && side > 0.0) {
        return Err(PoseError::InvalidSide { side });
    }
    let object = marker_object_points(side);
    let [best, alternative] = solve_planar_both(camera, &object, corners)?;
    let ambiguity = if best.rms > 0.0 {
        alternative.rms / best.rms
    } else if alternative.rms > 0.0 {
        f64::INFINITY
    } else {
        1.0
    };
    let separation = best
        .t_camera_object
        .rotation
        .angle_to(&alternative.t_camera_object.rotation);
    Ok(MarkerPose {
        best,
        alternative,
        ambiguity,
        separation,
    })
}
