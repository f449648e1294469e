//! FFmpeg's decoded pictures to gray images: the luma component of any YUV or gray pixel
//! format (planar, semi-planar like NV12/P010, packed like YUYV; 8 to 16 bits), mapped to 8-bit
//! full range with the same rule as the default decoder (`luma.rs`): video range 16..235
//! (scaled by the bit depth) is stretched to 0..255.
//!
//! Why not swscale: taking the luma plane is all a gray frame needs, and doing it from the
//! pixel-format descriptor covers every format a phone codec outputs, including 10-bit HEVC.

use ffmpeg_next::ffi;
use ffmpeg_next::format::Pixel;
use tagtrail_image::GrayImage;

/// Where the luma samples of a pixel format are and how to turn them into gray.
#[derive(Debug, Clone)]
pub(crate) struct LumaLayout {
    /// Plane holding luma.
    plane: usize,
    /// Bytes between horizontally adjacent luma samples (1 or 2 planar, 2 or 4 packed).
    step: usize,
    /// Bytes before the first pixel's luma in each row.
    offset: usize,
    /// Low bits to drop after reading a 16-bit word (P010 keeps its 10 bits high).
    shift: u32,
    /// Bits per luma sample.
    depth: u32,
    /// 16-bit words are big-endian.
    big_endian: bool,
    /// Luma value (masked to `depth` bits) to gray.
    table: Vec<u8>,
    /// The luma range is full (else video range, 16..235 for 8 bits).
    full_range: bool,
}

impl LumaLayout {
    /// The layout of `format` and the gray mapping for `full_range`, or why the format has no
    /// usable luma (RGB, palette, Bayer, float and bitstream formats).
    pub(crate) fn new(format: Pixel, full_range: bool) -> Result<Self, String> {
        let name = format.descriptor().map_or("unknown", |d| d.name());
        let desc = format
            .descriptor()
            .ok_or_else(|| format!("pixel format {format:?} has no descriptor"))?;
        // SAFETY: the pointer comes from av_pix_fmt_desc_get, which returns static data.
        let d = unsafe { &*desc.as_ptr() };
        let unsupported = (ffi::AV_PIX_FMT_FLAG_RGB
            | ffi::AV_PIX_FMT_FLAG_PAL
            | ffi::AV_PIX_FMT_FLAG_BITSTREAM
            | ffi::AV_PIX_FMT_FLAG_HWACCEL
            | ffi::AV_PIX_FMT_FLAG_BAYER
            | ffi::AV_PIX_FMT_FLAG_FLOAT) as u64;
        let c = d.comp[0];
        let depth = c.depth as u32;
        if d.flags & unsupported != 0 || !(1..=16).contains(&depth) {
            return Err(format!(
                "pixel format {name} is not YUV or gray; only YUV and gray video is supported"
            ));
        }
        let bytes = if depth > 8 { 2 } else { 1 };
        if c.step < bytes
            || c.offset < 0
            || c.shift < 0
            || c.shift as u32 + depth > 8 * bytes as u32
        {
            return Err(format!("pixel format {name} has an unexpected luma layout"));
        }
        Ok(LumaLayout {
            plane: c.plane as usize,
            step: c.step as usize,
            offset: c.offset as usize,
            shift: c.shift as u32,
            depth,
            big_endian: d.flags & ffi::AV_PIX_FMT_FLAG_BE as u64 != 0,
            table: gray_table(depth, full_range),
            full_range,
        })
    }

    /// Whether the stream's range is treated as full when the decoder does not say: formats
    /// with one or two components (gray, gray + alpha) and the `yuvj` formats are full range.
    pub(crate) fn default_full_range(format: Pixel) -> bool {
        let gray = format.descriptor().is_some_and(|d| d.nb_components() <= 2);
        gray || matches!(
            format,
            Pixel::YUVJ420P | Pixel::YUVJ422P | Pixel::YUVJ444P | Pixel::YUVJ440P | Pixel::YUVJ411P
        )
    }

    /// The plane that holds luma.
    pub(crate) fn plane(&self) -> usize {
        self.plane
    }

