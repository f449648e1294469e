use thiserror::Error;

/// What went wrong in a calibration, naming the view where there is one.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CalibError {
    /// A configuration value is out of range.
    #[error("`{field}` must be {expected}, got {value}")]
    InvalidConfig {
        /// Field name.
        field: &'static str,
        /// Allowed range, in words.
        expected: &'static str,
        /// The value received.
        value: String,
    },
    /// Fewer usable views than the solve needs.
    #[error("calibration needs at least {needed} views with a board, got {got}{detail}")]
    TooFewViews {
        /// Minimum number of views.
        needed: usize,
        /// Usable views.
        got: usize,
        /// Why views were dropped, if any (starts with "; ").
        detail: String,
    },
    /// A view has a different image size from the first view.
    #[error(
        "view `{view}` is {width}x{height} but `{first}` is {first_width}x{first_height}: all images of one calibration must have the same size"
    )]
    MixedResolution {
        /// The view that differs.
        view: String,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// The first view.
        first: String,
        /// Width of the first view.
        first_width: u32,
        /// Height of the first view.
        first_height: u32,
    },
    /// A view has too few points or non-planar / non-finite object points.
    #[error("view `{view}`: {reason}")]
    BadView {
        /// The view.
        view: String,
        /// What is wrong.
        reason: String,
    },
    /// The views cannot determine the camera (e.g. all boards parallel).
    #[error("degenerate views: {reason}")]
    Degenerate {
        /// Why.
        reason: String,
    },
    /// The solver diverged or produced an invalid camera.
    #[error("calibration failed: {reason}")]
    Failed {
        /// Why.
        reason: String,
    },
}
