//! Marker images exactly as OpenCV's `Dictionary::generateImageMarker` draws them: a tiny
//! image of one pixel per cell (black border of `border_bits` cells, white = 1 bits), scaled
//! to the requested side by `cv::resize(…, INTER_NEAREST)`.

use tagtrail_image::GrayImage;

use crate::{Dictionary, MarkersError};

/// The full cell grid of a marker including its black border, row-major, `true` = white;
/// its side is `marker_size + 2·border_bits`.
pub fn marker_cells(
    dict: &Dictionary,
    id: usize,
    border_bits: usize,
) -> Result<Vec<bool>, MarkersError> {
    if border_bits == 0 {
        return Err(MarkersError::invalid("border bits", "at least 1", 0));
    }
    let n = dict.marker_size();
    let side = n + 2 * border_bits;
    let bits = dict.bits(id)?;
    let mut cells = vec![false; side * side];
    for r in 0..n {
        for c in 0..n {
            cells[(r + border_bits) * side + c + border_bits] = bits[r * n + c];
        }
    }
    Ok(cells)
}

/// The marker image of `side_pixels`², pixel for pixel what OpenCV's
/// `generateImageMarker(id, side_pixels, img, border_bits)` writes.
pub fn marker_image(
    dict: &Dictionary,
    id: usize,
    side_pixels: usize,
    border_bits: usize,
) -> Result<GrayImage, MarkersError> {
    let cells = marker_cells(dict, id, border_bits)?;
    let side = dict.marker_size() + 2 * border_bits;
    if side_pixels < side {
        return Err(MarkersError::invalid(
            "marker side",
            format!(
                "at least {side} pixels for {} with {border_bits} border bit(s)",
                dict.name()
            ),
            side_pixels,
        ));
    }
    let map = nearest_map(side, side_pixels);
    let mut data = Vec::with_capacity(side_pixels * side_pixels);
    for &sy in &map {
        for &sx in &map {
            data.push(if cells[sy * side + sx] { 255 } else { 0 });
        }
    }
    Ok(GrayImage::from_vec(side_pixels, side_pixels, data).expect("length is side²"))
}

/// OpenCV's `resizeNN` index map: `sx = min(floor(x · (1 / (dst/src))), src − 1)`, with the
/// same double-precision steps, so that sizes that are not multiples of the cell count land
/// on the same pixels as OpenCV's.
fn nearest_map(src: usize, dst: usize) -> Vec<usize> {
    let inv_scale = dst as f64 / src as f64;
    let ifx = 1.0 / inv_scale;
    (0..dst)
        .map(|x| ((x as f64 * ifx).floor() as usize).min(src - 1))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn border_is_black_and_size_is_checked() {
        let d = Dictionary::predefined("DICT_4X4_50").unwrap();
        let img = marker_image(&d, 0, 60, 1).unwrap();
        assert_eq!((img.width(), img.height()), (60, 60));
        assert!((0..60).all(|i| img.get(i, 0) == 0 && img.get(0, i) == 0 && img.get(59, i) == 0));
        assert!(marker_image(&d, 0, 5, 1).is_err());
        assert!(marker_image(&d, 50, 60, 1).is_err());
        assert!(marker_image(&d, 0, 60, 0).is_err());
    }
}
