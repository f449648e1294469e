//! Raster images of an artwork at a given resolution. Each pixel is the paper's share of its
//! area, estimated on an `s×s` grid of sample points of the exact artwork (`LayoutPaint`),
//! so edges anti-alias as a scanner would see them. Where pixels and marker cells line up
//! (an integer number of pixels per cell from the marker's corner) every pixel is pure black
//! or white, and a single marker equals OpenCV's `generateImageMarker` image exactly.
//!
//! Most pixels of a print are plain paper or plain black: only the pixels that an edge of the
//! artwork passes through (found from its vector shapes, see `edges`) are supersampled; the
//! others take the colour at their centre, which is the colour of the whole pixel.
//!
//! Cut marks and check bars are drawn; text is not (no font rasteriser), so captions exist
//! only in SVG and PDF.

use tagtrail_geometry::nalgebra::{Point2, Vector2};
use tagtrail_image::GrayImage;
use tagtrail_markers::paint::{Ink, LayoutPaint};

use crate::PrintError;
use crate::artwork::{Annotation, Artwork, DASH};
use crate::edges::{Grid, edge_mask};
use crate::scene::Scene;
use crate::units::M_PER_INCH;

/// Largest image made, megapixels (a 200 Mpx gray image is 200 MB).
pub const MAX_MEGAPIXELS: usize = 200;

/// Resolution and anti-aliasing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterOptions {
    /// Pixels per inch.
    pub dpi: f64,
    /// Samples per pixel along each axis (1 = point sampling at pixel centres); 1..=16.
    pub supersample: usize,
}

impl Default for RasterOptions {
    /// 300 dpi, 4×4 samples per pixel (17 gray levels on edges).
    fn default() -> Self {
        RasterOptions {
            dpi: 300.0,
            supersample: 4,
        }
    }
}

/// Image size in pixels of a page of `size` metres at `dpi`: the nearest whole number of
/// pixels of exactly `25.4/dpi` mm (the last column and row may end up to half a pixel past
/// or short of the page).
pub fn raster_size(size: [f64; 2], dpi: f64) -> (usize, usize) {
    let px = |m: f64| ((m / M_PER_INCH * dpi).round() as usize).max(1);
    (px(size[0]), px(size[1]))
}

/// A line annotation prepared for point queries.
struct Mark {
    from: Point2<f64>,
    dir: Vector2<f64>,
    len: f64,
    half_width: f64,
    dashed: bool,
    /// Bounding box `[x0, y0, x1, y1]`, metres.
    bbox: [f64; 4],
}

impl Mark {
    fn covers(&self, p: Point2<f64>) -> bool {
        let d = p - self.from;
        let along = d.dot(&self.dir);
        let across = (d - self.dir * along).norm();
        let on_dash = !self.dashed || along.rem_euclid(2.0 * DASH) < DASH;
        across <= self.half_width && (0.0..=self.len).contains(&along) && on_dash
    }
}

fn marks(art: &Artwork) -> Vec<Mark> {
    art.annotations()
        .iter()
        .filter_map(|a| match a {
            Annotation::Line {
                from,
                to,
                width,
                dashed,
            } => {
                let from = Point2::new(from[0], from[1]);
                let v = Point2::new(to[0], to[1]) - from;
                let len = v.norm();
                let r = width / 2.0;
                (len > 0.0).then(|| Mark {
                    from,
                    dir: v / len,
                    len,
                    half_width: r,
                    dashed: *dashed,
                    bbox: [
                        from[0].min(to[0]) - r,
                        from[1].min(to[1]) - r,
                        from[0].max(to[0]) + r,
                        from[1].max(to[1]) + r,
                    ],
                })
            }
            Annotation::Text { .. } => None,
        })
        .collect()
}

/// The artwork as an 8-bit gray image (255 = paper), row 0 at the top of the page.
pub fn rasterize(art: &Artwork, opts: &RasterOptions) -> Result<GrayImage, PrintError> {
    if !(opts.dpi.is_finite() && opts.dpi > 0.0) {
        return Err(PrintError::invalid("dpi", "finite and > 0", opts.dpi));
    }
    if !(1..=16).contains(&opts.supersample) {
        return Err(PrintError::invalid(
            "supersample",
            "between 1 and 16",
            opts.supersample,
        ));
    }
    let (w, h) = raster_size(art.size(), opts.dpi);
    if w.saturating_mul(h) > MAX_MEGAPIXELS * 1_000_000 {
        return Err(PrintError::TooManyPixels {
            width: w,
            height: h,
            limit: MAX_MEGAPIXELS,
        });
    }
    let paint = art.paint()?;
    let marks = marks(art);
    let pitch = M_PER_INCH / opts.dpi;
    let top = art.size()[1];
    // The marks that reach each pixel row, so a pixel tests only the few near it.
    let row_marks: Vec<Vec<&Mark>> = (0..h)
        .map(|j| {
            let (y0, y1) = (top - (j + 1) as f64 * pitch, top - j as f64 * pitch);
            marks
                .iter()
                .filter(|m| m.bbox[1] <= y1 && m.bbox[3] >= y0)
                .collect()
        })
        .collect();
    let edges = edge_mask(&Scene::new(art)?, Grid { w, h, pitch, top });
    let mut data = vec![255u8; w * h];
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(h);
    let rows_per = h.div_ceil(threads);
    std::thread::scope(|s| {
        for (k, chunk) in data.chunks_mut(rows_per * w).enumerate() {
            let (paint, row_marks, edges) = (&paint, &row_marks, &edges);
            s.spawn(move || {
                let mut near: Vec<&Mark> = Vec::new();
                for (dy, row) in chunk.chunks_mut(w).enumerate() {
                    let j = k * rows_per + dy;
                    for (i, px) in row.iter_mut().enumerate() {
                        let x0 = i as f64 * pitch;
                        if !edges[j * w + i] {
                            let centre =
                                Point2::new(x0 + pitch / 2.0, top - (j as f64 + 0.5) * pitch);
                            *px = if paint.ink_at(centre) == Ink::Black {
                                0
                            } else {
                                255
                            };
                            continue;
                        }
                        near.clear();
                        near.extend(
                            row_marks[j]
                                .iter()
                                .filter(|m| m.bbox[0] <= x0 + pitch && m.bbox[2] >= x0),
                        );
                        *px = pixel(paint, &near, i, j, pitch, top, opts.supersample);
                    }
                }
            });
        }
    });
    Ok(GrayImage::from_vec(w, h, data).expect("buffer is w·h"))
}

