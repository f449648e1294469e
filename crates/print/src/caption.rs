//! Captions: one line of small text under a marker or a board, outside its quiet zone, so the
//! print says what it is (dictionary, ids, size) without touching what a detector reads.

use crate::artwork::{Anchor, Annotation};
use crate::units::MM_PER_M;

/// Font size of captions, metres (3 mm ≈ 8.5 pt: readable, small).
pub const CAPTION_HEIGHT: f64 = 3.0 / MM_PER_M;

/// Height of the band a caption needs below what it describes, metres: a gap of half the
/// font size, the text, and room for descenders.
pub const CAPTION_BAND: f64 = 1.6 * CAPTION_HEIGHT;

/// A caption centred under `center_x`, hanging from `top` (the lower edge of the quiet
/// zone), metres.
pub fn caption_below(center_x: f64, top: f64, text: String) -> Annotation {
    Annotation::Text {
        // Baseline one and a quarter font sizes below the edge: the capitals (≈0.72 em)
        // clear the edge by half a font size.
        at: [center_x, top - 1.25 * CAPTION_HEIGHT],
        height: CAPTION_HEIGHT,
        text,
        anchor: Anchor::Middle,
    }
}

/// A length for captions, mm, without needless decimals (`50 mm`, `12.5 mm`).
pub fn mm_text(metres: f64) -> String {
    format!("{} mm", crate::units::num(metres * MM_PER_M, 3))
}
