//! Clutter: random black shapes on paper that look like marker candidates but are not markers,
//! to test that a detector rejects them. Four kinds, drawn in order (later over earlier):
//! solid squares, black-framed squares with a random cell interior, bars and elliptic blobs.
//!
//! A framed square is laid out exactly as a marker with a one-cell border and `m×m` inner
//! cells (`m` in 3..=8); its interior is re-drawn until no predefined dictionary of marker size
//! `m` identifies it within that dictionary's correction capacity, so a detector that samples
//! the cells sees a non-code. Everything is fixed by `seed`.

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};
use tagtrail_geometry::Rng;
use tagtrail_markers::Dictionary;
use tagtrail_markers::dictionary::bits_to_code;
use tagtrail_markers::paint::Ink;

use crate::error::{RenderError, positive};

/// Parameters of a clutter sheet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClutterSpec {
    /// Sheet size `[w, h]`, metres; the sheet is paper where no shape is.
    pub size: [f64; 2],
    /// Seed of the shapes.
    #[serde(default)]
    pub seed: u64,
    /// Number of shapes (default 30).
    #[serde(default = "default_count")]
    pub count: usize,
    /// Smallest shape extent, metres (default 0.02).
    #[serde(default = "default_min_side")]
    pub min_side: f64,
    /// Largest shape extent, metres (default 0.15).
    #[serde(default = "default_max_side")]
    pub max_side: f64,
}

fn default_count() -> usize {
    30
}
fn default_min_side() -> f64 {
    0.02
}
fn default_max_side() -> f64 {
    0.15
}

/// Most shapes a sheet may hold: beyond this the point query gets slow and the sheet is black.
const MAX_SHAPES: usize = 100_000;
/// Interiors tried before a framed square falls back to a ring (never seen to be needed).
const MAX_REDRAWS: usize = 64;

impl ClutterSpec {
    /// Checks sizes and counts; `at` names the texture in messages.
    pub fn validate(&self, at: &str) -> Result<(), RenderError> {
        positive(format!("{at}.size[0]"), self.size[0])?;
        positive(format!("{at}.size[1]"), self.size[1])?;
        positive(format!("{at}.min_side"), self.min_side)?;
        positive(format!("{at}.max_side"), self.max_side)?;
        if self.max_side < self.min_side {
            return Err(RenderError::invalid(
                format!("{at}.max_side"),
                format!("at least min_side ({})", self.min_side),
                self.max_side,
            ));
        }
        if self.count > MAX_SHAPES {
            return Err(RenderError::invalid(
                format!("{at}.count"),
                format!("at most {MAX_SHAPES}"),
                self.count,
            ));
        }
        Ok(())
    }
}

#[derive(Debug, Clone)]
enum Shape {
    /// Solid black square.
    Square,
    /// Marker-like: black frame of one cell, `m×m` cells inside (`true` = white), row-major
    /// from the top-left.
    Framed { m: usize, cells: Vec<bool> },
    /// Black rectangle with aspect ratio `aspect` (width / length).
    Bar { aspect: f64 },
    /// Black ellipse with axis ratio `aspect`.
    Blob { aspect: f64 },
}

#[derive(Debug, Clone)]
struct Placed {
    center: Point2<f64>,
    /// Half extent along the shape's own x (its length).
    half: f64,
    cos: f64,
    sin: f64,
    shape: Shape,
}

/// A clutter sheet prepared for point queries.
#[derive(Debug, Clone)]
pub struct ClutterPaint {
    size: [f64; 2],
    shapes: Vec<Placed>,
    bucket: f64,
    nx: usize,
    ny: usize,
    /// Shape indices per bucket in drawing order, flat: bucket `b` lists
    /// `index[start[b]..start[b + 1]]`.
    start: Vec<u32>,
    index: Vec<u32>,
}

