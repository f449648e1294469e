//! Fiducial markers: the predefined dictionaries of OpenCV (bit-identical, generated from
//! OpenCV itself), custom dictionaries and their generation, marker images exactly as
//! OpenCV's `generateImageMarker` draws them, and layouts of markers on boards and arenas.
#![deny(missing_docs)]

/// The built-in layouts (`builtin`, `eyantra2012`).
pub mod builtin;
/// Generated code tables of OpenCV's predefined dictionaries.
#[allow(missing_docs)]
pub mod dict;
/// A dictionary: codes, rotations, Hamming distances and identification.
pub mod dictionary;
/// Errors of this crate.
pub mod error;
/// Generation of new dictionaries that maximise the inter-marker distance.
pub mod generate;
/// Marker bit grids and images as OpenCV draws them.
pub mod image;
/// Board and arena layouts: markers, ChArUco, track and robot marker.
pub mod layout;
/// The exact artwork of a layout as a function of position.
pub mod paint;

pub use dictionary::{Dictionary, Match};
pub use error::MarkersError;
pub use generate::generate_dictionary;
pub use image::{marker_cells, marker_image};
pub use layout::{Layout, PlacedMarker};
