//! Camera calibration from chessboards, ChArUco boards, marker grids and whole arenas.
//!
//! ```text
//! images ─ chessboard/ (corners) ─┐
//! markers ─ charuco.rs, board.rs ─┴─ View (object ↔ image points)
//!        ─ zhang.rs (start) ─ calibrate.rs: solve.rs (LM; residuals.rs) ⟲ robust.rs
//!        ─ covariance.rs (σ) ─ coverage.rs ─ Calibration (keeps every view and residual)
//! ```
//! No file I/O: images come in as buffers and markers as plain observations; the result is a
//! value that keeps every observation and residual so it can be audited or re-solved.
#![deny(missing_docs)]

/// How the lens bends straight lines near a pixel (for corner fits with a camera estimate).
pub mod bend;
/// Correspondences of any marker layout (GridBoard, arena).
pub mod board;
/// The pipeline: checks, start, solve, outlier rounds, measures.
pub mod calibrate;
/// ChArUco corners interpolated from detected markers.
pub mod charuco;
/// Chessboard inner-corner detection.
pub mod chessboard;
/// Parameter standard deviations from the covariance.
pub mod covariance;
/// Image coverage of the corners.
pub mod coverage;
/// Errors of this crate.
pub mod error;
/// Lens model, OpenCV-like flags and the parameter vector.
pub mod model;
/// Views, correspondences and marker observations.
pub mod observation;
/// Reprojection residuals of a hypothesis.
pub mod residuals;
/// The documented outlier rule.
pub mod robust;
/// Frame selection from video: sharp, diverse, covering.
pub mod select;
/// Levenberg-Marquardt with the poses eliminated.
pub mod solve;
/// Sub-pixel corner refinement (OpenCV's `cornerSubPix` method).
pub mod subpix;
/// Sub-pixel X-corners by a blurred X-junction model fit.
pub mod xjunction;
/// Zhang's closed-form start.
pub mod zhang;

pub use board::layout_correspondences;
pub use calibrate::{CalibConfig, Calibration, ViewResult, calibrate};
pub use charuco::{CharucoConfig, interpolate_corners};
pub use chessboard::{Chessboard, ChessboardConfig, chessboard_object_points, find_chessboard};
pub use error::CalibError;
pub use model::{LensModel, ModelFlags};
pub use observation::{Correspondence, MarkerObservation, View};
pub use select::{SelectConfig, select_views, sharpness};
pub use subpix::{SubpixConfig, SubpixMethod, refine_corners_through};
