//! Putting a found lattice into OpenCV's order: `cols` corners per row, row by row, with
//! `(corner 1 − corner 0) × (corner cols − corner 0) > 0` in the image (the board's z axis
//! points away from the camera), and corner 0 next to a dark outer square. The last rule is
//! what OpenCV's `findChessboardCorners` gives on all 13 `left*.jpg` photos; it decides the
//! 180° turn whenever `cols + rows` is odd (the two outer corner squares then differ in
//! colour). When `cols + rows` is even the board looks the same turned, and corner 0 is the
//! one nearest the image's top-left corner.

use nalgebra::Point2;
use tagtrail_image::GrayImage;

/// The ordered corners and whether the order was a free choice.
pub struct Ordered {
    /// Corners, OpenCV order.
    pub corners: Vec<Point2<f64>>,
    /// True when the board is symmetric and the order is the top-left convention.
    pub symmetric: bool,
}

fn transpose(w: usize, h: usize, g: &[Point2<f64>]) -> Vec<Point2<f64>> {
    let mut out = Vec::with_capacity(g.len());
    for i in 0..w {
        for j in 0..h {
            out.push(g[j * w + i]);
        }
    }
    out
}

fn reverse_columns(w: usize, g: &mut [Point2<f64>]) {
    for row in g.chunks_mut(w) {
        row.reverse();
    }
}

fn mean3(img: &GrayImage, p: Point2<f64>) -> f64 {
    let mut s = 0.0;
    for dy in [-1.0, 0.0, 1.0] {
        for dx in [-1.0, 0.0, 1.0] {
            s += img.sample_bilinear(p.x + dx, p.y + dy);
        }
    }
    s / 9.0
}

/// Brightness of the outer square diagonally beyond corner `c`, away from its inner
/// neighbour `inner` (the corner one step along both axes).
fn outer_square(img: &GrayImage, c: Point2<f64>, inner: Point2<f64>) -> f64 {
    mean3(img, c + (c - inner) * 0.5)
}

/// Orders a complete `w × h` lattice (row-major) as a `cols × rows` OpenCV pattern.
pub fn order(
    img: &GrayImage,
    w: usize,
    h: usize,
    grid: Vec<Point2<f64>>,
    cols: usize,
    rows: usize,
) -> Option<Ordered> {
    let mut g = if (w, h) == (cols, rows) {
        grid
    } else if (w, h) == (rows, cols) {
        transpose(w, h, &grid)
    } else {
        return None;
    };
    let at = |g: &[Point2<f64>], c: usize, r: usize| g[r * cols + c];
    let ec = at(&g, cols - 1, 0) - at(&g, 0, 0);
    let er = at(&g, 0, rows - 1) - at(&g, 0, 0);
    if ec.x * er.y - ec.y * er.x < 0.0 {
        reverse_columns(cols, &mut g);
    }
    let n = g.len();
    if (cols + rows) % 2 == 1 {
        let first = outer_square(img, g[0], at(&g, 1, 1));
        let last = outer_square(img, g[n - 1], at(&g, cols - 2, rows - 2));
        if first > last {
            g.reverse();
        }
        return Some(Ordered {
            corners: g,
            symmetric: false,
        });
    }
    // Symmetric board: among the turns that keep the handedness, corner 0 nearest (0, 0).
    let mut options = vec![g.clone()];
    let mut turned = g.clone();
    turned.reverse();
    options.push(turned);
    if cols == rows {
        // A quarter turn: transpose then mirror the columns (keeps the handedness).
        let mut q = transpose(cols, rows, &g);
        reverse_columns(cols, &mut q);
        let mut q2 = q.clone();
        q2.reverse();
        options.push(q);
        options.push(q2);
    }
    let best = options
        .into_iter()
        .min_by(|a, b| a[0].coords.norm().total_cmp(&b[0].coords.norm()))?;
    Some(Ordered {
        corners: best,
        symmetric: true,
    })
}
