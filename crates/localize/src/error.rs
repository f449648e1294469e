//! Errors of the localizer.

use thiserror::Error;

/// What can go wrong when localizing.
#[derive(Debug, Error)]
pub enum LocalizeError {
    /// The layout cannot serve as an arena.
    #[error("layout `{layout}`: {message}")]
    Layout {
        /// Layout name.
        layout: String,
        /// The problem.
        message: String,
    },
    /// A configuration value is out of range.
    #[error("localize config `{field}` must be {expected}, got {value}")]
    InvalidConfig {
        /// Field name.
        field: &'static str,
        /// Allowed range.
        expected: &'static str,
        /// The value given.
        value: String,
    },
    /// Frames do not have the camera's resolution.
    #[error(
        "frame {frame} is {width}x{height} but the camera was calibrated at {camera_width}x{camera_height}: use a camera file for this resolution"
    )]
    Resolution {
        /// Frame index.
        frame: u64,
        /// Frame width.
        width: usize,
        /// Frame height.
        height: usize,
        /// Camera width.
        camera_width: u32,
        /// Camera height.
        camera_height: u32,
    },
    /// No frame showed enough arena markers for a camera pose.
    #[error(
        "the arena was never seen: none of the {frames} frames showed an arena marker of `{layout}` ({dictionary}) that gave a camera pose"
    )]
    ArenaNeverSeen {
        /// Frames read.
        frames: u64,
        /// Layout name.
        layout: String,
        /// Arena dictionary.
        dictionary: String,
    },
    /// The source yielded no frame at all.
    #[error("the source has no frame{detail}")]
    NoFrames {
        /// Why, when a decode error came first.
        detail: String,
    },
    /// The observer (drawing, output) failed.
    #[error("frame {frame}: {message}")]
    Observer {
        /// Frame index.
        frame: u64,
        /// The observer's message.
        message: String,
    },
    /// Self-calibration failed.
    #[error("calibrating from the arena markers: {0}")]
    Calibration(#[from] tagtrail_calib::CalibError),
    /// Detector setup failed.
    #[error(transparent)]
    Detect(#[from] tagtrail_detect::DetectError),
    /// A dictionary could not be found.
    #[error(transparent)]
    Markers(#[from] tagtrail_markers::MarkersError),
}
