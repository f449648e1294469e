//! ArUco marker detection: threshold → segment → quad → decode → sub-pixel refine.
//!
//! ```text
//! image ─ threshold.rs ─ segment.rs ─ quad.rs ─ decode.rs ─ refine.rs ─ Detection
//! ```
//! Each stage is a function of plain data; `detector.rs` calls them in order. Corners come out
//! in OpenCV's convention (integer = pixel centre), ordered TL, TR, BR, BL in the marker's frame.
#![deny(missing_docs)]

/// Pixels around sub-pixel positions, four at a time.
mod bilinear;
/// Detector parameters, one struct per stage, and the named presets.
pub mod config;
/// Sampling of the cell grid and identification against dictionaries.
pub mod decode;
/// The pipeline.
pub mod detector;
/// The straight-edge model and its fit.
mod edge_model;
/// Errors.
pub mod error;
/// The Levenberg-Marquardt loop of the fits.
mod lm;
/// Joint fit of a small marker's outline.
mod outline;
/// Annotated pictures of detections.
pub mod overlay;
/// A side's mean profile across its edge.
mod profile;
/// Polygon approximation of contours and quad filters.
pub mod quad;
/// Sub-pixel corners from straight-edge fits.
pub mod refine;
/// Connected components of dark pixels and their outer contours.
pub mod segment;
/// Adaptive thresholding.
pub mod threshold;
pub mod tracker;
pub mod verify;

pub use config::DetectConfig;
pub use detector::{Detection, DetectionReport, Detector, Rejected, Wanted};
pub use error::DetectError;
pub use tracker::{TrackedFrame, Tracker, TrackerConfig};