fn pixel(
    paint: &LayoutPaint,
    marks: &[&Mark],
    i: usize,
    j: usize,
    pitch: f64,
    top: f64,
    s: usize,
) -> u8 {
    let mut white = 0usize;
    for b in 0..s {
        // Sample rows from the pixel's top edge down; the layout's y runs up.
        let y = top - (j as f64 + (b as f64 + 0.5) / s as f64) * pitch;
        for a in 0..s {
            let x = (i as f64 + (a as f64 + 0.5) / s as f64) * pitch;
            let p = Point2::new(x, y);
            let paper = paint.ink_at(p) != Ink::Black && !marks.iter().any(|m| m.covers(p));
            white += paper as usize;
        }
    }
    let n = s * s;
    ((255 * white + n / 2) / n) as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    use tagtrail_markers::layout::{Layout, MarkerPlacement};
    use tagtrail_markers::{Dictionary, builtin};

    /// Every pixel supersampled, no shortcut: what `rasterize` must equal.
    fn brute_force(art: &Artwork, dpi: f64, s: usize) -> Vec<u8> {
        let (w, h) = raster_size(art.size(), dpi);
        let paint = art.paint().unwrap();
        let marks = marks(art);
        let all: Vec<&Mark> = marks.iter().collect();
        let pitch = M_PER_INCH / dpi;
        let mut out = Vec::with_capacity(w * h);
        let top = art.size()[1];
        for j in 0..h {
            for i in 0..w {
                // Marks whose box reaches the pixel (the others cannot cover a sample of it).
                let (x0, y1) = (i as f64 * pitch, top - j as f64 * pitch);
                let near: Vec<&Mark> = all
                    .iter()
                    .copied()
                    .filter(|m| m.bbox[0] <= x0 + pitch && m.bbox[2] >= x0)
                    .filter(|m| m.bbox[1] <= y1 && m.bbox[3] >= y1 - pitch)
                    .collect();
                out.push(pixel(&paint, &near, i, j, pitch, top, s));
            }
        }
        out
    }

    #[test]
    fn skipping_uniform_pixels_changes_no_pixel() {
        // The arena (turned markers, arcs), a sheet with cut marks, and markers turned by odd
        // angles with a white gap narrower than a pixel between them.
        let arena = {
            let l = builtin::builtin_arena();
            let d = Dictionary::predefined(&l.dictionary).unwrap();
            Artwork::new(l, d).unwrap()
        };
        let d = Dictionary::predefined("DICT_4X4_50").unwrap();
        let sheet = crate::marker_sheets(
            &d,
            &crate::SheetSpec {
                first_id: 0,
                count: Some(4),
                side: 0.03,
                border_bits: 1,
                quiet: None,
                gap: 0.008,
                margin: 0.01,
                paper: crate::Paper::by_name("A4").unwrap(),
                caption: true,
            },
        )
        .unwrap()
        .remove(0);
        let place = |id, x: f64, angle| MarkerPlacement {
            id,
            side: 0.02,
            center: [x, 0.015],
            angle,
        };
        let odd = Artwork::new(
            Layout {
                name: "odd".into(),
                dictionary: d.name().into(),
                size: [0.06, 0.03],
                border_bits: 1,
                // 0.1 mm apart: a fifth of a pixel at 50 dpi; the turned one runs off the
                // page, which at 333 dpi ends inside the last column of pixels.
                markers: vec![
                    place(0, 0.0149, 0.0),
                    place(1, 0.0350, 0.0),
                    place(2, 0.05, 0.3),
                ],
                grids: vec![],
                charuco: None,
                track: None,
                robot: None,
            },
            d.clone(),
        )
        .unwrap();
        for (art, dpi) in [(&arena, 8.0), (&sheet, 30.0), (&odd, 50.0), (&odd, 333.0)] {
            let fast = rasterize(
                art,
                &RasterOptions {
                    dpi,
                    supersample: 3,
                },
            )
            .unwrap();
            let want = brute_force(art, dpi, 3);
            let w = fast.width();
            let off: Vec<(usize, usize, u8, u8)> = (fast.as_bytes().iter().zip(&want).enumerate())
                .filter(|(_, (a, b))| a != b)
                .map(|(k, (a, b))| (k % w, k / w, *a, *b))
                .collect();
            assert!(
                off.is_empty(),
                "{} at {dpi} dpi: {} pixels differ, e.g. {:?}",
                art.layout().name,
                off.len(),
                &off[..off.len().min(5)]
            );
        }
    }
}
