//! tagtrail's file formats. Every error names the file and what was wrong inside it.
#![deny(missing_docs)]

/// OpenCV camera files (FileStorage YAML or XML) read and written.
pub mod camera;
/// OpenCV dictionary YAML (`markersize`, `maxCorrectionBits`, `marker_N`).
pub mod dictionary;
/// Errors naming the file.
pub mod error;
/// PNG/JPEG load and save.
pub mod image;
/// Layout files and built-in layout names.
pub mod layout;
/// OpenCV FileStorage files, YAML or XML: one document type, parsing by content.
pub mod opencv_storage;
/// A minimal reader and writer for OpenCV FileStorage XML.
pub mod opencv_xml;
/// A minimal reader and writer for OpenCV FileStorage YAML.
pub mod opencv_yaml;
/// Run traces and ideal paths (e-Yantra files, CSV, JSON, SVG).
pub mod trace;

pub use error::IoError;
