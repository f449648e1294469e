use thiserror::Error;

/// Why a detector cannot be built or run.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DetectError {
    /// A configuration field is out of range (checked once, when the detector is built).
    #[error("detector config: {field} must be {expected}, got {value}")]
    Config {
        /// Field path, e.g. `threshold.window`.
        field: &'static str,
        /// Allowed range.
        expected: &'static str,
        /// Value received.
        value: String,
    },
    /// No dictionary was given.
    #[error("detector needs at least one dictionary")]
    NoDictionary,
    /// A preset name is unknown.
    #[error("unknown preset `{0}` (known: standard, fast, accurate)")]
    UnknownPreset(String),
    /// A preset file does not parse.
    #[error("preset `{name}`: {message}")]
    Preset {
        /// Preset name.
        name: String,
        /// Parser message.
        message: String,
    },
}
