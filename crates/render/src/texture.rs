//! Textures prepared for point queries: what is printed at a point of a plane, as a class
//! (black ink, white paper, a solid gray, a continuous image) that the rasteriser compares
//! between samples to find edges, and the reflectance of that class.

use std::collections::BTreeMap;
use std::sync::Arc;

use nalgebra::{Point2, Vector2};
use tagtrail_image::GrayImage;
use tagtrail_markers::paint::{Ink, LayoutPaint};
use tagtrail_markers::{Dictionary, Layout, marker_cells};

use crate::clutter::ClutterPaint;
use crate::error::RenderError;
use crate::mipmap::MipMap;
use crate::scene::{LayoutSource, Texture};

/// Images an [`Texture::Image`] may name, keyed by its `source`. The render crate never
/// reads files: the caller loads the images (the CLI with `tagtrail_io`).
#[derive(Debug, Clone, Default)]
pub struct Assets {
    images: BTreeMap<String, Arc<GrayImage>>,
}

impl Assets {
    /// No images.
    pub fn new() -> Self {
        Assets::default()
    }

    /// Adds (or replaces) the image a texture's `source` names.
    pub fn insert(&mut self, source: impl Into<String>, image: Arc<GrayImage>) {
        self.images.insert(source.into(), image);
    }

    /// The image for `source`.
    pub fn get(&self, source: &str) -> Option<&Arc<GrayImage>> {
        self.images.get(source)
    }
}

/// What a sample sees, compared between samples to decide where to supersample.
pub(crate) mod class {
    /// No plane: the background.
    pub const BACKGROUND: u8 = 0;
    /// Black ink.
    pub const BLACK: u8 = 1;
    /// White paper (also a marker's quiet zone).
    pub const WHITE: u8 = 2;
    /// A solid-gray plane.
    pub const SOLID: u8 = 3;
    /// An image: continuous values, filtered per pixel.
    pub const IMAGE: u8 = 4;
    /// The back of any plane: blank paper.
    pub const BACK: u8 = 5;
    /// Number of classes.
    pub const COUNT: usize = 6;
}

/// A texture ready for queries, in its plane's frame (metres).
#[derive(Debug, Clone)]
pub(crate) enum Prepared {
    Marker {
        cells: Vec<bool>,
        cells_per_side: usize,
        half: f64,
        extent: f64,
    },
    Layout(Box<LayoutPaint>),
    Image {
        mip: Box<MipMap>,
        size: [f64; 2],
    },
    Solid {
        size: [f64; 2],
    },
    Clutter(Box<ClutterPaint>),
}

/// The markers a plane carries, for the truth: marker frame poses in the plane frame.
#[derive(Debug, Clone)]
pub(crate) struct PlaneMarkers {
    pub dictionary: String,
    pub layout: Option<Layout>,
    /// `(id, side, centre, angle)` in the plane frame.
    pub markers: Vec<(usize, f64, Point2<f64>, f64)>,
}

impl Prepared {
    /// Prepares `texture`; `at` names the plane in messages.
    pub fn new(
        texture: &Texture,
        assets: &Assets,
        at: &str,
    ) -> Result<(Self, Option<PlaneMarkers>), RenderError> {
        Ok(match texture {
            Texture::Marker(m) => {
                let dict = Dictionary::predefined(&m.dictionary)?;
                let cells = marker_cells(&dict, m.id, m.border_bits)?;
                let markers = PlaneMarkers {
                    dictionary: dict.name().to_string(),
                    layout: None,
                    markers: vec![(m.id, m.side, Point2::origin(), 0.0)],
                };
                (
                    Prepared::Marker {
                        cells,
                        cells_per_side: dict.marker_size() + 2 * m.border_bits,
                        half: m.side / 2.0,
                        extent: m.side / 2.0 + m.margin,
                    },
                    Some(markers),
                )
            }
            Texture::Layout { layout } => {
                let (layout, dict) = resolve_layout(layout)?;
                let paint = LayoutPaint::new(&layout, &dict)?;
                let markers = layout_markers(layout, &dict);
                (Prepared::Layout(Box::new(paint)), Some(markers))
            }
            Texture::Image {
                source,
                size,
                markers,
            } => {
                let image = assets
                    .get(source)
                    .ok_or_else(|| RenderError::MissingImage {
                        plane: at.to_string(),
                        source_name: source.clone(),
                    })?;
                if image.width() == 0 || image.height() == 0 {
                    return Err(RenderError::invalid(
                        format!("{at}.texture.source"),
                        "an image of at least 1x1 pixel",
                        format!("{}x{}", image.width(), image.height()),
                    ));
                }
                let markers = match markers {
                    Some(l) => {
                        let (layout, dict) = resolve_layout(l)?;
                        Some(layout_markers(layout, &dict))
                    }
                    None => None,
                };
                (
                    Prepared::Image {
                        mip: Box::new(MipMap::new(image.clone())),
                        size: *size,
                    },
                    markers,
                )
            }
            Texture::Solid { size, .. } => (Prepared::Solid { size: *size }, None),
            Texture::Clutter(spec) => (Prepared::Clutter(Box::new(ClutterPaint::new(spec))), None),
        })
    }

