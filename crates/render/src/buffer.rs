//! A floating-point image: the renderer's working buffer between the rasteriser, the lighting
//! and the degradations, kept in `f32` so that rounding happens once, at the 8-bit output.

use rayon::prelude::*;
use tagtrail_image::GrayImage;

/// A one-channel `f32` image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct FloatImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width · height` values, row-major.
    pub data: Vec<f32>,
}

impl FloatImage {
    /// An image of one value.
    pub fn filled(width: usize, height: usize, value: f32) -> Self {
        FloatImage {
            width,
            height,
            data: vec![value; width * height],
        }
    }

    /// Value at `(x, y)`; panics outside (use in checked loops).
    #[inline]
    pub fn get(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }

    /// Rounds to 8 bits, clamping to `0..=255`.
    pub fn to_gray(&self) -> GrayImage {
        let data = self
            .data
            .iter()
            .map(|&v| v.round().clamp(0.0, 255.0) as u8)
            .collect();
        GrayImage::from_vec(self.width, self.height, data).expect("length is width·height")
    }

    /// As [`to_gray`](Self::to_gray) with halves rounded up by `floor(v + ½)` (a truncating
    /// cast, not a call to `roundf`): the same but for values within an f32 rounding of a
    /// half.
    pub fn to_gray_fast(&self) -> GrayImage {
        let data = self
            .data
            .iter()
            .map(|&v| (v + 0.5).clamp(0.0, 255.0) as u8)
            .collect();
        GrayImage::from_vec(self.width, self.height, data).expect("length is width·height")
    }

    /// From an 8-bit image.
    pub fn from_gray(img: &GrayImage) -> Self {
        FloatImage {
            width: img.width(),
            height: img.height(),
            data: img.as_bytes().iter().map(|&v| v as f32).collect(),
        }
    }
}

/// Runs `f(y, row)` on every row of `buf` (rows of `width` items), on the rayon pool when
/// `parallel`, and adds up what the rows return.
pub(crate) fn for_rows<T, R, F>(buf: &mut [T], width: usize, parallel: bool, f: F) -> R
where
    T: Send,
    R: Send + Default + std::ops::Add<Output = R>,
    F: Fn(usize, &mut [T]) -> R + Sync,
{
    if width == 0 {
        return R::default();
    }
    if parallel {
        buf.par_chunks_mut(width)
            .enumerate()
            .map(|(y, row)| f(y, row))
            .reduce(R::default, |a, b| a + b)
    } else {
        buf.chunks_mut(width)
            .enumerate()
            .fold(R::default(), |acc, (y, row)| acc + f(y, row))
    }
}

/// Runs `f(y, row)` on every row of `buf`, as [`for_rows`] without a result.
pub(crate) fn each_row<T, F>(buf: &mut [T], width: usize, parallel: bool, f: F)
where
    T: Send,
    F: Fn(usize, &mut [T]) + Sync,
{
    for_rows(buf, width, parallel, |y, row| {
        f(y, row);
        0u64
    });
}
