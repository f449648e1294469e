//! Decoded pictures to gray images: the luma plane, copied without its row padding and, for
//! video-range streams, stretched from 16..235 to 0..255.
//!
//! Why stretch: OpenCV (through ffmpeg) converts video-range YUV to full-range BGR, so
//! `cvtColor(frame, COLOR_BGR2GRAY)` of a phone video is about `(Y - 16) * 255 / 219`. Doing the
//! same here keeps tagtrail's frames within rounding of the frames OpenCV users see.

use openh264::formats::YUVSource;
use tagtrail_image::GrayImage;

/// How luma values map to gray.
#[derive(Debug, Clone)]
pub(crate) struct LumaMap {
    /// Video range (16..235), stretched; else used unchanged.
    stretch: bool,
}

/// One row of video-range luma stretched to 0..255, appended to `out`: `round((y - 16) *
/// 255 / 219)` clamped, as a multiply and shift (equal to the rounded division for every byte;
/// see the test) so that the loop vectorises. A table lookup per byte was a tenth of the
/// whole pipeline's time on 1080p video.
pub(crate) fn stretch_video_range(row: &[u8], out: &mut Vec<u8>) {
    out.extend(
        row.iter()
            .map(|&v| (((v as i32 - 16) * 2385 + 986) >> 11).clamp(0, 255) as u8),
    );
}

impl LumaMap {
    /// The identity for full-range streams, the 16..235 stretch otherwise.
    pub(crate) fn new(full_range: bool) -> Self {
        LumaMap {
            stretch: !full_range,
        }
    }

    /// Whether luma is used unchanged.
    pub(crate) fn is_identity(&self) -> bool {
        !self.stretch
    }

    /// Copies the luma plane of a decoded picture into a gray image. `None` if the decoder's
    /// buffer is smaller than its own dimensions say (never seen, but not trusted blindly).
    pub(crate) fn to_gray(&self, yuv: &impl YUVSource) -> Option<GrayImage> {
        let (w, h) = yuv.dimensions();
        let stride = yuv.strides().0;
        let y = yuv.y();
        if w == 0 || h == 0 || stride < w || y.len() < (h - 1) * stride + w {
            return None;
        }
        let mut data = Vec::with_capacity(w * h);
        for row in y.chunks(stride).take(h) {
            let row = &row[..w];
            if self.stretch {
                stretch_video_range(row, &mut data);
            } else {
                data.extend_from_slice(row);
            }
        }
        GrayImage::from_vec(w, h, data).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn video_range_is_stretched() {
        let all: Vec<u8> = (0..=255).collect();
        let mut t = vec![];
        stretch_video_range(&all, &mut t);
        assert_eq!((t[0], t[16], t[126], t[235], t[255]), (0, 0, 128, 255, 255));
        // The multiply and shift is the rounded division, for every byte.
        for (y, &g) in t.iter().enumerate() {
            let want = ((y as f64 - 16.0) * 255.0 / 219.0)
                .round()
                .clamp(0.0, 255.0) as u8;
            assert_eq!(g, want, "luma {y}");
        }
        assert!(LumaMap::new(true).is_identity());
        assert!(!LumaMap::new(false).is_identity());
    }
}
