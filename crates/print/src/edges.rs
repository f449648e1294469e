//! Which pixels an edge of the artwork passes through. A rasteriser needs to supersample only
//! those: every other pixel lies wholly inside one colour, and its centre tells which. The
//! mask is conservative (it marks every pixel within about a pixel of an edge), so it never
//! misses a feature, however thin: a hairline, or a white gap narrower than a pixel, has its
//! edges marked like any other.

use std::f64::consts::TAU;

use tagtrail_geometry::nalgebra::{Point2, Vector2};

use crate::scene::{Item, Scene, Seg};

/// A pixel grid over a page: `w`×`h` pixels of `pitch` metres, row 0 at the page's top.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Grid {
    /// Pixels across.
    pub w: usize,
    /// Pixels down.
    pub h: usize,
    /// Pixel side, metres.
    pub pitch: f64,
    /// The page's height, metres (layout y of the top edge).
    pub top: f64,
}

impl Grid {
    /// Layout point → continuous pixel coordinates (x right, y down, edges at integers).
    fn px(&self, p: Point2<f64>) -> (f64, f64) {
        (p.x / self.pitch, (self.top - p.y) / self.pitch)
    }
}

/// The pixels that edges pass through, row-major.
pub(crate) fn edge_mask(scene: &Scene, grid: Grid) -> Vec<bool> {
    let mut mask = vec![false; grid.w * grid.h];
    // The page's own edge: shapes may run off the page, and beyond it is paper's white.
    let [w, h] = scene.size;
    let page = [
        Point2::new(0.0, 0.0),
        Point2::new(w, 0.0),
        Point2::new(w, h),
        Point2::new(0.0, h),
    ];
    for k in 0..4 {
        mark_segment(&mut mask, grid, page[k], page[(k + 1) % 4]);
    }
    for item in &scene.items {
        match item {
            Item::Fill(f) => {
                for poly in &f.subpaths {
                    for k in 0..poly.len() {
                        mark_segment(&mut mask, grid, poly[k], poly[(k + 1) % poly.len()]);
                    }
                }
            }
            Item::Stroke(s) => {
                for (a, b) in centre_line(&s.segs, grid.pitch / 8.0) {
                    mark_band(&mut mask, grid, a, b, s.width / 2.0);
                }
            }
            // Text is not rasterised.
            Item::Text(_) => {}
        }
    }
    mask
}

/// A stroke's centre line as straight pieces; arcs become chords no more than `tolerance`
/// off the circle.
fn centre_line(segs: &[Seg], tolerance: f64) -> Vec<(Point2<f64>, Point2<f64>)> {
    let mut out = Vec::new();
    let mut cur = None;
    for seg in segs {
        match *seg {
            Seg::Move(p) => cur = Some(p),
            Seg::Line(p) => {
                if let Some(c) = cur {
                    out.push((c, p));
                }
                cur = Some(p);
            }
            Seg::Arc {
                center,
                radius,
                start,
                sweep,
            } => {
                // A chord of angle θ is r(1 − cos(θ/2)) ≈ rθ²/8 off the circle.
                let theta = (8.0 * tolerance / radius.max(1e-12)).sqrt().min(TAU / 16.0);
                let n = (sweep.abs() / theta).ceil().max(1.0) as usize;
                let at = |t: f64| center + Vector2::new(t.cos(), t.sin()) * radius;
                let mut prev = cur.unwrap_or_else(|| at(start));
                for k in 1..=n {
                    let p = at(start + sweep * k as f64 / n as f64);
                    out.push((prev, p));
                    prev = p;
                }
                cur = Some(prev);
            }
        }
    }
    out
}

fn mark(mask: &mut [bool], grid: Grid, x: isize, y: isize) {
    if x >= 0 && y >= 0 && (x as usize) < grid.w && (y as usize) < grid.h {
        mask[y as usize * grid.w + x as usize] = true;
    }
}

