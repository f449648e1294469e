//! The exact artwork of a layout as a function of position: what colour the printed sheet has
//! at any point `(x, y)` of the layout frame. Renderers and rasterisers sample it; nothing
//! here is pixel-based, so edges are exact at any resolution.

use nalgebra::Point2;
use tagtrail_geometry::segment::segment_distance;

use crate::layout::{Layout, PlacedMarker};
use crate::{Dictionary, MarkersError, marker_cells};

/// Side of the acceleration grid's buckets, metres.
const BUCKET: f64 = 0.05;

/// A layout prepared for point queries.
#[derive(Debug, Clone)]
pub struct LayoutPaint {
    size: [f64; 2],
    markers: Vec<PaintedMarker>,
    squares: Vec<(Point2<f64>, f64)>,
    segments: Vec<(Point2<f64>, Point2<f64>)>,
    half_width: f64,
    nx: usize,
    ny: usize,
    buckets: Vec<Vec<Item>>,
}

#[derive(Debug, Clone)]
struct PaintedMarker {
    placed: PlacedMarker,
    cells: Vec<bool>,
    cells_per_side: usize,
}

#[derive(Debug, Clone, Copy)]
enum Item {
    Marker(u32),
    Square(u32),
    Segment(u32),
}

/// What is printed at a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ink {
    /// Black (marker cell, chessboard square, track line).
    Black,
    /// White paper (or a white marker cell).
    White,
    /// Outside the sheet.
    Outside,
}

impl LayoutPaint {
    /// Prepares a layout; `dict` must be the layout's dictionary.
    pub fn new(layout: &Layout, dict: &Dictionary) -> Result<Self, MarkersError> {
        let markers: Vec<PaintedMarker> = layout
            .placed_markers()
            .into_iter()
            .map(|placed| {
                Ok(PaintedMarker {
                    cells: marker_cells(dict, placed.id, layout.border_bits)?,
                    cells_per_side: dict.marker_size() + 2 * layout.border_bits,
                    placed,
                })
            })
            .collect::<Result<_, MarkersError>>()?;
        let squares = layout
            .charuco
            .as_ref()
            .map(|c| {
                c.black_squares()
                    .into_iter()
                    .map(|s| (s.min, s.side))
                    .collect()
            })
            .unwrap_or_default();
        let (segments, half_width) = match &layout.track {
            Some(t) => {
                let mut segs = Vec::new();
                for p in &t.paths {
                    let pts = p.polyline(0.002);
                    segs.extend(pts.windows(2).map(|w| (w[0], w[1])));
                }
                (segs, t.width / 2.0)
            }
            None => (vec![], 0.0),
        };
        let nx = ((layout.size[0] / BUCKET).ceil() as usize).max(1);
        let ny = ((layout.size[1] / BUCKET).ceil() as usize).max(1);
        let mut paint = LayoutPaint {
            size: layout.size,
            markers,
            squares,
            segments,
            half_width,
            nx,
            ny,
            buckets: vec![Vec::new(); nx * ny],
        };
        paint.fill_buckets();
        Ok(paint)
    }

    fn fill_buckets(&mut self) {
        let add = |lo: Point2<f64>,
                   hi: Point2<f64>,
                   item: Item,
                   b: &mut Vec<Vec<Item>>,
                   nx: usize,
                   ny: usize| {
            let cx = |v: f64| ((v / BUCKET).floor().max(0.0) as usize).min(nx - 1);
            let cy = |v: f64| ((v / BUCKET).floor().max(0.0) as usize).min(ny - 1);
            for y in cy(lo.y)..=cy(hi.y) {
                for x in cx(lo.x)..=cx(hi.x) {
                    b[y * nx + x].push(item);
                }
            }
        };
        let (nx, ny) = (self.nx, self.ny);
        let mut b = std::mem::take(&mut self.buckets);
        for (i, m) in self.markers.iter().enumerate() {
            let r = m.placed.side * std::f64::consts::FRAC_1_SQRT_2;
            let c = m.placed.center;
            add(
                c - nalgebra::Vector2::repeat(r),
                c + nalgebra::Vector2::repeat(r),
                Item::Marker(i as u32),
                &mut b,
                nx,
                ny,
            );
        }
        for (i, &(min, side)) in self.squares.iter().enumerate() {
            add(
                min,
                min + nalgebra::Vector2::repeat(side),
                Item::Square(i as u32),
                &mut b,
                nx,
                ny,
            );
        }
        let hw = nalgebra::Vector2::repeat(self.half_width);
        for (i, &(a, c)) in self.segments.iter().enumerate() {
            let lo = Point2::new(a.x.min(c.x), a.y.min(c.y)) - hw;
            let hi = Point2::new(a.x.max(c.x), a.y.max(c.y)) + hw;
            add(lo, hi, Item::Segment(i as u32), &mut b, nx, ny);
        }
        self.buckets = b;
    }

