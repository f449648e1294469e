use thiserror::Error;

/// What is wrong with the parameters of a geometric object.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GeometryError {
    /// A camera parameter is outside its valid range.
    #[error("camera parameter `{name}` must be {expected}, got {value}")]
    InvalidCamera {
        /// Field name, as in the camera file (`fx`, `width`, ...).
        name: &'static str,
        /// The allowed range in words.
        expected: &'static str,
        /// The value received.
        value: f64,
    },
    /// Too few or degenerate point correspondences for an estimate.
    #[error("degenerate input: {0}")]
    Degenerate(&'static str),
}
