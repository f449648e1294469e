//! The built-in competition behind `tagtrail demo`: what is filmed (a phone-like camera, a
//! hand-held calibration sweep, a tripod and four robots driven by design), rendered with exact
//! truth, and the comparison of every stage's output with that truth.
//!
//! ```text
//! scenario.rs: camera, sweep, runs (driven paths) ─ film.rs: render → H.264 MP4 + truth
//!   ─ (tagtrail calibrate / localize / evaluate, run by the CLI) ─ check.rs: errors vs truth
//! ```
#![deny(missing_docs)]

pub mod check;
pub mod error;
pub mod film;
pub mod scenario;

pub use check::{CameraError, TraceError, camera_error, trace_error};
pub use error::DemoError;
pub use film::{RobotPose, film};
pub use scenario::{RunKind, Scenario};
