//! Tiling a floor-sized artwork onto pages of ordinary paper. Pages are laid out in rows
//! (A, B, … from the top) and columns (1, 2, … from the left). Each tile prints the part of
//! the artwork it owns plus an overlap strip on its right and bottom sides where a neighbour
//! follows; a dashed alignment line marks where the neighbour's part begins. To assemble,
//! trim each page along its left and top artwork edges (marked in the margin) and lay it on
//! its neighbours so that the trimmed edges sit on their dashed lines.

use crate::PrintError;
use crate::units::{MM_PER_M, Paper};

/// Which way to turn the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Orientation {
    /// Whichever needs fewer pages (portrait on a tie).
    #[default]
    Auto,
    /// Portrait.
    Portrait,
    /// Landscape.
    Landscape,
}

/// How to tile.
#[derive(Debug, Clone, PartialEq)]
pub struct TileOptions {
    /// The paper.
    pub paper: Paper,
    /// Margin on every side that the printer may not reach, metres; labels and trim marks go
    /// there, so at least 5 mm.
    pub margin: f64,
    /// Overlap between neighbouring tiles, metres.
    pub overlap: f64,
    /// Paper orientation.
    pub orientation: Orientation,
    /// Leave out pages with nothing printed on them.
    pub skip_blank: bool,
}

/// Most pages one tiling may make (a 6 ft arena is 77 A4 pages; this is 130 of them).
pub const MAX_PAGES: usize = 10_000;

/// Smallest margin that holds a page label, metres.
pub const MIN_MARGIN: f64 = 5.0 / MM_PER_M;

impl TileOptions {
    /// A4, 10 mm margins, 10 mm overlap, orientation chosen for fewest pages, every page.
    pub fn a4() -> Self {
        TileOptions {
            paper: Paper::by_name("A4").expect("A4 is a known paper"),
            margin: 10.0 / MM_PER_M,
            overlap: 10.0 / MM_PER_M,
            orientation: Orientation::Auto,
            skip_blank: false,
        }
    }
}

/// One page of a tiling; rectangles are `[x0, y0, x1, y1]` in the artwork frame, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Tile {
    /// Row, 0 at the top.
    pub row: usize,
    /// Column, 0 at the left.
    pub col: usize,
    /// `A1` for the top-left page.
    pub label: String,
    /// The part this page owns (tiles' owned parts partition the artwork).
    pub own: [f64; 4],
    /// The part printed: `own` plus the overlap strips to the right and below.
    pub printed: [f64; 4],
}

impl Tile {
    /// True when a page follows to the right (so the overlap strip and a vertical alignment
    /// line are on this page's right side).
    pub fn has_right(&self, t: &Tiling) -> bool {
        self.col + 1 < t.cols
    }

    /// True when a page follows below.
    pub fn has_below(&self, t: &Tiling) -> bool {
        self.row + 1 < t.rows
    }
}

/// The pages of a tiled artwork.
#[derive(Debug, Clone, PartialEq)]
pub struct Tiling {
    /// The paper as turned.
    pub paper: Paper,
    /// Margin, metres.
    pub margin: f64,
    /// Overlap, metres.
    pub overlap: f64,
    /// Rows of pages.
    pub rows: usize,
    /// Columns of pages.
    pub cols: usize,
    /// Every page of the grid, row by row (blank ones included; the PDF writer skips them
    /// when asked).
    pub tiles: Vec<Tile>,
}

/// Row label: A..Z, then AA, AB, … as spreadsheet columns.
pub fn row_label(mut row: usize) -> String {
    let mut s = Vec::new();
    loop {
        s.push(b'A' + (row % 26) as u8);
        if row < 26 {
            break;
        }
        row = row / 26 - 1;
    }
    s.reverse();
    String::from_utf8(s).expect("ASCII letters")
}

fn counts(size: [f64; 2], paper: &Paper, margin: f64, overlap: f64) -> (usize, usize, f64, f64) {
    let step_x = paper.width - 2.0 * margin - overlap;
    let step_y = paper.height - 2.0 * margin - overlap;
    // The epsilon keeps an exact fit (e.g. 1800 mm in 180 mm steps) from adding a sliver page.
    let n = |len: f64, step: f64| ((len / step - 1e-9).ceil() as usize).max(1);
    (n(size[0], step_x), n(size[1], step_y), step_x, step_y)
}

