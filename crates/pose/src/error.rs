use thiserror::Error;

/// Why a pose could not be estimated.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PoseError {
    /// Object and image point lists differ in length.
    #[error("{object} object points but {image} image points")]
    LengthMismatch {
        /// Object points given.
        object: usize,
        /// Image points given.
        image: usize,
    },
    /// Not enough points for the method.
    #[error("{method} needs at least {needed} points, got {got}")]
    TooFewPoints {
        /// The method that was asked for.
        method: &'static str,
        /// Minimum number of points.
        needed: usize,
        /// Points given.
        got: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("point {index} is not finite")]
    NotFinite {
        /// Index of the point.
        index: usize,
    },
    /// A pixel lies where the lens model cannot be inverted.
    #[error("pixel {index} ({x:.2}, {y:.2}) cannot be undistorted with this camera")]
    Undistort {
        /// Index of the point.
        index: usize,
        /// Pixel x.
        x: f64,
        /// Pixel y.
        y: f64,
    },
    /// The points do not determine a pose (collinear, coincident, or a degenerate homography).
    #[error("degenerate configuration: {reason}")]
    Degenerate {
        /// What is degenerate.
        reason: &'static str,
    },
    /// The marker side is not a positive finite length.
    #[error("marker side must be finite and > 0, got {side}")]
    InvalidSide {
        /// Side given, metres.
        side: f64,
    },
}
