//! The crate's error type: bad parameters, and errors of the stages it drives.

use thiserror::Error;

/// Errors of docking setup and simulation (a docking that does not succeed is not an error:
/// it is a [`Failure`](crate::Failure) in the result).
#[derive(Debug, Error)]
pub enum DockError {
    /// A parameter out of range.
    #[error("invalid {name}: expected {expected}, got {value}")]
    InvalidParameter {
        /// The parameter.
        name: String,
        /// What is allowed.
        expected: String,
        /// What was given.
        value: String,
    },
    /// Unknown method name.
    #[error("unknown docking method {0:?} (known: control, straight, manhattan, curvature, best)")]
    UnknownMethod(String),
    /// Camera model.
    #[error(transparent)]
    Geometry(#[from] tagtrail_geometry::GeometryError),
    /// Detector setup.
    #[error(transparent)]
    Detect(#[from] tagtrail_detect::DetectError),
    /// Renderer.
    #[error(transparent)]
    Render(#[from] tagtrail_render::RenderError),
    /// Dictionary.
    #[error(transparent)]
    Markers(#[from] tagtrail_markers::MarkersError),
}

impl DockError {
    pub(crate) fn invalid(
        name: impl Into<String>,
        expected: impl Into<String>,
        value: impl std::fmt::Display,
    ) -> Self {
        DockError::InvalidParameter {
            name: name.into(),
            expected: expected.into(),
            value: value.to_string(),
        }
    }
}
