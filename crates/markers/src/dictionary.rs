//! Dictionaries as OpenCV defines them. A code is the marker's inner `n×n` bits packed
//! row-major into a `u64`, the most significant of the `n²` low bits being the top-left cell;
//! a 1 bit is a white cell.
//!
//! Rotation `r` (0..4) means the observed bits equal the code rotated `r` times by 90°
//! counter-clockwise, exactly as in OpenCV's `Dictionary::identify`; the detector rotates the
//! corners by the same `r` to give them in the marker's own TL, TR, BR, BL order.

use std::borrow::Cow;

use crate::MarkersError;
use crate::dict::PREDEFINED;

/// One row of the generated table of predefined dictionaries.
#[derive(Debug)]
pub struct Predefined {
    /// OpenCV name, e.g. `DICT_6X6_250`.
    pub name: &'static str,
    /// Bits per side of the inner grid.
    pub marker_size: usize,
    /// Number of markers.
    pub count: usize,
    /// OpenCV's `maxCorrectionBits`.
    pub max_correction_bits: u32,
    /// Minimum Hamming distance between a code and any rotation of another code.
    pub min_distance: u32,
    /// Minimum Hamming distance between a code and its own 90°, 180° and 270° rotations.
    pub min_self_distance: u32,
    /// The family's codes (the dictionary is the first `count`).
    pub codes: &'static [u64],
}

/// A marker dictionary: predefined (OpenCV's) or custom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Dictionary {
    name: Cow<'static, str>,
    marker_size: usize,
    codes: Cow<'static, [u64]>,
    max_correction_bits: u32,
    min_distance: u32,
    min_self_distance: u32,
}

/// The result of identifying a bit grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Match {
    /// Marker id.
    pub id: usize,
    /// Counter-clockwise quarter turns from the code to the observed bits (OpenCV's rotation).
    pub rotation: u8,
    /// Number of bits that differ from the code (corrected errors).
    pub distance: u32,
}

/// Largest marker the `u64` code representation holds (8x8 = 64 bits).
pub const MAX_MARKER_SIZE: usize = 8;

impl Dictionary {
    /// A predefined dictionary by its OpenCV name (`DICT_6X6_250`); the case of the name is
    /// not significant, so `DICT_APRILTAG_36H11` works as in OpenCV.
    pub fn predefined(name: &str) -> Result<Self, MarkersError> {
        PREDEFINED
            .iter()
            .find(|p| p.name.eq_ignore_ascii_case(name))
            .map(Self::from_table)
            .ok_or_else(|| MarkersError::UnknownDictionary(name.to_string()))
    }

    /// All 22 predefined dictionaries in OpenCV's enum order.
    pub fn all_predefined() -> impl Iterator<Item = Dictionary> {
        PREDEFINED.iter().map(Self::from_table)
    }

    fn from_table(p: &'static Predefined) -> Self {
        Dictionary {
            name: Cow::Borrowed(p.name),
            marker_size: p.marker_size,
            codes: Cow::Borrowed(&p.codes[..p.count]),
            max_correction_bits: p.max_correction_bits,
            min_distance: p.min_distance,
            min_self_distance: p.min_self_distance,
        }
    }

    /// A custom dictionary. Checks the marker size (2..=8), that every code fits in `n²` bits,
    /// and computes the distances (O(count²)).
    pub fn custom(
        name: impl Into<String>,
        marker_size: usize,
        codes: Vec<u64>,
        max_correction_bits: u32,
    ) -> Result<Self, MarkersError> {
        if !(2..=MAX_MARKER_SIZE).contains(&marker_size) {
            return Err(MarkersError::invalid(
                "marker size",
                "between 2 and 8 bits",
                marker_size,
            ));
        }
        if codes.is_empty() {
            return Err(MarkersError::invalid("number of markers", "at least 1", 0));
        }
        let bits = marker_size * marker_size;
        if let Some(c) = codes.iter().find(|&&c| bits < 64 && c >> bits != 0) {
            return Err(MarkersError::invalid(
                "code",
                format!("at most {bits} bits"),
                format!("{c:#x}"),
            ));
        }
        let (min_distance, min_self_distance) = distances(&codes, marker_size);
        Ok(Dictionary {
            name: Cow::Owned(name.into()),
            marker_size,
            codes: Cow::Owned(codes),
            max_correction_bits,
            min_distance,
            min_self_distance,
        })
    }

    /// Name (OpenCV's for predefined dictionaries).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Bits per side of the inner grid.
    pub fn marker_size(&self) -> usize {
        self.marker_size
    }

