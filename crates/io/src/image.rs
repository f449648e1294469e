//! Image files. Decoding errors (truncated, corrupt, not an image) name the file.

use std::path::Path;

use tagtrail_image::{GrayImage, RgbImage};

use crate::IoError;
use crate::error::write_bytes;

/// Decodes PNG or JPEG (by content, not extension) to 8-bit gray.
pub fn load_gray(path: &Path) -> Result<GrayImage, IoError> {
    let img = decode(path)?.into_luma8();
    let (w, h) = img.dimensions();
    GrayImage::from_vec(w as usize, h as usize, img.into_raw())
        .map_err(|e| IoError::format(path, e.to_string()))
}

/// Decodes PNG or JPEG to 8-bit RGB.
pub fn load_rgb(path: &Path) -> Result<RgbImage, IoError> {
    let img = decode(path)?.into_rgb8();
    let (w, h) = img.dimensions();
    RgbImage::from_vec(w as usize, h as usize, img.into_raw())
        .map_err(|e| IoError::format(path, e.to_string()))
}

fn decode(path: &Path) -> Result<image::DynamicImage, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::file(path, e))?;
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| IoError::file(path, e))?;
    // Arena artwork is ~14k px square (~600 MB as RGBA): allow large images, not absurd ones.
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(4 << 30);
    limits.max_image_width = Some(65_536);
    limits.max_image_height = Some(65_536);
    reader.limits(limits);
    reader
        .decode()
        .map_err(|e| IoError::format(path, format!("cannot decode image: {e}")))
}

/// Writes an 8-bit gray PNG.
pub fn save_gray_png(path: &Path, img: &GrayImage) -> Result<(), IoError> {
    write_bytes(
        path,
        &encode_png(
            img.as_bytes(),
            img.width(),
            img.height(),
            image::ExtendedColorType::L8,
            path,
        )?,
    )
}

/// Writes an 8-bit RGB PNG.
pub fn save_rgb_png(path: &Path, img: &RgbImage) -> Result<(), IoError> {
    write_bytes(
        path,
        &encode_png(
            img.as_bytes(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
            path,
        )?,
    )
}

/// Writes a gray image as JPEG with the given quality (1-100).
pub fn save_gray_jpeg(path: &Path, img: &GrayImage, quality: u8) -> Result<(), IoError> {
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality.clamp(1, 100))
        .encode(
            img.as_bytes(),
            img.width() as u32,
            img.height() as u32,
            image::ExtendedColorType::L8,
        )
        .map_err(|e| IoError::format(path, format!("cannot encode JPEG: {e}")))?;
    write_bytes(path, &out)
}

fn encode_png(
    data: &[u8],
    w: usize,
    h: usize,
    color: image::ExtendedColorType,
    path: &Path,
) -> Result<Vec<u8>, IoError> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(data, w as u32, h as u32, color)
        .map_err(|e| IoError::format(path, format!("cannot encode PNG: {e}")))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip_and_corrupt_files_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.png");
        let img = GrayImage::from_vec(3, 2, vec![0, 10, 20, 30, 40, 255]).unwrap();
        save_gray_png(&p, &img).unwrap();
        assert_eq!(load_gray(&p).unwrap(), img);
        let bad = dir.path().join("bad.png");
        std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot really").unwrap();
        let e = load_gray(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.png") && e.contains("decode"), "{e}");
        let e = load_gray(&dir.path().join("missing.png"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.png"), "{e}");
    }
}
