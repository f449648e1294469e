use thiserror::Error;

/// Errors about dictionaries, markers and layouts.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MarkersError {
    /// The dictionary name is none of OpenCV's.
    #[error(
        "unknown dictionary `{0}` (run `tagtrail markers dicts` for the list, e.g. DICT_6X6_250)"
    )]
    UnknownDictionary(String),
    /// The id is outside the dictionary.
    #[error("marker id {id} is not in {dictionary} (ids 0..{count})")]
    IdOutOfRange {
        /// Dictionary name.
        dictionary: String,
        /// Requested id.
        id: usize,
        /// Number of markers in the dictionary.
        count: usize,
    },
    /// A layout file is malformed or inconsistent.
    #[error("layout: {0}")]
    Layout(String),
    /// A parameter is outside its valid range.
    #[error("{name} must be {expected}, got {value}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The allowed range in words.
        expected: String,
        /// The value received.
        value: String,
    },
}

impl MarkersError {
    pub(crate) fn invalid(
        name: &'static str,
        expected: impl Into<String>,
        value: impl ToString,
    ) -> Self {
        MarkersError::InvalidParameter {
            name,
            expected: expected.into(),
            value: value.to_string(),
        }
    }
}