    /// Number of markers.
    pub fn len(&self) -> usize {
        self.codes.len()
    }

    /// Always false: a dictionary has at least one marker.
    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }

    /// All codes, indexed by id.
    pub fn codes(&self) -> &[u64] {
        &self.codes
    }

    /// OpenCV's `maxCorrectionBits`: the most bit errors identification may correct.
    pub fn max_correction_bits(&self) -> u32 {
        self.max_correction_bits
    }

    /// Minimum Hamming distance between a code and every rotation of every other code.
    pub fn min_distance(&self) -> u32 {
        self.min_distance
    }

    /// Minimum distance between a code and its own non-identity rotations (0 for a
    /// rotationally symmetric marker, whose orientation cannot be told).
    pub fn min_self_distance(&self) -> u32 {
        self.min_self_distance
    }

    /// The code of `id`.
    pub fn code(&self, id: usize) -> Result<u64, MarkersError> {
        self.codes
            .get(id)
            .copied()
            .ok_or_else(|| MarkersError::IdOutOfRange {
                dictionary: self.name.to_string(),
                id,
                count: self.codes.len(),
            })
    }

    /// The inner bits of `id`, row-major, `true` = white.
    pub fn bits(&self, id: usize) -> Result<Vec<bool>, MarkersError> {
        Ok(code_to_bits(self.code(id)?, self.marker_size))
    }

    /// Distance from observed bits to marker `id`, minimised over its four rotations, with
    /// the rotation that attains it (lowest rotation on ties, as OpenCV).
    pub fn distance_to_id(&self, observed: u64, id: usize) -> Result<(u32, u8), MarkersError> {
        let code = self.code(id)?;
        Ok(best_rotation(code, observed, self.marker_size))
    }

    /// Identifies observed bits: the **closest** code over all ids and rotations, if at most
    /// `max_errors` bits differ. Ties go to the lower id. (OpenCV returns the first id within
    /// range instead, which can be the wrong one when `max_errors` ≥ half the distance.)
    pub fn identify(&self, observed: u64, max_errors: u32) -> Option<Match> {
        // rot^r(code) = observed  ⇔  code = rot^(4−r)(observed): rotate the observation once
        // instead of every code.
        let o = rotations(observed, self.marker_size);
        // The scan is a popcount per code and rotation, and baseline x86-64 has no POPCNT
        // instruction (a dozen instructions each instead): use it where the CPU has it.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("popcnt") {
            // SAFETY: the CPU supports POPCNT, checked just above.
            return unsafe { closest_popcnt(&self.codes, &o, max_errors) };
        }
        closest(&self.codes, &o, max_errors)
    }
}

/// The closest code to any of the observation's rotations `o`, within `max_errors`.
#[inline(always)]
fn closest(codes: &[u64], o: &[u64; 4], max_errors: u32) -> Option<Match> {
    let mut best: Option<Match> = None;
    for (id, &code) in codes.iter().enumerate() {
        let mut distance = u32::MAX;
        let mut rotation = 0u8;
        for r in 0..4 {
            let d = hamming(code, o[(4 - r) % 4]);
            if d < distance {
                distance = d;
                rotation = r as u8;
            }
        }
        if distance <= max_errors && best.is_none_or(|b| distance < b.distance) {
            best = Some(Match {
                id,
                rotation,
                distance,
            });
            if distance == 0 {
                break;
            }
        }
    }
    best
}

/// [`closest`] compiled with the POPCNT instruction.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "popcnt")]
unsafe fn closest_popcnt(codes: &[u64], o: &[u64; 4], max_errors: u32) -> Option<Match> {
    closest(codes, o, max_errors)
}

/// Hamming distance between two codes.
#[inline]
pub fn hamming(a: u64, b: u64) -> u32 {
    (a ^ b).count_ones()
}

/// Rotates a packed `n×n` code by 90° counter-clockwise (OpenCV's rotation 1:
/// `out[r][c] = in[c][n-1-r]`).
pub fn rotate_ccw(code: u64, n: usize) -> u64 {
    let bit = |r: usize, c: usize| (code >> (n * n - 1 - (r * n + c))) & 1;
    let mut out = 0u64;
    for r in 0..n {
        for c in 0..n {
            out = (out << 1) | bit(c, n - 1 - r);
        }
    }
    out
}

/// The four rotations of a code: `[r0, r1, r2, r3]`, `r_k` = `k` CCW quarter turns.
pub fn rotations(code: u64, n: usize) -> [u64; 4] {
    let r1 = rotate_ccw(code, n);
    let r2 = rotate_ccw(r1, n);
    [code, r1, r2, rotate_ccw(r2, n)]
}

