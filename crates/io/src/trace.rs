//! Run traces and ideal paths: the e-Yantra files (trace CSV `frame, heading_deg, x_cm,
//! y_cm, time_s`; ideal file `x_cm y_cm prev_node next_node branch`, and its unsampled pixel
//! form), CSV and JSON polylines and graphs, and SVG paths. Readers convert to metres and
//! radians; every error names the file and the line.

/// Ideal paths: e-Yantra ideal and pixel files, CSV, JSON, SVG, layouts.
pub mod ideal;
/// Trace files: read (with or without a header row) and write.
pub mod run;
/// SVG path data, shapes and transforms flattened to polylines.
pub mod svg;

pub use ideal::{IdealFile, IdealFormat, IdealOptions, PixelFrame, read_ideal};
pub use run::{LengthUnit, TraceFile, TraceRow, read_trace, write_trace};