impl ClutterPaint {
    /// Generates the shapes of `spec` (validated by the caller).
    pub fn new(spec: &ClutterSpec) -> Self {
        let mut rng = Rng::new(spec.seed);
        let dicts: Vec<Dictionary> = Dictionary::all_predefined().collect();
        let mut shapes = Vec::with_capacity(spec.count);
        for _ in 0..spec.count {
            let extent = rng.range(spec.min_side, spec.max_side);
            let center = Point2::new(rng.range(0.0, spec.size[0]), rng.range(0.0, spec.size[1]));
            let (sin, cos) = rng.range(0.0, std::f64::consts::TAU).sin_cos();
            let shape = match rng.below(10) {
                0..=2 => Shape::Square,
                3..=5 => framed(&mut rng, &dicts),
                6..=7 => Shape::Bar {
                    aspect: rng.range(0.08, 0.3),
                },
                _ => Shape::Blob {
                    aspect: rng.range(0.4, 1.0),
                },
            };
            shapes.push(Placed {
                center,
                half: extent / 2.0,
                cos,
                sin,
                shape,
            });
        }
        let bucket = bucket_side(spec);
        let nx = ((spec.size[0] / bucket).ceil() as usize).max(1);
        let ny = ((spec.size[1] / bucket).ceil() as usize).max(1);
        // Each shape is listed in every bucket its square overlaps (a query's answer does
        // not depend on the grid), counted first so the lists are one flat array.
        let cell = |v: f64, n: usize| ((v / bucket).floor().max(0.0) as usize).min(n - 1);
        let mut members: Vec<(u32, u32)> = Vec::new();
        for (i, s) in shapes.iter().enumerate() {
            // The bounding circle's box, padded as `overlaps` pads the buckets.
            let r = s.half * std::f64::consts::SQRT_2 * (1.0 + 1e-9) + bucket * 1e-6;
            for by in cell(s.center.y - r, ny)..=cell(s.center.y + r, ny) {
                for bx in cell(s.center.x - r, nx)..=cell(s.center.x + r, nx) {
                    if s.overlaps(bx as f64 * bucket, by as f64 * bucket, bucket) {
                        members.push(((by * nx + bx) as u32, i as u32));
                    }
                }
            }
        }
        // By bucket, then drawing order (the sort is stable).
        members.sort_by_key(|&(b, _)| b);
        let mut start = vec![0u32; nx * ny + 1];
        for &(b, _) in &members {
            start[b as usize + 1] += 1;
        }
        for b in 0..nx * ny {
            start[b + 1] += start[b];
        }
        ClutterPaint {
            size: spec.size,
            shapes,
            bucket,
            nx,
            ny,
            start,
            index: members.into_iter().map(|(_, i)| i).collect(),
        }
    }

    /// Sheet size `[w, h]`, metres.
    pub fn size(&self) -> [f64; 2] {
        self.size
    }

    /// The ink at `p` (sheet frame, metres): the topmost shape's colour, paper elsewhere.
    pub fn ink_at(&self, p: Point2<f64>) -> Ink {
        if !(p.x >= 0.0 && p.y >= 0.0 && p.x < self.size[0] && p.y < self.size[1]) {
            return Ink::Outside;
        }
        let bx = ((p.x / self.bucket) as usize).min(self.nx - 1);
        let by = ((p.y / self.bucket) as usize).min(self.ny - 1);
        let b = by * self.nx + bx;
        let list = &self.index[self.start[b] as usize..self.start[b + 1] as usize];
        for &i in list.iter().rev() {
            if let Some(ink) = self.shapes[i as usize].ink_at(p) {
                return ink;
            }
        }
        Ink::White
    }
}

/// Buckets a small fraction of the shapes' size: most of a sheet is bare, and a query there
/// meets no shape at all; where shapes lie, it meets about the ones that cover it. The grid
/// is bounded (at most ~2^20 buckets and ~2^22 listings) for any valid spec.
fn bucket_side(spec: &ClutterSpec) -> f64 {
    let mut side = (spec.min_side / 2.0)
        .max(spec.max_side / 16.0)
        .max(spec.size[0].max(spec.size[1]) / 1024.0);
    // Listings per shape at most (its bounding circle's box over the bucket side, plus one
    // each way).
    let per_shape = |side: f64| (spec.max_side * std::f64::consts::SQRT_2 / side + 2.0).powi(2);
    while spec.count as f64 * per_shape(side) > (1u64 << 22) as f64 {
        side *= 1.5;
    }
    side
}

