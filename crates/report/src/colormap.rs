//! Deviation to colour: green on the line, yellow at the tolerance, red at twice the
//! tolerance and beyond (ColorBrewer RdYlGn anchors, readable on white).

/// Colour stops over `deviation / (2 · tolerance)`.
const STOPS: [(f64, [u8; 3]); 5] = [
    (0.0, [0x1a, 0x98, 0x50]),
    (0.3, [0x91, 0xcf, 0x60]),
    (0.5, [0xf2, 0xc4, 0x1f]),
    (0.75, [0xfc, 0x8d, 0x59]),
    (1.0, [0xd7, 0x30, 0x27]),
];

/// Number of distinct colours (consecutive segments of one colour are drawn as one line).
pub const BINS: usize = 24;

/// The colour bin of a deviation.
pub fn bin(deviation: f64, tolerance: f64) -> usize {
    let t = (deviation / (2.0 * tolerance)).clamp(0.0, 1.0);
    ((t * (BINS - 1) as f64).round() as usize).min(BINS - 1)
}

/// The colour of a bin, as `#rrggbb`.
pub fn color(bin: usize) -> String {
    let t = bin as f64 / (BINS - 1) as f64;
    let k = STOPS
        .iter()
        .position(|s| s.0 >= t)
        .unwrap_or(STOPS.len() - 1)
        .max(1);
    let (a, b) = (STOPS[k - 1], STOPS[k]);
    let f = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
    let c: Vec<u8> = (0..3)
        .map(|i| (a.1[i] as f64 + (b.1[i] as f64 - a.1[i] as f64) * f).round() as u8)
        .collect();
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_middle() {
        assert_eq!(color(bin(0.0, 0.02)), "#1a9850");
        assert_eq!(color(bin(1.0, 0.02)), "#d73027");
        assert_eq!(bin(0.02, 0.02), BINS / 2);
    }
}
