//! Image buffers for tagtrail: row-major, tightly packed, 8 bits per channel. Codecs live in
//! `tagtrail-io`; algorithm crates take these types and never touch files.
#![deny(missing_docs)]

/// Overlays: lines, dots and text for annotated pictures.
pub mod draw;

use thiserror::Error;

/// Why a buffer cannot become an image.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum ImageError {
    /// The buffer length does not match `width * height * channels`.
    #[error(
        "buffer of {len} bytes does not hold a {width}x{height} image with {channels} channel(s)"
    )]
    BufferSize {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
        /// Channels per pixel.
        channels: usize,
        /// Length received.
        len: usize,
    },
}

/// An image with `C` interleaved 8-bit channels (1 = gray, 3 = RGB).
#[derive(Clone, PartialEq, Eq)]
pub struct Image<const C: usize> {
    width: usize,
    height: usize,
    data: Vec<u8>,
}

/// 8-bit grayscale image.
pub type GrayImage = Image<1>;
/// 8-bit RGB image.
pub type RgbImage = Image<3>;

impl<const C: usize> std::fmt::Debug for Image<C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Image<{C}>({}x{})", self.width, self.height)
    }
}

impl<const C: usize> Image<C> {
    /// An image filled with one value in every channel.
    pub fn filled(width: usize, height: usize, value: u8) -> Self {
        Image {
            width,
            height,
            data: vec![value; width * height * C],
        }
    }

