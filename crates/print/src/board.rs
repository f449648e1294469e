//! OpenCV's boards as pages: a GridBoard or a ChArUco board (including the legacy pattern of
//! OpenCV before 4.6) with a white margin around it, like `Board::generateImage`, and an
//! optional caption below the margin.

use tagtrail_markers::Dictionary;
use tagtrail_markers::layout::{CharucoSpec, GridSpec, Layout};

use crate::PrintError;
use crate::artwork::Artwork;
use crate::caption::{CAPTION_BAND, caption_below, mm_text};

/// A GridBoard to print (sizes in metres, as OpenCV's `GridBoard`).
#[derive(Debug, Clone, PartialEq)]
pub struct GridBoardSpec {
    /// Markers per row.
    pub markers_x: usize,
    /// Rows of markers.
    pub markers_y: usize,
    /// Marker side, metres.
    pub marker: f64,
    /// Gap between markers, metres.
    pub separation: f64,
    /// Id of the top-left marker.
    pub first_id: usize,
    /// White margin around the board, metres.
    pub margin: f64,
    /// Black border of the markers, cells.
    pub border_bits: usize,
    /// Describe the board below the margin.
    pub caption: bool,
}

/// A ChArUco board to print (sizes in metres, as OpenCV's `CharucoBoard`).
#[derive(Debug, Clone, PartialEq)]
pub struct CharucoBoardSpec {
    /// Squares along x.
    pub squares_x: usize,
    /// Squares along y.
    pub squares_y: usize,
    /// Square side, metres.
    pub square: f64,
    /// Marker side, metres.
    pub marker: f64,
    /// Id of the first marker.
    pub first_id: usize,
    /// OpenCV's pattern before 4.6 (differs when `squares_y` is even).
    pub legacy: bool,
    /// White margin around the chessboard, metres.
    pub margin: f64,
    /// Black border of the markers, cells.
    pub border_bits: usize,
    /// Describe the board below the margin.
    pub caption: bool,
}

fn check_margin(margin: f64) -> Result<(), PrintError> {
    if margin.is_finite() && margin >= 0.0 {
        Ok(())
    } else {
        Err(PrintError::invalid("margin", "finite and >= 0", margin))
    }
}

fn page(
    dict: &Dictionary,
    mut layout: Layout,
    board: [f64; 2],
    margin: f64,
    caption: Option<String>,
) -> Result<Artwork, PrintError> {
    let band = if caption.is_some() { CAPTION_BAND } else { 0.0 };
    layout.size = [board[0] + 2.0 * margin, board[1] + 2.0 * margin + band];
    let w = layout.size[0];
    let art = Artwork::new(layout, dict.clone())?;
    Ok(match caption {
        Some(text) => art.with_annotations([caption_below(w / 2.0, band, text)]),
        None => art,
    })
}

fn ids(first: usize, count: usize) -> String {
    format!("ids {first}-{}", first + count.saturating_sub(1))
}

/// The page of a GridBoard: board plus margin (plus caption band).
pub fn grid_board(dict: &Dictionary, spec: &GridBoardSpec) -> Result<Artwork, PrintError> {
    check_margin(spec.margin)?;
    let band = if spec.caption { CAPTION_BAND } else { 0.0 };
    let grid = GridSpec {
        markers_x: spec.markers_x,
        markers_y: spec.markers_y,
        marker: spec.marker,
        separation: spec.separation,
        origin: [spec.margin, spec.margin + band],
        first_id: spec.first_id,
        pitch: None,
    };
    let across = |n: usize| n as f64 * spec.marker + n.saturating_sub(1) as f64 * spec.separation;
    let board = [across(spec.markers_x), across(spec.markers_y)];
    let name = format!("GridBoard {}x{}", spec.markers_x, spec.markers_y);
    let caption = spec.caption.then(|| {
        format!(
            "{name}, {}, marker {}, separation {}, {}",
            dict.name(),
            mm_text(spec.marker),
            mm_text(spec.separation),
            ids(spec.first_id, spec.markers_x * spec.markers_y)
        )
    });
    let layout = Layout {
        name: format!("{name} {}", dict.name()),
        dictionary: dict.name().to_string(),
        size: [1.0, 1.0],
        border_bits: spec.border_bits,
        markers: vec![],
        grids: vec![grid],
        charuco: None,
        track: None,
        robot: None,
    };
    page(dict, layout, board, spec.margin, caption)
}

