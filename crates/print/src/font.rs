//! Helvetica, the base-14 font every PDF reader has: advance widths for centring text in
//! PDF (SVG viewers centre text themselves), and the mapping of text to the bytes PDF shows.

/// Advance widths of Helvetica for ASCII 32..=126, in 1/1000 em (Adobe's Helvetica AFM).
const WIDTHS: [u16; 95] = [
    278, 278, 355, 556, 556, 889, 667, 191, 333, 333, 389, 584, 278, 333, 278,
    278, // ' '..'/'
    556, 556, 556, 556, 556, 556, 556, 556, 556, 556, 278, 278, 584, 584, 584,
    556, // '0'..'?'
    1015, 667, 667, 722, 722, 667, 611, 778, 722, 278, 500, 667, 556, 833, 722,
    778, // '@'..'O'
    667, 778, 722, 667, 611, 722, 667, 944, 667, 667, 611, 278, 278, 278, 469,
    556, // 'P'..'_'
    333, 556, 556, 500, 556, 556, 278, 556, 556, 222, 222, 500, 222, 833, 556,
    556, // '`'..'o'
    556, 556, 333, 500, 278, 556, 500, 722, 500, 500, 500, 334, 260, 334, 584, // 'p'..'~'
];

/// The bytes PDF shows for `text`: printable ASCII as is, anything else as `?` (the base-14
/// fonts have no glyphs we could rely on outside ASCII without embedding a font).
pub fn pdf_bytes(text: &str) -> Vec<u8> {
    text.chars()
        .map(|c| {
            if (' '..='~').contains(&c) {
                c as u8
            } else {
                b'?'
            }
        })
        .collect()
}

/// Width of `text` set in Helvetica at `size` (any unit; the result is in the same unit).
pub fn text_width(text: &str, size: f64) -> f64 {
    let units: u32 = pdf_bytes(text)
        .iter()
        .map(|&b| WIDTHS[(b - b' ') as usize] as u32)
        .sum();
    units as f64 / 1000.0 * size
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_of_known_strings() {
        assert_eq!(WIDTHS[(b'0' - b' ') as usize], 556);
        assert_eq!(WIDTHS[(b'~' - b' ') as usize], 584);
        assert!(
            (text_width("id 23", 10.0) - (222.0 + 556.0 + 278.0 + 556.0 + 556.0) / 100.0).abs()
                < 1e-12
        );
        assert_eq!(pdf_bytes("a·b"), b"a?b");
    }
}
