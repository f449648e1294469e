//! Ground truth of a render: the camera, every plane's pose, and every marker's corners (and
//! ChArUco chessboard corners) projected exactly, in double precision, through the same camera
//! model the image was rendered with.
//!
//! A point is *projected* when it is in front of the camera and inside the region where the
//! lens model is invertible (undistorting its pixel gives back its ray to 1e-9): that is the
//! region the renderer can draw. It is *occluded* when the nearest plane along its ray is not
//! its own (a nearer plane, or a later plane at the same depth, covers it).

use nalgebra::{Point2, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tagtrail_geometry::{CameraModel, Pose};
use tagtrail_markers::PlacedMarker;

use crate::pose_format;
use crate::raster::Surfaces;
use crate::texture::PlaneMarkers;

/// Everything known exactly about one rendered image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Frame index (0 for a single render).
    pub frame: u64,
    /// Time of the frame, seconds from the start of the sequence.
    pub timestamp: f64,
    /// The camera model used.
    pub camera: CameraModel,
    /// Camera pose in the world.
    #[serde(with = "pose_format")]
    pub t_world_camera: Pose,
    /// Every plane, in scene order.
    pub planes: Vec<PlaneTruth>,
    /// Every marker of every plane (single markers and the markers of layouts), in plane
    /// order then id order.
    pub markers: Vec<MarkerTruth>,
    /// The inner chessboard corners of every ChArUco board, with OpenCV's ids.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub charuco_corners: Vec<CornerTruth>,
    /// The robot of a tripod sequence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotTruth>,
}

/// A plane's pose and orientation to the camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlaneTruth {
    /// Index in the scene's planes.
    pub index: usize,
    /// The plane's name in the scene.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// Texture kind (`marker`, `layout`, `image`, `solid`, `clutter`).
    pub kind: String,
    /// Plane pose in the world.
    #[serde(with = "pose_format")]
    pub t_world_plane: Pose,
    /// Plane pose in the camera frame.
    #[serde(with = "pose_format")]
    pub t_camera_plane: Pose,
    /// True when the printed face points towards the camera.
    pub facing: bool,
}

/// One marker, exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarkerTruth {
    /// Index of the plane that carries it.
    pub plane: usize,
    /// OpenCV dictionary name.
    pub dictionary: String,
    /// Marker id.
    pub id: usize,
    /// Side including the border, metres.
    pub side: f64,
    /// Marker pose in the world (marker frame: centre, x right, y to the top edge).
    #[serde(with = "pose_format")]
    pub t_world_marker: Pose,
    /// Marker pose in the camera frame.
    #[serde(with = "pose_format")]
    pub t_camera_marker: Pose,
    /// Corners TL, TR, BR, BL in the world, metres.
    pub corners_world: [[f64; 3]; 4],
    /// Corners TL, TR, BR, BL in pixels (distortion included), where projected.
    pub corners: [Option<[f64; 2]>; 4],
    /// Per corner: projected and inside the image `[-0.5, w−0.5] × [-0.5, h−0.5]`.
    pub in_image: [bool; 4],
    /// Per corner: hidden by another plane.
    pub occluded: [bool; 4],
    /// The printed face points towards the camera.
    pub facing: bool,
    /// Fraction of a 9×9 grid of points spread over the marker that another plane hides
    /// or that fall outside the image.
    pub hidden_fraction: f64,
    /// All four corners projected, in the image and not occluded, and the marker facing
    /// the camera: what a perfect detector would find.
    pub visible: bool,
}

/// A ChArUco chessboard corner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CornerTruth {
    /// Index of the plane that carries the board.
    pub plane: usize,
    /// OpenCV's corner id (row by row from the top-left inner corner).
    pub id: usize,
    /// The corner in the world, metres.
    pub world: [f64; 3],
    /// The corner in pixels, where projected.
    pub pixel: Option<[f64; 2]>,
    /// Projected, inside the image, not occluded, and the board faces the camera.
    pub visible: bool,
}

/// The robot carrying the marker of a tripod sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotTruth {
    /// Index of the robot marker's plane.
    pub plane: usize,
    /// Robot pose in the world (x forward, y left, z up; origin on the floor).
    #[serde(with = "pose_format")]
    pub t_world_robot: Pose,
    /// Distance travelled along the route, metres.
    pub distance: f64,
}

/// Per-plane inputs of the truth.
pub(crate) struct PlaneInfo<'a> {
    pub name: &'a str,
    pub kind: &'static str,
    pub t_world_plane: Pose,
    pub markers: Option<&'a PlaneMarkers>,
}

/// Relative agreement required between a point's ray and the ray undistorted from its pixel.
const ROUND_TRIP_TOLERANCE: f64 = 1e-9;
/// Relative depth difference below which two surfaces are level (as the rasteriser's decal
/// rule).
const DEPTH_TOLERANCE: f64 = 1e-9;
/// Points per side of the grid used for `hidden_fraction`.
const HIDDEN_GRID: usize = 9;

