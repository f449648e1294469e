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
    table: Option<[u8; 256]>,
}

impl LumaMap {
    /// The identity for full-range streams, the 16..235 stretch otherwise.
    pub(crate) fn new(full_range: bool) -> Self {
        if full_range {
            return LumaMap { table: None };
        }
        let mut table = [0u8; 256];
        for (y, out) in table.iter_mut().enumerate() {
            let v = ((y as f64 - 16.0) * 255.0 / 219.0).round();
            *out = v.clamp(0.0, 255.0) as u8;
        }
        LumaMap { table: Some(table) }
    }

    /// Whether luma is used unchanged.
    pub(crate) fn is_identity(&self) -> bool {
        self.table.is_none()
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
            match &self.table {
                None => data.extend_from_slice(row),
                Some(t) => data.extend(row.iter().map(|&v| t[v as usize])),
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
        let m = LumaMap::new(false);
        let t = m.table.unwrap();
        assert_eq!((t[0], t[16], t[126], t[235], t[255]), (0, 0, 128, 255, 255));
        assert!(LumaMap::new(true).is_identity());
    }
}