/// Tiles an artwork of `size` metres.
pub fn tile(size: [f64; 2], opts: &TileOptions) -> Result<Tiling, PrintError> {
    if !(opts.margin.is_finite() && opts.margin >= MIN_MARGIN) {
        return Err(PrintError::invalid(
            "page margin",
            "at least 5 mm",
            format!("{} mm", opts.margin * MM_PER_M),
        ));
    }
    let short = opts.paper.width.min(opts.paper.height);
    let max_overlap = (short - 2.0 * opts.margin) / 2.0;
    if !(opts.overlap.is_finite() && opts.overlap >= 0.0 && opts.overlap < max_overlap) {
        return Err(PrintError::invalid(
            "overlap",
            format!(
                "between 0 and {:.1} mm for {} with these margins",
                max_overlap * MM_PER_M,
                opts.paper.name
            ),
            format!("{} mm", opts.overlap * MM_PER_M),
        ));
    }
    let portrait = opts.paper.clone();
    let landscape = opts.paper.landscape();
    let paper = match opts.orientation {
        Orientation::Portrait => portrait,
        Orientation::Landscape => landscape,
        Orientation::Auto => {
            let pages = |p: &Paper| {
                let (c, r, _, _) = counts(size, p, opts.margin, opts.overlap);
                c * r
            };
            if pages(&landscape) < pages(&portrait) {
                landscape
            } else {
                portrait
            }
        }
    };
    let (cols, rows, step_x, step_y) = counts(size, &paper, opts.margin, opts.overlap);
    if !(size[0].is_finite() && size[1].is_finite()) || cols.saturating_mul(rows) > MAX_PAGES {
        return Err(PrintError::invalid(
            "number of tiled pages",
            format!("at most {MAX_PAGES} (print --full-size, or on larger paper)"),
            format!("{cols} x {rows}"),
        ));
    }
    let [w, h] = size;
    let mut tiles = Vec::with_capacity(rows * cols);
    for row in 0..rows {
        for col in 0..cols {
            let x0 = col as f64 * step_x;
            let x1 = ((col + 1) as f64 * step_x).min(w);
            let y1 = h - row as f64 * step_y;
            let y0 = (h - (row + 1) as f64 * step_y).max(0.0);
            let right = if col + 1 < cols { opts.overlap } else { 0.0 };
            let below = if row + 1 < rows { opts.overlap } else { 0.0 };
            tiles.push(Tile {
                row,
                col,
                label: format!("{}{}", row_label(row), col + 1),
                own: [x0, y0, x1, y1],
                printed: [x0, (y0 - below).max(0.0), (x1 + right).min(w), y1],
            });
        }
    }
    Ok(Tiling {
        paper,
        margin: opts.margin,
        overlap: opts.overlap,
        rows,
        cols,
        tiles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::mm;

    #[test]
    fn six_feet_on_a4_and_a3() {
        let size = [1.8288, 1.8288];
        let t = tile(size, &TileOptions::a4()).unwrap();
        // 190 x 277 mm inside the margins, 180 x 267 mm steps: 11 x 7 either way.
        assert_eq!(t.rows * t.cols, 77);
        let a3 = TileOptions {
            paper: Paper::by_name("A3").unwrap(),
            ..TileOptions::a4()
        };
        assert_eq!(tile(size, &a3).unwrap().tiles.len(), 35);
    }

    #[test]
    fn owned_parts_partition_and_printed_parts_fit_the_page() {
        let size = [1.0, 0.7];
        let t = tile(size, &TileOptions::a4()).unwrap();
        let area: f64 = t
            .tiles
            .iter()
            .map(|k| (k.own[2] - k.own[0]) * (k.own[3] - k.own[1]))
            .sum();
        assert!((area - 0.7).abs() < 1e-12);
        for k in &t.tiles {
            let (pw, ph) = (k.printed[2] - k.printed[0], k.printed[3] - k.printed[1]);
            assert!(pw <= t.paper.width - 2.0 * t.margin + 1e-12);
            assert!(ph <= t.paper.height - 2.0 * t.margin + 1e-12);
            if k.has_right(&t) {
                assert!((k.printed[2] - k.own[2] - t.overlap).abs() < 1e-12);
            }
        }
        assert_eq!(t.tiles[0].label, "A1");
        assert!(
            (t.tiles[0].own[3] - 0.7).abs() < 1e-12,
            "row A is at the top"
        );
    }

    #[test]
    fn labels_and_bad_options() {
        assert_eq!(row_label(0), "A");
        assert_eq!(row_label(25), "Z");
        assert_eq!(row_label(26), "AA");
        let bad = TileOptions {
            margin: mm(2.0),
            ..TileOptions::a4()
        };
        assert!(
            tile([1.0, 1.0], &bad)
                .unwrap_err()
                .to_string()
                .contains("at least 5 mm")
        );
        let bad = TileOptions {
            overlap: mm(200.0),
            ..TileOptions::a4()
        };
        assert!(tile([1.0, 1.0], &bad).is_err());
        assert!(
            tile([1000.0, 1000.0], &TileOptions::a4())
                .unwrap_err()
                .to_string()
                .contains("at most 10000")
        );
        // A small artwork is one page.
        assert_eq!(tile([0.1, 0.1], &TileOptions::a4()).unwrap().tiles.len(), 1);
    }
}