/// The page of a ChArUco board: chessboard plus margin (plus caption band).
pub fn charuco_board(dict: &Dictionary, spec: &CharucoBoardSpec) -> Result<Artwork, PrintError> {
    check_margin(spec.margin)?;
    let band = if spec.caption { CAPTION_BAND } else { 0.0 };
    let charuco = CharucoSpec {
        squares_x: spec.squares_x,
        squares_y: spec.squares_y,
        square: spec.square,
        marker: spec.marker,
        origin: [spec.margin, spec.margin + band],
        first_id: spec.first_id,
        legacy: spec.legacy,
    };
    let board = [
        spec.squares_x as f64 * spec.square,
        spec.squares_y as f64 * spec.square,
    ];
    let name = format!("ChArUco {}x{}", spec.squares_x, spec.squares_y);
    // Half the squares hold markers (rounded down, in both of OpenCV's patterns); counted,
    // not listed, because the board is checked only when the page is made.
    let count = spec.squares_x.saturating_mul(spec.squares_y) / 2;
    let caption = spec.caption.then(|| {
        format!(
            "{name}, {}, square {}, marker {}, {}{}",
            dict.name(),
            mm_text(spec.square),
            mm_text(spec.marker),
            ids(spec.first_id, count),
            if spec.legacy { ", legacy pattern" } else { "" }
        )
    });
    let layout = Layout {
        name: format!("{name} {}", dict.name()),
        dictionary: dict.name().to_string(),
        size: [1.0, 1.0],
        border_bits: spec.border_bits,
        markers: vec![],
        grids: vec![],
        charuco: Some(charuco),
        track: None,
        robot: None,
    };
    page(dict, layout, board, spec.margin, caption)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_board_page_is_board_plus_margins() {
        let d = Dictionary::predefined("DICT_6X6_250").unwrap();
        let spec = GridBoardSpec {
            markers_x: 5,
            markers_y: 7,
            marker: 0.04,
            separation: 0.01,
            first_id: 0,
            margin: 0.01,
            border_bits: 1,
            caption: false,
        };
        let art = grid_board(&d, &spec).unwrap();
        assert!((art.size()[0] - 0.26).abs() < 1e-12 && (art.size()[1] - 0.36).abs() < 1e-12);
        let m = art.layout().placed_markers();
        assert_eq!(m.len(), 35);
        // Id 0 at the top-left, as OpenCV.
        assert!(
            (m[0].corners[0].x - 0.01).abs() < 1e-12 && (m[0].corners[0].y - 0.35).abs() < 1e-12
        );
        let too_many = GridBoardSpec {
            markers_x: 20,
            markers_y: 20,
            ..spec.clone()
        };
        assert!(
            grid_board(&d, &too_many)
                .unwrap_err()
                .to_string()
                .contains("not in DICT_6X6_250")
        );
        let bad = GridBoardSpec {
            margin: -1.0,
            ..spec
        };
        assert!(grid_board(&d, &bad).is_err());
    }

    #[test]
    fn charuco_marker_must_fit_its_square() {
        let d = Dictionary::predefined("DICT_4X4_50").unwrap();
        let spec = CharucoBoardSpec {
            squares_x: 5,
            squares_y: 7,
            square: 0.04,
            marker: 0.05,
            first_id: 0,
            legacy: false,
            margin: 0.01,
            border_bits: 1,
            caption: true,
        };
        assert!(
            charuco_board(&d, &spec)
                .unwrap_err()
                .to_string()
                .contains("smaller than the square")
        );
        let ok = charuco_board(
            &d,
            &CharucoBoardSpec {
                marker: 0.02,
                ..spec
            },
        )
        .unwrap();
        assert_eq!(ok.layout().placed_markers().len(), 17);
        assert_eq!(ok.annotations().len(), 1);
    }
}
