//! Print-ready markers, marker sheets, OpenCV boards and whole arenas at exact physical size.
//!
//! The pipeline: build an [`Artwork`] (a layout, its dictionary, and annotations such as
//! captions and cut marks) with [`single_marker`], [`marker_sheets`], [`grid_board`],
//! [`charuco_board`] or [`Artwork::new`] for any layout; then write it with [`svg()`] (a
//! string), [`pdf()`] (bytes; one page at exact size or tiled onto paper) or [`rasterize`]
//! (an image at a DPI). Nothing here touches files. A single marker as pixels is
//! `tagtrail_markers::marker_image`, OpenCV's `generateImageMarker` exactly.
//!
//! ```
//! use tagtrail_markers::Dictionary;
//! use tagtrail_print::{PageMode, RasterOptions, SingleMarker, pdf, rasterize, single_marker, svg};
//!
//! let dict = Dictionary::predefined("DICT_6X6_250")?;
//! let spec = SingleMarker { id: 23, side: 0.05, border_bits: 1, quiet: None, caption: true };
//! let art = single_marker(&dict, &spec)?;
//! let text = svg(&art)?; // 62.5 mm wide: the marker and one cell of white on each side
//! assert!(text.contains("width=\"62.5mm\""));
//! let bytes = pdf(&[art.clone()], &PageMode::Exact)?;
//! assert!(bytes.starts_with(b"%PDF"));
//! let img = rasterize(&art, &RasterOptions { dpi: 254.0, supersample: 4 })?;
//! assert_eq!(img.width(), 625); // 62.5 mm at 10 px/mm
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

/// Layout plus dictionary plus annotations: what gets printed.
pub mod artwork;
/// OpenCV GridBoard and ChArUco pages.
pub mod board;
/// Caption text under markers and boards.
pub mod caption;
/// Marker cells as outlines (closed loops between black and white).
pub mod cells;
/// Which pixels an edge of the artwork crosses.
mod edges;
/// Errors of this crate.
pub mod error;
/// Helvetica metrics and text bytes for PDF.
pub mod font;
/// PDF pages: exact size or tiled.
pub mod pdf;
/// PDF content streams of scenes.
mod pdf_content;
/// The page content of PDF tiles: clipped art, marks and labels.
mod pdf_tile;
/// Raster images at a DPI, supersampled from the exact artwork.
pub mod raster;
/// An artwork as vector shapes, shared by SVG and PDF.
pub mod scene;
/// Pages of markers with cut marks.
pub mod sheet;
/// One marker with its quiet zone.
pub mod single;
/// Numbers describing a layout (markers, extent, track length).
pub mod summary;
/// SVG documents at exact size.
pub mod svg;
/// Tiling floor-sized artworks onto paper.
pub mod tiling;
/// Units (mm, pt) and paper sizes.
pub mod units;

pub use artwork::{Anchor, Annotation, Artwork};
pub use board::{CharucoBoardSpec, GridBoardSpec, charuco_board, grid_board};
pub use error::PrintError;
pub use pdf::{PageMode, pdf};
pub use raster::{RasterOptions, rasterize};
pub use scene::Scene;
pub use sheet::{SheetSpec, marker_sheets, sheet_grid};
pub use single::{SingleMarker, single_marker};
pub use svg::svg;
pub use tiling::{Orientation, TileOptions, tile};
pub use units::Paper;