impl Placed {
    /// Whether the shape's square (which holds all of its ink) may reach into the bucket
    /// `[x0, x0 + side) × [y0, y0 + side)`: no separating axis among the box's and the
    /// square's, with a margin so rounding at a bucket's edge cannot drop a shape.
    fn overlaps(&self, x0: f64, y0: f64, side: f64) -> bool {
        let pad = side * 1e-6 + self.half * 1e-9;
        let hb = side / 2.0 + pad;
        let d = Point2::new(x0 + side / 2.0, y0 + side / 2.0) - self.center;
        let (c, s) = (self.cos.abs(), self.sin.abs());
        // The square's extent along the sheet's axes, and the box's along the square's.
        let square_on_sheet = self.half * (c + s);
        let box_on_square = hb * (c + s);
        d.x.abs() <= hb + square_on_sheet
            && d.y.abs() <= hb + square_on_sheet
            && (self.cos * d.x + self.sin * d.y).abs() <= self.half + box_on_square
            && (-self.sin * d.x + self.cos * d.y).abs() <= self.half + box_on_square
    }

    fn ink_at(&self, p: Point2<f64>) -> Option<Ink> {
        let d: Vector2<f64> = p - self.center;
        // Outside the bounding circle (radius half·√2, the square's; a hair wider so that
        // rounding never rejects a point the exact tests below accept) nothing is inked:
        // most candidates end here, before the rotation and its divisions.
        if d.norm_squared() > 2.0 * (1.0 + 1e-9) * self.half * self.half {
            return None;
        }
        // Into the shape's frame: x along its length, y across, both in units of `half`.
        let x = (self.cos * d.x + self.sin * d.y) / self.half;
        let y = (-self.sin * d.x + self.cos * d.y) / self.half;
        match &self.shape {
            Shape::Square => (x.abs() < 1.0 && y.abs() < 1.0).then_some(Ink::Black),
            Shape::Bar { aspect } => (x.abs() < 1.0 && y.abs() < *aspect).then_some(Ink::Black),
            Shape::Blob { aspect } => {
                (x * x + (y / aspect) * (y / aspect) < 1.0).then_some(Ink::Black)
            }
            Shape::Framed { m, cells } => {
                if !(x.abs() < 1.0 && y.abs() < 1.0) {
                    return None;
                }
                let n = m + 2;
                let col = (((x + 1.0) / 2.0 * n as f64) as usize).min(n - 1);
                let row = (((1.0 - y) / 2.0 * n as f64) as usize).min(n - 1);
                let inner = (1..=*m).contains(&col) && (1..=*m).contains(&row);
                let white = inner && cells[(row - 1) * m + (col - 1)];
                Some(if white { Ink::White } else { Ink::Black })
            }
        }
    }
}

