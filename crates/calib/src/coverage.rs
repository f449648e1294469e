//! How much of the image the corners cover. Distortion is only measured where corners were
//! seen; outside that the fitted polynomial is extrapolated, often badly. The image is cut
//! into a grid of cells and every active corner counted in its cell.

use serde::{Deserialize, Serialize};

use crate::observation::View;

/// Corner counts over a grid of image cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    /// Cells across.
    pub cols: usize,
    /// Cells down.
    pub rows: usize,
    /// Active corners per cell, row-major from the top-left.
    pub counts: Vec<usize>,
    /// Share of cells with at least one corner.
    pub fraction: f64,
    /// True when all four corner cells of the image have corners (where distortion is largest).
    pub corners_covered: bool,
    /// The map as text, one string per row: ` ` none, `.` 1-4, `o` 5-19, `#` 20 or more.
    pub map: Vec<String>,
}

/// Below this share of covered cells the report warns.
pub const POOR_COVERAGE: f64 = 0.6;

/// Coverage of the active points of `views` on a `cols × rows` grid over a `width × height`
/// image.
pub fn coverage(
    views: &[View],
    active: &[Vec<bool>],
    width: u32,
    height: u32,
    cols: usize,
    rows: usize,
) -> Coverage {
    let (cols, rows) = (cols.max(1), rows.max(1));
    let mut counts = vec![0usize; cols * rows];
    for (v, act) in views.iter().zip(active) {
        for (c, &a) in v.points.iter().zip(act) {
            if !a {
                continue;
            }
            let fx = (c.image.x + 0.5) / width as f64;
            let fy = (c.image.y + 0.5) / height as f64;
            if !(0.0..1.0).contains(&fx) || !(0.0..1.0).contains(&fy) {
                continue;
            }
            let (i, j) = ((fx * cols as f64) as usize, (fy * rows as f64) as usize);
            counts[j * cols + i] += 1;
        }
    }
    let filled = counts.iter().filter(|&&c| c > 0).count();
    let corner_cells = [0, cols - 1, (rows - 1) * cols, rows * cols - 1];
    let map = (0..rows)
        .map(|j| {
            (0..cols)
                .map(|i| match counts[j * cols + i] {
                    0 => ' ',
                    1..=4 => '.',
                    5..=19 => 'o',
                    _ => '#',
                })
                .collect()
        })
        .collect();
    Coverage {
        cols,
        rows,
        fraction: filled as f64 / counts.len() as f64,
        corners_covered: corner_cells.iter().all(|&k| counts[k] > 0),
        counts,
        map,
    }
}
