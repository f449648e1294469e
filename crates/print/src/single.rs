//! One marker on a page of its own: the marker, a white quiet zone around it, and an
//! optional caption below.

use tagtrail_markers::Dictionary;
use tagtrail_markers::layout::{Layout, MarkerPlacement};

use crate::PrintError;
use crate::artwork::Artwork;
use crate::caption::{CAPTION_BAND, caption_below, mm_text};

/// A single marker to print.
#[derive(Debug, Clone, PartialEq)]
pub struct SingleMarker {
    /// Marker id.
    pub id: usize,
    /// Side including the black border, metres.
    pub side: f64,
    /// Black border, cells (OpenCV's `borderBits`, usually 1).
    pub border_bits: usize,
    /// White margin around the marker, metres; `None` = one cell.
    pub quiet: Option<f64>,
    /// Print `dictionary, id, size` below the quiet zone.
    pub caption: bool,
}

/// The width of one cell of a marker of `side` metres.
pub fn cell_size(dict: &Dictionary, side: f64, border_bits: usize) -> f64 {
    side / (dict.marker_size() + 2 * border_bits) as f64
}

/// Checks a marker side and quiet zone, and resolves the quiet zone's default.
pub(crate) fn checked_quiet(
    dict: &Dictionary,
    side: f64,
    border_bits: usize,
    quiet: Option<f64>,
) -> Result<f64, PrintError> {
    if !(side.is_finite() && side > 0.0) {
        return Err(PrintError::invalid("marker size", "finite and > 0", side));
    }
    if border_bits == 0 {
        return Err(PrintError::invalid("border bits", "at least 1", 0));
    }
    let q = quiet.unwrap_or_else(|| cell_size(dict, side, border_bits));
    if !(q.is_finite() && q >= 0.0) {
        return Err(PrintError::invalid("quiet zone", "finite and >= 0", q));
    }
    Ok(q)
}

/// The text of a marker's caption.
pub fn marker_caption(dict: &Dictionary, id: usize, side: f64) -> String {
    format!("{}, id {id}, {}", dict.name(), mm_text(side))
}

/// The page of one marker: `side + 2·quiet` wide, and as high plus the caption band.
pub fn single_marker(dict: &Dictionary, spec: &SingleMarker) -> Result<Artwork, PrintError> {
    dict.code(spec.id)?;
    let q = checked_quiet(dict, spec.side, spec.border_bits, spec.quiet)?;
    let band = if spec.caption { CAPTION_BAND } else { 0.0 };
    let w = spec.side + 2.0 * q;
    let center = [w / 2.0, band + q + spec.side / 2.0];
    let layout = Layout {
        name: format!("{} id {}", dict.name(), spec.id),
        dictionary: dict.name().to_string(),
        size: [w, w + band],
        border_bits: spec.border_bits,
        markers: vec![MarkerPlacement {
            id: spec.id,
            side: spec.side,
            center,
            angle: 0.0,
        }],
        grids: vec![],
        charuco: None,
        track: None,
        robot: None,
    };
    let art = Artwork::new(layout, dict.clone())?;
    Ok(if spec.caption {
        art.with_annotations([caption_below(
            w / 2.0,
            band,
            marker_caption(dict, spec.id, spec.side),
        )])
    } else {
        art
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn page_is_marker_plus_quiet_zone_plus_caption() {
        let d = Dictionary::predefined("DICT_6X6_250").unwrap();
        let mut spec = SingleMarker {
            id: 23,
            side: 0.05,
            border_bits: 1,
            quiet: None,
            caption: false,
        };
        let art = single_marker(&d, &spec).unwrap();
        let cell = 0.05 / 8.0;
        assert!((art.size()[0] - (0.05 + 2.0 * cell)).abs() < 1e-15);
        spec.caption = true;
        spec.quiet = Some(0.01);
        let art = single_marker(&d, &spec).unwrap();
        assert!((art.size()[1] - (0.07 + CAPTION_BAND)).abs() < 1e-15);
        assert_eq!(art.annotations().len(), 1);
        spec.id = 250;
        assert!(
            single_marker(&d, &spec)
                .unwrap_err()
                .to_string()
                .contains("ids 0..250")
        );
        spec.id = 0;
        spec.side = -1.0;
        assert!(single_marker(&d, &spec).is_err());
        spec.side = f64::NAN;
        assert!(single_marker(&d, &spec).is_err());
    }
}