/// A framed square whose interior no predefined dictionary of its size identifies.
fn framed(rng: &mut Rng, dicts: &[Dictionary]) -> Shape {
    let m = 3 + rng.below(6) as usize;
    let same_size: Vec<&Dictionary> = dicts.iter().filter(|d| d.marker_size() == m).collect();
    for _ in 0..MAX_REDRAWS {
        let cells: Vec<bool> = (0..m * m).map(|_| rng.below(2) == 1).collect();
        let code = bits_to_code(&cells);
        if same_size
            .iter()
            .all(|d| d.identify(code, d.max_correction_bits()).is_none())
        {
            return Shape::Framed { m, cells };
        }
    }
    // Not reached in practice (the densest family, DICT_4X4_1000, covers 6% of the 4x4
    // interiors with its rotations, so 64 misses have odds of 1e-78): a white interior with a
    // black centre cell, still not cell-for-cell a marker of any other size.
    let mut cells = vec![true; m * m];
    cells[(m / 2) * m + m / 2] = false;
    Shape::Framed { m, cells }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(seed: u64) -> ClutterSpec {
        ClutterSpec {
            size: [1.0, 0.8],
            seed,
            count: 60,
            min_side: 0.03,
            max_side: 0.12,
        }
    }

    #[test]
    fn same_seed_same_sheet_and_framed_interiors_are_not_codes() {
        let a = ClutterPaint::new(&spec(5));
        let b = ClutterPaint::new(&spec(5));
        let c = ClutterPaint::new(&spec(6));
        let mut differ = 0;
        let mut black = 0;
        for i in 0..200 {
            for j in 0..160 {
                let p = Point2::new(i as f64 / 200.0, j as f64 / 200.0);
                assert_eq!(a.ink_at(p), b.ink_at(p));
                differ += (a.ink_at(p) != c.ink_at(p)) as usize;
                black += (a.ink_at(p) == Ink::Black) as usize;
            }
        }
        assert!(differ > 1000, "another seed gives another sheet");
        assert!(black > 2000 && black < 30_000, "{black} black of 32000");
        let dicts: Vec<Dictionary> = Dictionary::all_predefined().collect();
        let mut framed_seen = 0;
        for s in &a.shapes {
            if let Shape::Framed { m, cells } = &s.shape {
                framed_seen += 1;
                for d in dicts.iter().filter(|d| d.marker_size() == *m) {
                    assert!(
                        d.identify(bits_to_code(cells), d.max_correction_bits())
                            .is_none()
                    );
                }
            }
        }
        assert!(framed_seen > 5);
        assert_eq!(a.ink_at(Point2::new(-0.1, 0.2)), Ink::Outside);
    }

    /// The ink without buckets: every shape, topmost first.
    fn brute(c: &ClutterPaint, p: Point2<f64>) -> Ink {
        if !(p.x >= 0.0 && p.y >= 0.0 && p.x < c.size[0] && p.y < c.size[1]) {
            return Ink::Outside;
        }
        c.shapes
            .iter()
            .rev()
            .find_map(|s| s.ink_at(p))
            .unwrap_or(Ink::White)
    }

    #[test]
    fn buckets_give_the_answer_of_every_shape() {
        // The sheets of the docking simulator, a dense one, and one whose grid is coarsened
        // by its listing bound.
        let sheets = [
            spec(5),
            ClutterSpec {
                size: [3.0, 1.2],
                seed: 7,
                count: 40,
                min_side: 0.04,
                max_side: 0.25,
            },
            ClutterSpec {
                size: [0.5, 0.32],
                seed: 8,
                count: 14,
                min_side: 0.015,
                max_side: 0.06,
            },
            ClutterSpec {
                size: [0.4, 0.4],
                seed: 9,
                count: 3000,
                min_side: 0.001,
                max_side: 0.08,
            },
            // Over the listing bound at the first bucket side: the grid is coarsened.
            ClutterSpec {
                size: [1.0, 1.0],
                seed: 10,
                count: 8000,
                min_side: 0.001,
                max_side: 0.2,
            },
        ];
        let mut rng = Rng::new(3);
        for sp in &sheets {
            let c = ClutterPaint::new(sp);
            assert!(c.index.len() <= 1 << 22, "{} listings", c.index.len());
            assert!(c.nx * c.ny <= 1 << 21, "{} buckets", c.nx * c.ny);
            let coarsened = c.bucket > (sp.min_side / 2.0).max(sp.max_side / 16.0) * 1.01;
            assert_eq!(coarsened, sp.count == 8000, "{} on {sp:?}", c.bucket);
            let queries = if sp.count > 4000 { 4000 } else { 100_000 };
            let mut inked = 0;
            for k in 0..queries {
                // Some points on a bucket's edges and corners, and on the sheet's.
                let mut p = Point2::new(
                    rng.range(-0.01, sp.size[0] + 0.01),
                    rng.range(-0.01, sp.size[1] + 0.01),
                );
                if k % 4 == 0 {
                    p.x = (p.x / c.bucket).round() * c.bucket;
                }
                if k % 8 == 0 {
                    p.y = (p.y / c.bucket).round() * c.bucket;
                }
                let ink = c.ink_at(p);
                assert_eq!(ink, brute(&c, p), "{p:?} on {sp:?}");
                inked += (ink == Ink::Black) as usize;
            }
            assert!(inked > queries / 50, "{inked} black of {queries} on {sp:?}");
        }
    }

    #[test]
    fn bad_sizes_are_rejected() {
        let mut s = spec(1);
        s.max_side = 0.01;
        assert!(
            s.validate("t")
                .unwrap_err()
                .to_string()
                .contains("t.max_side")
        );
        s.max_side = f64::NAN;
        assert!(s.validate("t").is_err());
    }
}