    /// Wraps a buffer, checking its length.
    pub fn from_vec(width: usize, height: usize, data: Vec<u8>) -> Result<Self, ImageError> {
        if width.checked_mul(height).and_then(|n| n.checked_mul(C)) != Some(data.len()) {
            return Err(ImageError::BufferSize {
                width,
                height,
                channels: C,
                len: data.len(),
            });
        }
        Ok(Image {
            width,
            height,
            data,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The raw interleaved bytes, row-major.
    pub fn as_bytes(&self) -> &[u8] {
        &self.data
    }

    /// Mutable raw bytes.
    pub fn as_bytes_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Gives the buffer back.
    pub fn into_vec(self) -> Vec<u8> {
        self.data
    }

    /// One row of interleaved bytes.
    pub fn row(&self, y: usize) -> &[u8] {
        &self.data[y * self.width * C..(y + 1) * self.width * C]
    }

    /// The channels of pixel `(x, y)`; panics outside the image (use in checked loops).
    pub fn pixel(&self, x: usize, y: usize) -> [u8; C] {
        let i = (y * self.width + x) * C;
        let mut out = [0u8; C];
        out.copy_from_slice(&self.data[i..i + C]);
        out
    }

    /// Sets pixel `(x, y)`.
    pub fn set_pixel(&mut self, x: usize, y: usize, value: [u8; C]) {
        let i = (y * self.width + x) * C;
        self.data[i..i + C].copy_from_slice(&value);
    }
}

impl GrayImage {
    /// Gray value at `(x, y)`.
    #[inline]
    pub fn get(&self, x: usize, y: usize) -> u8 {
        self.data[y * self.width + x]
    }

    /// Bilinear sample at a sub-pixel position (integer = pixel centre), clamped at the border.
    #[inline]
    pub fn sample_bilinear(&self, x: f64, y: f64) -> f64 {
        let (w, h) = (self.width, self.height);
        if w == 0 || h == 0 || !x.is_finite() || !y.is_finite() {
            return 0.0;
        }
        let x = x.clamp(0.0, (w - 1) as f64);
        let y = y.clamp(0.0, (h - 1) as f64);
        // Truncation is the floor here (x, y ≥ 0), without a call to a software floor on
        // baseline x86-64, which has no rounding instruction. The cell starts one short of the
        // last column (row) so that its neighbour exists: on the last pixel the whole weight
        // then falls on it, the same value. One index, no per-pixel multiply.
        let x0 = (x as usize).min(w.saturating_sub(2));
        let y0 = (y as usize).min(h.saturating_sub(2));
        let (dx, dy) = (usize::from(w > 1), if h > 1 { w } else { 0 });
        let fx = x - x0 as f64;
        let fy = y - y0 as f64;
        let i = y0 * w + x0;
        let g = |k: usize| self.data[k] as f64;
        let top = g(i) * (1.0 - fx) + g(i + dx) * fx;
        let bottom = g(i + dy) * (1.0 - fx) + g(i + dy + dx) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// The image binned `b×b` (each pixel the rounded mean of a block; a partial block at the
    /// right or bottom edge is dropped): pixel `(i, j)` sees what pixels `b·i .. b·i + b`
    /// saw, so its centre is at `b·i + (b − 1)/2` in this image. `b = 0` counts as 1.
    pub fn binned(&self, b: usize) -> GrayImage {
        let b = b.max(1);
        let (w, h) = (self.width / b, self.height / b);
        let n = (b * b) as u32;
        let mut data = Vec::with_capacity(w * h);
        let mut sums = vec![0u32; w];
        for j in 0..h {
            sums.iter_mut().for_each(|s| *s = 0);
            for y in j * b..j * b + b {
                let row = &self.row(y)[..w * b];
                for (s, block) in sums.iter_mut().zip(row.chunks_exact(b)) {
                    *s += block.iter().map(|&v| v as u32).sum::<u32>();
                }
            }
            data.extend(sums.iter().map(|&s| ((s + n / 2) / n) as u8));
        }
        Image {
            width: w,
            height: h,
            data,
        }
    }

    /// Gray to RGB by replicating the channel.
    pub fn to_rgb(&self) -> RgbImage {
        let data = self.data.iter().flat_map(|&v| [v, v, v]).collect();
        Image {
            width: self.width,
            height: self.height,
            data,
        }
    }
}

impl RgbImage {
    /// RGB to gray with OpenCV's weights (`0.299 R + 0.587 G + 0.114 B`, rounded), so that
    /// detections on a converted colour image match OpenCV's `cvtColor`.
    pub fn to_gray(&self) -> GrayImage {
        let data = self
            .data
            .chunks_exact(3)
            .map(|p| {
                // Fixed point as in OpenCV (14 fractional bits).
                let v = 4899 * p[0] as u32 + 9617 * p[1] as u32 + 1868 * p[2] as u32;
                ((v + (1 << 13)) >> 14) as u8
            })
            .collect();
        Image {
            width: self.width,
            height: self.height,
            data,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffer_length_is_checked() {
        assert!(GrayImage::from_vec(3, 2, vec![0; 6]).is_ok());
        assert!(matches!(
            RgbImage::from_vec(3, 2, vec![0; 6]),
            Err(ImageError::BufferSize { len: 6, .. })
        ));
        assert!(GrayImage::from_vec(usize::MAX, 2, vec![]).is_err());
    }

    #[test]
    fn binning_averages_blocks_and_drops_partial_ones() {
        // 5x3, binned 2: two columns and one row of blocks.
        let img = GrayImage::from_vec(
            5,
            3,
            vec![0, 10, 20, 30, 99, 1, 3, 200, 201, 99, 7, 7, 7, 7, 7],
        )
        .unwrap();
        let b = img.binned(2);
        assert_eq!((b.width(), b.height()), (2, 1));
        // (0 + 10 + 1 + 3) / 4 = 3.5 rounds up; (20 + 30 + 200 + 201) / 4 = 112.75.
        assert_eq!(b.as_bytes(), &[4, 113]);
        assert_eq!(img.binned(1).as_bytes(), img.as_bytes());
        // (0 + 10 + 20 + 1 + 3 + 200 + 7 + 7 + 7) / 9 = 28.3.
        assert_eq!(img.binned(3).as_bytes(), &[28]);
    }

    #[test]
    fn bilinear_interpolates_between_centres() {
        let img = GrayImage::from_vec(2, 1, vec![0, 100]).unwrap();
        assert_eq!(img.sample_bilinear(0.0, 0.0), 0.0);
        assert_eq!(img.sample_bilinear(0.25, 0.0), 25.0);
        assert_eq!(img.sample_bilinear(5.0, 0.0), 100.0);
        assert_eq!(img.sample_bilinear(f64::NAN, 0.0), 0.0);
    }

    #[test]
    fn gray_conversion_matches_opencv_weights() {
        let img = RgbImage::from_vec(3, 1, vec![255, 0, 0, 0, 255, 0, 0, 0, 255]).unwrap();
        // cv2.cvtColor gives 76, 150, 29 for pure R, G, B.
        assert_eq!(img.to_gray().as_bytes(), &[76, 150, 29]);
    }
}
