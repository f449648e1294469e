//! Pose of a marker or of any known point set seen by a calibrated camera, with lens
//! distortion.
//!
//! ```text
//! pixels ─ undistort ─┬─ ippe.rs (planar: both solutions) ─┬─ lm.rs (refine on pixels) ─ pnp.rs / square.rs
//!                     └─ epnp.rs (3D sets)                 ┘
//! ```
//! Every solution carries the reprojection error of each point (`reprojection.rs`), so a
//! caller can see which corner disagrees. Poses are `T_camera_object` (`p_camera = T · p_object`).
#![deny(missing_docs)]

/// Direct linear transform start for non-planar point sets (6 or more points).
pub mod dlt;
/// EPnP start for non-planar point sets (4 or more points).
pub mod epnp;
/// Errors of this crate.
pub mod error;
/// Infinitesimal plane-based pose estimation (Collins & Bartoli 2014): the two poses of a plane.
pub mod ippe;
/// Levenberg-Marquardt refinement of a pose on pixel reprojection error.
pub mod lm;
/// Pose of any planar or 3D point set.
pub mod pnp;
/// Reprojection residuals of a pose.
pub mod reprojection;
/// Pose of a single square marker, both IPPE solutions and their ambiguity.
pub mod square;

pub use error::PoseError;
pub use lm::{RefineConfig, Refined};
pub use pnp::{PnpSolution, solve_pnp};
pub use reprojection::{reprojection_errors, rms};
pub use square::{MarkerPose, marker_object_points, solve_square};
