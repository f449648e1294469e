//! The judge's report of evaluated runs: a self-contained HTML page, SVG and PNG plots (the
//! track with the trace coloured by deviation and the off-track episodes; deviation against
//! time), and the metrics as JSON and CSV. Everything is returned as strings or bytes; the
//! caller writes the files.
#![deny(missing_docs)]

/// Deviation colours.
pub mod colormap;
/// The crate's error type.
pub mod error;
/// A track graph with node ids, over a reference.
pub mod graph_plot;
/// The HTML page.
pub mod html;
/// Metrics as JSON and CSV.
pub mod metrics_doc;
/// What a report is made of.
pub mod model;
/// PNG rasterisation.
pub mod png;
/// A small SVG writer.
pub mod svg;
/// Deviation against time.
pub mod time_plot;
/// The map of a run.
pub mod track_plot;

pub use error::ReportError;
pub use graph_plot::graph_plot;
pub use html::report_html;
pub use metrics_doc::{metrics_csv, metrics_json};
pub use model::{RunEntry, Summary};
pub use png::svg_to_png;
pub use time_plot::deviation_plot;
pub use track_plot::track_plot;