/// Packs row-major bits (`true` = white) into a code.
pub fn bits_to_code(bits: &[bool]) -> u64 {
    bits.iter().fold(0u64, |acc, &b| (acc << 1) | b as u64)
}

/// Unpacks a code into row-major bits.
pub fn code_to_bits(code: u64, n: usize) -> Vec<bool> {
    (0..n * n)
        .map(|k| (code >> (n * n - 1 - k)) & 1 == 1)
        .collect()
}

fn best_rotation(code: u64, observed: u64, n: usize) -> (u32, u8) {
    let mut best = (u32::MAX, 0u8);
    for (r, rc) in rotations(code, n).into_iter().enumerate() {
        let d = hamming(rc, observed);
        if d < best.0 {
            best = (d, r as u8);
        }
    }
    best
}

/// Self-distance of one code: the smallest distance to its own non-identity rotations.
pub fn self_distance(code: u64, n: usize) -> u32 {
    let r = rotations(code, n);
    r[1..].iter().map(|&x| hamming(code, x)).min().unwrap_or(0)
}

/// (inter-marker minimum over all rotations, self-rotation minimum) of a code list.
pub(crate) fn distances(codes: &[u64], n: usize) -> (u32, u32) {
    let max = (n * n) as u32;
    let mut inter = max;
    let mut own = max;
    for (i, &a) in codes.iter().enumerate() {
        own = own.min(self_distance(a, n));
        let ra = rotations(a, n);
        for &b in &codes[i + 1..] {
            for &x in &ra {
                inter = inter.min(hamming(x, b));
            }
        }
    }
    (inter, own)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn there_are_22_predefined_dictionaries() {
        let names: Vec<String> = Dictionary::all_predefined()
            .map(|d| d.name().to_string())
            .collect();
        assert_eq!(names.len(), 22);
        assert!(names.contains(&"DICT_ARUCO_MIP_36h12".to_string()));
        assert_eq!(
            Dictionary::predefined("dict_apriltag_36H11").unwrap().len(),
            587
        );
        assert!(matches!(
            Dictionary::predefined("DICT_9X9_50"),
            Err(MarkersError::UnknownDictionary(_))
        ));
    }

    #[test]
    fn rotating_four_times_is_identity() {
        for d in Dictionary::all_predefined() {
            for &c in d.codes().iter().take(20) {
                let r = rotations(c, d.marker_size());
                assert_eq!(rotate_ccw(r[3], d.marker_size()), c);
            }
        }
    }

    #[test]
    fn a_quarter_turn_moves_the_top_right_bit_to_the_top_left() {
        // 2x2: bits TL TR / BL BR = 0 1 / 0 0 -> CCW -> TR lands at TL.
        assert_eq!(rotate_ccw(0b0100, 2), 0b1000);
    }

    #[test]
    fn identify_prefers_the_closest_code() {
        // Two codes 4 bits apart; an observation 1 bit from the second and 3 from the first,
        // with max_errors = 3: OpenCV's first-within-range rule would say id 0.
        let d = Dictionary::custom("t", 4, vec![0x0000, 0x000f], 3).unwrap();
        let observed = 0x0007;
        assert_eq!(d.identify(observed, 3).map(|m| m.id), Some(1));
    }

    proptest! {
        #[test]
        fn identify_recovers_id_and_rotation_with_errors(
            dict in 0usize..22, id_frac in 0.0..1.0f64, rot in 0u8..4, flips in proptest::collection::vec(0usize..64, 0..3)
        ) {
            let d = Dictionary::all_predefined().nth(dict).unwrap();
            let n = d.marker_size();
            let id = ((d.len() as f64 * id_frac) as usize).min(d.len() - 1);
            let mut observed = rotations(d.code(id).unwrap(), n)[rot as usize];
            let correctable = d.min_distance().saturating_sub(1) / 2;
            let mut flipped = std::collections::BTreeSet::new();
            for f in flips.into_iter().take(correctable as usize) {
                flipped.insert(f % (n * n));
            }
            for &f in &flipped {
                observed ^= 1 << f;
            }
            let m = d.identify(observed, correctable).unwrap();
            prop_assert_eq!(m.id, id);
            prop_assert_eq!(m.distance, flipped.len() as u32);
            if d.min_self_distance() > 2 * correctable {
                prop_assert_eq!(m.rotation, rot);
            }
        }
    }
}
