use thiserror::Error;

use tagtrail_geometry::GeometryError;
use tagtrail_markers::MarkersError;

/// Why a scene cannot be rendered or a sequence cannot be built.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RenderError {
    /// A scene parameter is outside its valid range; `name` is its path in the scene file
    /// (`planes[2].texture.side`).
    #[error("{name} must be {expected}, got {value}")]
    InvalidParameter {
        /// Field path in the scene or sequence file.
        name: String,
        /// The allowed range in words.
        expected: String,
        /// The value received.
        value: String,
    },
    /// Scene or sequence text is not valid TOML/JSON for the schema.
    #[error("{format}: {message}")]
    Parse {
        /// `TOML` or `JSON`.
        format: &'static str,
        /// The parser's message (line, column and field).
        message: String,
    },
    /// The camera model is unusable.
    #[error("camera: {0}")]
    Camera(#[from] GeometryError),
    /// A dictionary, marker id or layout is wrong.
    #[error(transparent)]
    Markers(#[from] MarkersError),
    /// A layout is named that is not built in.
    #[error("unknown built-in layout `{name}` (built-in layouts: {known})")]
    UnknownLayout {
        /// The name asked for.
        name: String,
        /// The names that exist.
        known: String,
    },
    /// An image texture names a source the caller did not provide.
    #[error("{plane}: image `{source_name}` was not provided to the renderer")]
    MissingImage {
        /// Field path of the texture.
        plane: String,
        /// The `source` the texture names.
        source_name: String,
    },
    /// The JPEG degradation failed inside the codec.
    #[error("JPEG round trip failed: {0}")]
    Jpeg(String),
    /// A sequence cannot be built from its description.
    #[error("sequence: {0}")]
    Sequence(String),
}

impl RenderError {
    pub(crate) fn invalid(
        name: impl Into<String>,
        expected: impl Into<String>,
        value: impl std::fmt::Display,
    ) -> Self {
        RenderError::InvalidParameter {
            name: name.into(),
            expected: expected.into(),
            value: value.to_string(),
        }
    }
}

/// Checks a value is finite and strictly positive.
pub(crate) fn positive(name: impl Into<String>, v: f64) -> Result<(), RenderError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(RenderError::invalid(name, "finite and > 0", v))
    }
}

/// Checks a value is finite and not negative.
pub(crate) fn non_negative(name: impl Into<String>, v: f64) -> Result<(), RenderError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(RenderError::invalid(name, "finite and >= 0", v))
    }
}

/// Checks a value lies in `[lo, hi]`.
pub(crate) fn within(name: impl Into<String>, v: f64, lo: f64, hi: f64) -> Result<(), RenderError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(RenderError::invalid(name, format!("in [{lo}, {hi}]"), v))
    }
}
