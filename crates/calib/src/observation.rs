//! What a calibration is made of: views, each a list of object points (target frame, metres)
//! and where they were seen (pixels).

use nalgebra::{Point2, Point3};
use serde::{Deserialize, Serialize};

/// One object point seen in one image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Correspondence {
    /// Identifier of the point on its target (chessboard corner index, ChArUco corner id,
    /// or `marker id · 4 + corner`), so views can be compared point by point.
    pub id: usize,
    /// Position on the target, metres; calibration targets are planar with `z = 0`.
    pub object: Point3<f64>,
    /// Where it was seen, pixels (integer = pixel centre).
    pub image: Point2<f64>,
}

/// One image's correspondences.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct View {
    /// Name used in messages and reports (usually the file name or `video.mp4#frame`).
    pub name: String,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// The points.
    pub points: Vec<Correspondence>,
}

/// A marker seen in an image: its id and its corners TL, TR, BR, BL (pixels), whatever
/// detector found it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MarkerObservation {
    /// Marker id in the layout's dictionary.
    pub id: usize,
    /// Corners TL, TR, BR, BL of the marker's own frame.
    pub corners: [Point2<f64>; 4],
}
