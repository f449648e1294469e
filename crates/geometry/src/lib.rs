//! Geometry shared by every tagtrail stage: the camera model (pinhole plus lens distortion,
//! OpenCV conventions), poses named by their frames, plane homographies and a deterministic
//! random source for simulations.
//!
//! Conventions (see `docs/conventions.md`): pixel centres sit at integer coordinates; the camera
//! frame is x right, y down, z forward; `T_a_b` maps points from frame `b` into frame `a`.
#![deny(missing_docs)]

/// Pinhole camera with Brown-Conrady (+ rational) or Kannala-Brandt lens distortion.
pub mod camera;
/// Errors raised when a geometric object is built from impossible parameters.
pub mod error;
/// Plane-to-image homographies: estimation from point pairs and application.
pub mod homography;
/// Analytic derivatives of the projection (point, intrinsics, distortion) for solvers.
pub mod jacobian;
/// Rigid poses (`Isometry3<f64>`) and rotation-vector helpers.
pub mod pose;
/// A small, value-stable pseudo random generator so every simulation is reproducible.
pub mod rng;
/// Point-to-segment distance and closest point.
pub mod segment;

pub use camera::{CameraModel, Distortion};
pub use error::GeometryError;
pub use homography::Homography;
pub use pose::Pose;
pub use rng::Rng;

pub use nalgebra;