    /// Copies luma out of a plane (`stride` bytes per row) into a `width` x `height` gray
    /// image. `None` if the plane is smaller than the size says.
    pub(crate) fn to_gray(
        &self,
        data: &[u8],
        stride: usize,
        width: usize,
        height: usize,
    ) -> Option<GrayImage> {
        let bytes = if self.depth > 8 { 2 } else { 1 };
        let row_len = self.offset + (width.checked_sub(1)?) * self.step + bytes;
        if height == 0 || stride < row_len || data.len() < (height - 1) * stride + row_len {
            return None;
        }
        let mask = (1u32 << self.depth) - 1;
        let mut out = Vec::with_capacity(width * height);
        // Planar 8-bit luma (what H.264 decodes to): copied, or stretched by the default
        // decoder's vectorised loop rather than a lookup per byte.
        let planar8 = bytes == 1 && self.step == 1 && self.shift == 0 && self.depth == 8;
        for y in 0..height {
            let row = &data[y * stride + self.offset..y * stride + row_len];
            if planar8 && self.full_range {
                out.extend_from_slice(row);
                continue;
            }
            if planar8 {
                crate::luma::stretch_video_range(row, &mut out);
                continue;
            }
            out.extend(row.chunks(self.step).take(width).map(|s| {
                let word = match (bytes, self.big_endian) {
                    (1, _) => s[0] as u32,
                    (_, false) => u16::from_le_bytes([s[0], s[1]]) as u32,
                    (_, true) => u16::from_be_bytes([s[0], s[1]]) as u32,
                };
                self.table[((word >> self.shift) & mask) as usize]
            }));
        }
        GrayImage::from_vec(width, height, out).ok()
    }
}

/// Luma of `depth` bits to 8-bit gray: full range scales `0..2^depth-1` to 0..255, video range
/// stretches `16..235` (times `2^(depth-8)`) to 0..255 as `luma.rs` does for 8 bits.
fn gray_table(depth: u32, full_range: bool) -> Vec<u8> {
    let max = ((1u32 << depth) - 1) as f64;
    let scale = 2f64.powi(depth as i32 - 8);
    (0..1u32 << depth)
        .map(|v| {
            let g = if full_range {
                v as f64 * 255.0 / max
            } else {
                (v as f64 - 16.0 * scale) * 255.0 / (219.0 * scale)
            };
            g.round().clamp(0.0, 255.0) as u8
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eight_bit_tables_match_the_default_decoder() {
        let full = gray_table(8, true);
        assert!(full.iter().enumerate().all(|(i, &g)| g as usize == i));
        let video = gray_table(8, false);
        assert_eq!(
            (video[0], video[16], video[126], video[235], video[255]),
            (0, 0, 128, 255, 255)
        );
        let ten = gray_table(10, false);
        assert_eq!((ten[64], ten[504], ten[940]), (0, 128, 255));
    }

    #[test]
    fn packed_and_high_bit_depth_layouts() {
        // YUYV: luma at even bytes.
        let yuyv = LumaLayout::new(Pixel::YUYV422, true).unwrap();
        let data = [10u8, 200, 20, 201, 30, 202, 40, 203];
        let img = yuyv.to_gray(&data, 8, 4, 1).unwrap();
        assert_eq!(img.as_bytes(), &[10, 20, 30, 40]);
        // UYVY: luma at odd bytes.
        let uyvy = LumaLayout::new(Pixel::UYVY422, true).unwrap();
        assert_eq!(
            uyvy.to_gray(&data, 8, 4, 1).unwrap().as_bytes(),
            &[200, 201, 202, 203]
        );
        // 10-bit little-endian planar, full range: 1023 -> 255, 512 -> 128.
        let p10 = LumaLayout::new(Pixel::YUV420P10LE, true).unwrap();
        let words: Vec<u8> = [0u16, 512, 1023, 0]
            .iter()
            .flat_map(|w| w.to_le_bytes())
            .collect();
        let img = p10.to_gray(&words, 4, 2, 2).unwrap();
        assert_eq!(img.as_bytes(), &[0, 128, 255, 0]);
        // P010: 10 bits in the high bits of each word.
        let p010 = LumaLayout::new(Pixel::P010LE, true).unwrap();
        let words: Vec<u8> = [1023u16 << 6, 512 << 6]
            .iter()
            .flat_map(|w| w.to_le_bytes())
            .collect();
        assert_eq!(
            p010.to_gray(&words, 4, 2, 1).unwrap().as_bytes(),
            &[255, 128]
        );
        // A plane too small for the size is refused, not read out of bounds.
        assert!(p10.to_gray(&words, 4, 2, 2).is_none());
    }

    #[test]
    fn rgb_is_refused_and_gray_defaults_to_full_range() {
        let err = LumaLayout::new(Pixel::RGB24, true).unwrap_err();
        assert!(err.contains("rgb24") && err.contains("not YUV"), "{err}");
        assert!(LumaLayout::default_full_range(Pixel::GRAY8));
        assert!(LumaLayout::default_full_range(Pixel::YUVJ420P));
        assert!(!LumaLayout::default_full_range(Pixel::YUV420P));
    }
}
