//! The one error type of the crate.

use thiserror::Error;

/// Why a track, a trace, a configuration or an image cannot be evaluated.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EvaluateError {
    /// A configuration value is outside its range.
    #[error("{name} must be {expected}, got {value}")]
    InvalidConfig {
        /// Field name.
        name: &'static str,
        /// The allowed range in words.
        expected: String,
        /// The value received.
        value: String,
    },
    /// The track graph cannot be built or does not connect start and finish.
    #[error("broken track graph: {reason}")]
    BrokenGraph {
        /// What is wrong, naming the nodes and branches.
        reason: String,
    },
    /// The trace has too few usable samples.
    #[error("the trace has {count} usable sample(s); at least {min} are needed")]
    TooFewSamples {
        /// Usable samples.
        count: usize,
        /// Minimum needed.
        min: usize,
    },
    /// A sample holds NaN or an infinity.
    #[error("sample {index} (frame {frame}) is not finite: {what}")]
    NotFinite {
        /// Index of the sample.
        index: usize,
        /// Its frame number.
        frame: i64,
        /// Which value.
        what: &'static str,
    },
    /// Frames or times are not strictly increasing.
    #[error(
        "samples {index} and {next} are out of order (frame {frame} at {time_s} s, then frame {next_frame} at {next_time_s} s)"
    )]
    NotIncreasing {
        /// Index of the first sample.
        index: usize,
        /// Index of the next one.
        next: usize,
        /// Frame of the first.
        frame: i64,
        /// Frame of the next.
        next_frame: i64,
        /// Time of the first, seconds.
        time_s: f64,
        /// Time of the next, seconds.
        next_time_s: f64,
    },
    /// The trace's extent does not fit the track's: wrong units.
    #[error(
        "the trace spans {trace_extent_m:.4} m but the track {track_extent_m:.3} m (ratio {ratio:.3}): {hint}"
    )]
    UnitsMismatch {
        /// Larger side of the trace's bounding box, metres as read.
        trace_extent_m: f64,
        /// Larger side of the track's bounding box, metres.
        track_extent_m: f64,
        /// trace / track.
        ratio: f64,
        /// The likely cause.
        hint: String,
    },
    /// The trace does not lie on the track at all.
    #[error(
        "the trace lies far from the track (median distance {median_m:.3} m, tolerance {tolerance_m:.3} m): wrong ideal file or frame?"
    )]
    FarFromTrack {
        /// Median distance of the samples to the track, metres.
        median_m: f64,
        /// On-track tolerance, metres.
        tolerance_m: f64,
    },
    /// The image holds no usable line.
    #[error("ideal from image: {reason}")]
    Extraction {
        /// What failed.
        reason: String,
    },
}

impl EvaluateError {
    pub(crate) fn config(name: &'static str, expected: impl Into<String>, value: f64) -> Self {
        EvaluateError::InvalidConfig {
            name,
            expected: expected.into(),
            value: value.to_string(),
        }
    }

    pub(crate) fn broken(reason: impl Into<String>) -> Self {
        EvaluateError::BrokenGraph {
            reason: reason.into(),
        }
    }
}
