//! Marker-guided docking: a camera on a differential-drive robot reads an ArUco marker on the
//! dock and corrects the last half metre that navigation leaves (the seed
//! `aruco-navigation-accuracy.md`, issue 7).
//!
//! ```text
//! image ─ perception.rs (ROI, detect, IPPE) ─ FrameResult ─┐
//! odometry ────────────────────────────────────────────────┴ method::step ─ (v, ω), Phase
//! ```
//! The controllers are pure functions of (state, input) ([`method::step`]); [`Docker`] holds
//! the state for a robot loop. The simulator ([`sim`]) closes the loop through the renderer:
//! kinematics with slip, latency and dropped frames, every frame rendered, detected and
//! solved. Frames and conventions: [`frames`]; the guide is `docs/dock.md`.
#![deny(missing_docs)]

/// Velocity commands, phases, failures, per-step input and output.
pub mod command;
/// Controller parameters.
pub mod config;
/// The crate's error type.
pub mod error;
/// Frames, SE(2), the camera mount and the dock.
pub mod frames;
/// The docking methods.
pub mod method;
/// Images to marker sightings.
pub mod perception;
/// The closed-loop simulator.
pub mod sim;

pub use command::{Command, Failure, Input, Output, Phase};
pub use config::DockConfig;
pub use error::DockError;
pub use frames::{DockSpec, Mount, Se2};
pub use method::{Docker, Method, State};
pub use perception::{FrameResult, MarkerSighting, Perception, PerceptionConfig, Roi};