/// The exact pixel of a camera-frame point, where the lens model can show it.
pub fn project_exact(camera: &CameraModel, p_camera: &Point3<f64>) -> Option<Point2<f64>> {
    let q = camera.project(p_camera)?;
    if !(q.x.is_finite() && q.y.is_finite()) {
        return None;
    }
    let xn = camera.undistort_from(
        &camera.pixel_to_normalized(&q),
        &Point2::new(p_camera.x / p_camera.z, p_camera.y / p_camera.z),
    )?;
    let want = Point2::new(p_camera.x / p_camera.z, p_camera.y / p_camera.z);
    ((xn - want).norm() <= ROUND_TRIP_TOLERANCE * (1.0 + want.coords.norm())).then_some(q)
}

/// Builds the truth of one frame.
pub(crate) fn compute(
    frame: u64,
    timestamp: f64,
    t_world_camera: &Pose,
    planes: &[PlaneInfo],
    surfaces: &Surfaces,
) -> Truth {
    let camera = *surfaces.camera;
    let t_camera_world = t_world_camera.inverse();
    let mut out = Truth {
        frame,
        timestamp,
        camera,
        t_world_camera: *t_world_camera,
        planes: Vec::with_capacity(planes.len()),
        markers: Vec::new(),
        charuco_corners: Vec::new(),
        robot: None,
    };
    // Visible from the camera: projected, in the image, and the plane's own ray hit.
    let sees = |plane: usize, p_camera: &Point3<f64>| -> (Option<Point2<f64>>, bool, bool) {
        let q = project_exact(&camera, p_camera);
        let in_image = q.is_some_and(|q| camera.contains(&q));
        let occluded = q.is_some() && {
            let v = Vector3::new(p_camera.x / p_camera.z, p_camera.y / p_camera.z, 1.0);
            // Not "the nearest hit is another plane": a corner on the very edge of its own
            // plane may round off it. Another plane must be nearer, or a later one level.
            let z = p_camera.z;
            surfaces.trace(&v).is_some_and(|(j, h)| {
                j != plane
                    && (h.depth < z * (1.0 - DEPTH_TOLERANCE)
                        || (j > plane && h.depth <= z * (1.0 + DEPTH_TOLERANCE)))
            })
        };
        (q, in_image, occluded)
    };
    for (index, info) in planes.iter().enumerate() {
        let t_camera_plane = t_camera_world * info.t_world_plane;
        let normal = t_camera_plane.transform_vector(&Vector3::z());
        let facing = normal.dot(&t_camera_plane.translation.vector) < 0.0;
        out.planes.push(PlaneTruth {
            index,
            name: info.name.to_string(),
            kind: info.kind.to_string(),
            t_world_plane: info.t_world_plane,
            t_camera_plane,
            facing,
        });
        let Some(pm) = info.markers else { continue };
        for &(id, side, centre, angle) in &pm.markers {
            let placed = PlacedMarker::new(id, side, centre, angle);
            let t_plane_marker = Pose::from_parts(
                Translation3::new(centre.x, centre.y, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle),
            );
            let t_camera_marker = t_camera_plane * t_plane_marker;
            let facing = {
                let n = t_camera_marker.transform_vector(&Vector3::z());
                n.dot(&t_camera_marker.translation.vector) < 0.0
            };
            let mut m = MarkerTruth {
                plane: index,
                dictionary: pm.dictionary.clone(),
                id,
                side,
                t_world_marker: info.t_world_plane * t_plane_marker,
                t_camera_marker,
                corners_world: [[0.0; 3]; 4],
                corners: [None; 4],
                in_image: [false; 4],
                occluded: [false; 4],
                facing,
                hidden_fraction: 0.0,
                visible: false,
            };
            for (k, c) in placed.corners.iter().enumerate() {
                let w = info.t_world_plane * c;
                m.corners_world[k] = [w.x, w.y, w.z];
                let (q, inside, occluded) = sees(index, &(t_camera_plane * c));
                m.corners[k] = q.map(|q| [q.x, q.y]);
                m.in_image[k] = inside;
                m.occluded[k] = occluded;
            }
            let mut hidden = 0;
            for i in 0..HIDDEN_GRID {
                for j in 0..HIDDEN_GRID {
                    let f = |k: usize| (k as f64 / (HIDDEN_GRID - 1) as f64 - 0.5) * side;
                    let p = t_camera_marker * Point3::new(f(i), f(j), 0.0);
                    let (_, inside, occluded) = sees(index, &p);
                    hidden += (!inside || occluded) as usize;
                }
            }
            m.hidden_fraction = hidden as f64 / (HIDDEN_GRID * HIDDEN_GRID) as f64;
            m.visible = facing && (0..4).all(|k| m.in_image[k] && !m.occluded[k]);
            out.markers.push(m);
        }
        if let Some(charuco) = pm.layout.as_ref().and_then(|l| l.charuco.as_ref()) {
            for (id, c) in charuco.chessboard_corners().iter().enumerate() {
                let w = info.t_world_plane * c;
                let (q, inside, occluded) = sees(index, &(t_camera_plane * c));
                out.charuco_corners.push(CornerTruth {
                    plane: index,
                    id,
                    world: [w.x, w.y, w.z],
                    pixel: q.map(|q| [q.x, q.y]),
                    visible: facing && inside && !occluded,
                });
            }
        }
    }
    out
}
