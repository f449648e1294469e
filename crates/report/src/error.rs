//! The one error type of the crate.

use thiserror::Error;

/// Why a plot or page could not be made.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ReportError {
    /// The SVG could not be parsed for rasterising (a bug in this crate if it happens).
    #[error("cannot rasterise the {what} plot: {reason}")]
    Rasterise {
        /// Which plot.
        what: String,
        /// The parser's or encoder's message.
        reason: String,
    },
    /// A requested size is unusable.
    #[error("{name} must be {expected}, got {value}")]
    InvalidSize {
        /// Parameter.
        name: &'static str,
        /// The allowed range.
        expected: &'static str,
        /// The value.
        value: String,
    },
}
