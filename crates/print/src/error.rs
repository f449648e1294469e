use tagtrail_markers::MarkersError;
use thiserror::Error;

/// Why an artwork cannot be built or rendered.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PrintError {
    /// The dictionary, an id or the layout is wrong.
    #[error(transparent)]
    Markers(#[from] MarkersError),
    /// A parameter is outside its valid range.
    #[error("{name} must be {expected}, got {value}")]
    InvalidParameter {
        /// Parameter name, as the user wrote it where possible (`--size-mm`).
        name: &'static str,
        /// The allowed range in words.
        expected: String,
        /// The value received.
        value: String,
    },
    /// The layout names one dictionary and the artwork was given another.
    #[error(
        "the layout uses dictionary `{layout}` but `{given}` was given (set the layout's `dictionary` to `{given}` to print with it)"
    )]
    DictionaryMismatch {
        /// The layout's `dictionary`.
        layout: String,
        /// The dictionary passed in.
        given: String,
    },
    /// The content does not fit on the paper.
    #[error(
        "{what} of {content_mm:.1} x {content_mm_h:.1} mm does not fit on {paper} ({room_mm:.1} x {room_mm_h:.1} mm inside the margins)"
    )]
    DoesNotFit {
        /// What was to be placed.
        what: String,
        /// Content width, mm.
        content_mm: f64,
        /// Content height, mm.
        content_mm_h: f64,
        /// Paper name.
        paper: String,
        /// Room across, mm.
        room_mm: f64,
        /// Room down, mm.
        room_mm_h: f64,
    },
    /// A raster would be unreasonably large.
    #[error("a {width}x{height} px image is larger than the {limit} Mpx limit: lower the DPI")]
    TooManyPixels {
        /// Width, px.
        width: usize,
        /// Height, px.
        height: usize,
        /// The limit, megapixels.
        limit: usize,
    },
    /// Several pages were made but the output format holds one.
    #[error(
        "{pages} pages were made but {format} holds one page: write a PDF, or print fewer markers per run (`--count`)"
    )]
    OnePageFormat {
        /// Number of pages.
        pages: usize,
        /// The format (`SVG`, `PNG`).
        format: &'static str,
    },
}

impl PrintError {
    pub(crate) fn invalid(
        name: &'static str,
        expected: impl Into<String>,
        value: impl ToString,
    ) -> Self {
        PrintError::InvalidParameter {
            name,
            expected: expected.into(),
            value: value.to_string(),
        }
    }
}