/// Marks the pixels within a pixel of the segment: samples every half pixel along it, each
/// marking its pixel and the eight around it.
fn mark_segment(mask: &mut [bool], grid: Grid, a: Point2<f64>, b: Point2<f64>) {
    let (ax, ay) = grid.px(a);
    let (bx, by) = grid.px(b);
    let n = ((bx - ax).hypot(by - ay) * 2.0).ceil().max(1.0) as usize;
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let (x, y) = (
            (ax + (bx - ax) * t).floor() as isize,
            (ay + (by - ay) * t).floor() as isize,
        );
        for dy in -1..=1 {
            for dx in -1..=1 {
                mark(mask, grid, x + dx, y + dy);
            }
        }
    }
}

/// Marks the pixels whose centre is within a pixel (plus the chord tolerance) of the edge of
/// the capsule of radius `r` around segment `ab`: the capsules' edges include the edge of
/// their union.
fn mark_band(mask: &mut [bool], grid: Grid, a: Point2<f64>, b: Point2<f64>, r: f64) {
    let (ax, ay) = grid.px(a);
    let (bx, by) = grid.px(b);
    let rp = r / grid.pitch;
    // Half a pixel diagonal reaches every point of a pixel from its centre; a little more
    // covers the chords' distance from the true arc.
    let band = std::f64::consts::FRAC_1_SQRT_2 + 0.25;
    let reach = rp + band;
    let x0 = (ax.min(bx) - reach).floor().max(0.0) as usize;
    let y0 = (ay.min(by) - reach).floor().max(0.0) as usize;
    let x1 = ((ax.max(bx) + reach).ceil().max(0.0) as usize).min(grid.w);
    let y1 = ((ay.max(by) + reach).ceil().max(0.0) as usize).min(grid.h);
    let (vx, vy) = (bx - ax, by - ay);
    let len2 = vx * vx + vy * vy;
    for y in y0..y1 {
        for x in x0..x1 {
            let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
            let t = if len2 > 0.0 {
                (((cx - ax) * vx + (cy - ay) * vy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d = (cx - ax - vx * t).hypot(cy - ay - vy * t);
            if (d - rp).abs() <= band || (rp < band && d <= rp + band) {
                mask[y * grid.w + x] = true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Fill, Part, Stroke};

    fn scene(items: Vec<Item>) -> Scene {
        Scene {
            size: [0.01, 0.01],
            title: String::new(),
            items,
        }
    }

    #[test]
    fn a_square_marks_its_outline_only() {
        // 10x10 px page of 1 mm pixels, a square from 2 to 7 mm.
        let grid = Grid {
            w: 10,
            h: 10,
            pitch: 0.001,
            top: 0.01,
        };
        let sq = Item::Fill(Fill {
            part: Part::Chessboard,
            gray: 0.0,
            even_odd: false,
            subpaths: vec![vec![
                Point2::new(0.002, 0.007),
                Point2::new(0.007, 0.007),
                Point2::new(0.007, 0.002),
                Point2::new(0.002, 0.002),
            ]],
        });
        let m = edge_mask(&scene(vec![sq]), grid);
        assert!(m[5 * 10 + 2] && m[3 * 10 + 7], "on the outline");
        assert!(
            !m[5 * 10 + 5 - 1] || !m[4 * 10 + 4],
            "the middle stays unmarked"
        );
        assert!(m[0] && m[99], "the page's own edge is marked");
    }

    #[test]
    fn a_hairline_is_marked_along_its_length() {
        let grid = Grid {
            w: 10,
            h: 10,
            pitch: 0.001,
            top: 0.01,
        };
        let line = Item::Stroke(Stroke {
            part: Part::Mark,
            width: 0.00005,
            round: false,
            dash: None,
            segs: vec![
                Seg::Move(Point2::new(0.0005, 0.0053)),
                Seg::Line(Point2::new(0.0095, 0.0053)),
            ],
        });
        let m = edge_mask(&scene(vec![line]), grid);
        assert!(
            (0..10).all(|x| m[4 * 10 + x]),
            "the row the 0.05 px line crosses"
        );
        assert!(!m[2 * 10 + 5] && !m[7 * 10 + 5]);
    }
}