    /// The plane's extent `[x0, y0, x1, y1]` in its frame.
    pub fn bounds(&self) -> [f64; 4] {
        match self {
            Prepared::Marker { extent, .. } => [-extent, -extent, *extent, *extent],
            Prepared::Layout(p) => [0.0, 0.0, p.size()[0], p.size()[1]],
            Prepared::Image { size, .. } | Prepared::Solid { size } => [0.0, 0.0, size[0], size[1]],
            Prepared::Clutter(c) => {
                let s = c.size();
                [0.0, 0.0, s[0], s[1]]
            }
        }
    }

    /// Whether this is an image texture (its texels are shaded, not classed).
    pub fn has_image(&self) -> bool {
        matches!(self, Prepared::Image { .. })
    }

    /// The class at `p` on the front face (`p` inside [`bounds`](Self::bounds)).
    #[inline]
    pub fn class_at(&self, p: Point2<f64>) -> u8 {
        let ink = |ink: Ink| match ink {
            Ink::Black => class::BLACK,
            // Inside the bounds a sheet is paper; `Outside` only occurs on the far edge
            // of the half-open sheet, a set of measure zero.
            Ink::White | Ink::Outside => class::WHITE,
        };
        match self {
            Prepared::Marker {
                cells,
                cells_per_side,
                half,
                ..
            } => {
                let h = *half;
                if p.x < -h || p.x >= h || p.y <= -h || p.y > h {
                    return class::WHITE;
                }
                let n = *cells_per_side;
                let col = (((p.x + h) / (2.0 * h) * n as f64) as usize).min(n - 1);
                let row = (((h - p.y) / (2.0 * h) * n as f64) as usize).min(n - 1);
                if cells[row * n + col] {
                    class::WHITE
                } else {
                    class::BLACK
                }
            }
            Prepared::Layout(paint) => ink(paint.ink_at(p)),
            Prepared::Clutter(c) => ink(c.ink_at(p)),
            Prepared::Image { .. } => class::IMAGE,
            Prepared::Solid { .. } => class::SOLID,
        }
    }

    /// For an image texture: plane point (metres) to level-0 texel coordinates.
    #[inline]
    pub fn to_texel(&self, p: Point2<f64>) -> Option<Point2<f64>> {
        match self {
            Prepared::Image { mip, size } => {
                let (w, h) = mip.size();
                Some(Point2::new(
                    p.x / size[0] * w as f64 - 0.5,
                    (size[1] - p.y) / size[1] * h as f64 - 0.5,
                ))
            }
            _ => None,
        }
    }

    /// For an image texture: the mean texel (0..1) over a footprint in texel coordinates.
    #[inline]
    pub fn image_value(&self, centre: Point2<f64>, du: Vector2<f64>, dv: Vector2<f64>) -> f64 {
        match self {
            Prepared::Image { mip, .. } => mip.filtered(centre, du, dv) / 255.0,
            _ => 0.0,
        }
    }
}

fn resolve_layout(source: &LayoutSource) -> Result<(Layout, Dictionary), RenderError> {
    let layout = source.resolve()?;
    let dict = Dictionary::predefined(&layout.dictionary)?;
    Ok((layout, dict))
}

fn layout_markers(layout: Layout, dict: &Dictionary) -> PlaneMarkers {
    let markers = layout
        .placed_markers()
        .into_iter()
        .map(|m| (m.id, m.side, m.center, m.angle))
        .collect();
    PlaneMarkers {
        dictionary: dict.name().to_string(),
        layout: Some(layout),
        markers,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::MarkerTexture;

    #[test]
    fn marker_cells_and_quiet_zone() {
        let t = Texture::Marker(MarkerTexture {
            dictionary: "DICT_4X4_50".into(),
            id: 0,
            side: 0.6,
            border_bits: 1,
            margin: 0.1,
        });
        let (p, m) = Prepared::new(&t, &Assets::new(), "p").unwrap();
        assert_eq!(p.bounds(), [-0.4, -0.4, 0.4, 0.4]);
        assert_eq!(m.unwrap().markers.len(), 1);
        // Border cell, then the quiet zone.
        assert_eq!(p.class_at(Point2::new(-0.29, 0.0)), class::BLACK);
        assert_eq!(p.class_at(Point2::new(-0.31, 0.0)), class::WHITE);
        let bits = Dictionary::predefined("DICT_4X4_50")
            .unwrap()
            .bits(0)
            .unwrap();
        // Inner cell (row 0, col 0) centre: x = -0.3 + 1.5·0.1, y = 0.3 - 1.5·0.1.
        let want = if bits[0] { class::WHITE } else { class::BLACK };
        assert_eq!(p.class_at(Point2::new(-0.15, 0.15)), want);
    }

    #[test]
    fn missing_and_empty_images_are_errors() {
        let t = Texture::Image {
            source: "art.png".into(),
            size: [1.0, 1.0],
            markers: None,
        };
        let e = Prepared::new(&t, &Assets::new(), "planes[3]").unwrap_err();
        assert!(e.to_string().contains("planes[3]") && e.to_string().contains("art.png"));
        let mut a = Assets::new();
        a.insert("art.png", Arc::new(GrayImage::filled(0, 0, 0)));
        assert!(Prepared::new(&t, &a, "p").is_err());
        let bad_id = Texture::Marker(MarkerTexture {
            dictionary: "DICT_4X4_50".into(),
            id: 50,
            side: 0.1,
            border_bits: 1,
            margin: 0.0,
        });
        assert!(Prepared::new(&bad_id, &a, "p").is_err());
    }
}
