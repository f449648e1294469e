//! New dictionaries by the method of Garrido-Jurado et al., "Automatic generation and
//! detection of highly reliable fiducial markers under occlusion", Pattern Recognition 47(6),
//! 2014: draw random codes and accept one when its distance to every accepted code (over all
//! rotations) and to its own rotations reaches the target `τ`; after `MAX_UNPRODUCTIVE`
//! rejections in a row accept the best candidate seen and lower `τ` to its distance.

use tagtrail_geometry::Rng;

use crate::dictionary::{MAX_MARKER_SIZE, hamming, rotations, self_distance};
use crate::{Dictionary, MarkersError};

/// Rejections in a row before `τ` is lowered; the empirical value of the paper (and OpenCV).
const MAX_UNPRODUCTIVE: usize = 5000;

/// Generates `count` markers of `marker_size`² bits, deterministically from `seed`.
/// The error-correction capacity is set to `(τ − 1) / 2` of the final `τ`.
pub fn generate_dictionary(
    name: &str,
    count: usize,
    marker_size: usize,
    seed: u64,
) -> Result<Dictionary, MarkersError> {
    if !(3..=MAX_MARKER_SIZE).contains(&marker_size) {
        return Err(MarkersError::invalid(
            "marker size",
            "between 3 and 8 bits",
            marker_size,
        ));
    }
    let bits = marker_size * marker_size;
    // 2^(n²)/4 distinct rotation classes at most; far fewer are usable, so cap generously.
    let capacity = if bits >= 20 {
        usize::MAX
    } else {
        (1usize << bits) / 8
    };
    if count == 0 || count > capacity.min(100_000) {
        return Err(MarkersError::invalid(
            "number of markers",
            format!("between 1 and {}", capacity.min(100_000)),
            count,
        ));
    }
    let mut rng = Rng::new(seed);
    // Upper bound of the inter-marker distance (paper, eq. 5 via OpenCV's C and τ̂).
    let c = bits / 4;
    let mut tau = 2 * ((c * 4) / 3) as u32;
    let mut codes: Vec<u64> = Vec::with_capacity(count);
    let mut rots: Vec<[u64; 4]> = Vec::with_capacity(count);
    let mut best: (u32, u64) = (0, 0);
    let mut unproductive = 0;
    let mask = if bits == 64 {
        u64::MAX
    } else {
        (1u64 << bits) - 1
    };
    while codes.len() < count {
        let candidate = rng.next_u64() & mask;
        let own = self_distance(candidate, marker_size);
        let mut d = own;
        if own >= best.0 {
            for r in &rots {
                for &x in r {
                    d = d.min(hamming(x, candidate));
                }
                if d <= best.0 && d < tau {
                    break;
                }
            }
        }
        if d >= tau {
            codes.push(candidate);
            rots.push(rotations(candidate, marker_size));
            unproductive = 0;
            best = (0, 0);
            continue;
        }
        unproductive += 1;
        if d > best.0 {
            best = (d, candidate);
        }
        if unproductive == MAX_UNPRODUCTIVE {
            tau = best.0;
            if tau == 0 {
                return Err(MarkersError::invalid(
                    "number of markers",
                    format!(
                        "small enough to be distinguishable with {marker_size}x{marker_size} bits"
                    ),
                    count,
                ));
            }
            codes.push(best.1);
            rots.push(rotations(best.1, marker_size));
            unproductive = 0;
            best = (0, 0);
        }
    }
    Dictionary::custom(name, marker_size, codes, tau.saturating_sub(1) / 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_dictionary_is_deterministic_and_well_separated() {
        let a = generate_dictionary("mine", 50, 5, 42).unwrap();
        let b = generate_dictionary("mine", 50, 5, 42).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.len(), 50);
        // OpenCV's DICT_5X5_50 reaches 8 with the same method.
        assert!(a.min_distance() >= 7, "min distance {}", a.min_distance());
        assert!(a.min_self_distance() >= a.min_distance().min(8));
        assert_eq!(
            a.max_correction_bits(),
            (a.min_distance().min(a.min_self_distance()) - 1) / 2
        );
        assert_ne!(a, generate_dictionary("mine", 50, 5, 43).unwrap());
    }

    #[test]
    fn impossible_requests_are_errors() {
        assert!(generate_dictionary("x", 0, 5, 1).is_err());
        assert!(generate_dictionary("x", 10, 2, 1).is_err());
        assert!(generate_dictionary("x", 10, 9, 1).is_err());
        assert!(generate_dictionary("x", 100, 3, 1).is_err());
    }
}