    /// Sheet size `[width, height]`, metres.
    pub fn size(&self) -> [f64; 2] {
        self.size
    }

    /// The ink at point `p` (layout frame, metres). Markers are drawn over the track and the
    /// chessboard, as when they are printed last.
    pub fn ink_at(&self, p: Point2<f64>) -> Ink {
        if !(p.x >= 0.0 && p.y >= 0.0 && p.x < self.size[0] && p.y < self.size[1]) {
            return Ink::Outside;
        }
        let bx = ((p.x / BUCKET) as usize).min(self.nx - 1);
        let by = ((p.y / BUCKET) as usize).min(self.ny - 1);
        let mut black = false;
        for item in &self.buckets[by * self.nx + bx] {
            match *item {
                Item::Marker(i) => {
                    if let Some(white) = self.markers[i as usize].cell_at(p) {
                        return if white { Ink::White } else { Ink::Black };
                    }
                }
                Item::Square(i) => {
                    let (min, side) = self.squares[i as usize];
                    if p.x >= min.x && p.y >= min.y && p.x < min.x + side && p.y < min.y + side {
                        black = true;
                    }
                }
                Item::Segment(i) => {
                    let (a, c) = self.segments[i as usize];
                    if !black && segment_distance(p, a, c) <= self.half_width {
                        black = true;
                    }
                }
            }
        }
        if black { Ink::Black } else { Ink::White }
    }
}

impl PaintedMarker {
    /// `Some(is_white)` if `p` falls on this marker.
    fn cell_at(&self, p: Point2<f64>) -> Option<bool> {
        let d = p - self.placed.center;
        let (s, c) = self.placed.angle.sin_cos();
        // Into the marker's frame (x right, y up), then to cells counted from the top-left.
        let lx = c * d.x + s * d.y;
        let ly = -s * d.x + c * d.y;
        let h = self.placed.side / 2.0;
        if lx < -h || lx >= h || ly <= -h || ly > h {
            return None;
        }
        let n = self.cells_per_side;
        let col = (((lx + h) / self.placed.side * n as f64) as usize).min(n - 1);
        let row = (((h - ly) / self.placed.side * n as f64) as usize).min(n - 1);
        Some(self.cells[row * n + col])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin;

    #[test]
    fn marker_cells_read_back_in_the_layout_frame() {
        let layout = builtin::builtin_arena();
        let dict = Dictionary::predefined(&layout.dictionary).unwrap();
        let paint = LayoutPaint::new(&layout, &dict).unwrap();
        for m in layout.placed_markers() {
            let n = dict.marker_size() + 2;
            let cells = marker_cells(&dict, m.id, 1).unwrap();
            let cell = m.side / n as f64;
            let (s, c) = m.angle.sin_cos();
            for row in 0..n {
                for col in 0..n {
                    // Centre of the cell in the marker frame, then in the layout frame.
                    let lx = -m.side / 2.0 + (col as f64 + 0.5) * cell;
                    let ly = m.side / 2.0 - (row as f64 + 0.5) * cell;
                    let p = m.center + nalgebra::Vector2::new(c * lx - s * ly, s * lx + c * ly);
                    let want = if cells[row * n + col] {
                        Ink::White
                    } else {
                        Ink::Black
                    };
                    assert_eq!(paint.ink_at(p), want, "marker {} cell {row},{col}", m.id);
                }
            }
        }
    }

    #[test]
    fn track_is_black_and_paper_is_white() {
        let layout = builtin::builtin_arena();
        let dict = Dictionary::predefined(&layout.dictionary).unwrap();
        let paint = LayoutPaint::new(&layout, &dict).unwrap();
        assert_eq!(paint.ink_at(Point2::new(0.7, 0.25 + 0.009)), Ink::Black);
        assert_eq!(paint.ink_at(Point2::new(0.7, 0.25 + 0.011)), Ink::White);
        assert_eq!(paint.ink_at(Point2::new(-0.1, 0.5)), Ink::Outside);
        // On the loop's arc.
        assert_eq!(paint.ink_at(Point2::new(1.65, 1.10)), Ink::Black);
    }
}
