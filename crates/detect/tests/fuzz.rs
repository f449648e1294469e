//! Random images never make the detector panic, and random pixels never read as a marker.

use proptest::prelude::*;
use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_image::GrayImage;
use tagtrail_markers::Dictionary;

fn detector() -> Detector {
    let dicts = [
        "DICT_4X4_50",
        "DICT_6X6_250",
        "DICT_ARUCO_ORIGINAL",
        "DICT_APRILTAG_36h11",
    ]
    .iter()
    .map(|d| Dictionary::predefined(d).unwrap())
    .collect();
    let mut cfg = DetectConfig::default();
    cfg.decode.detect_inverted = true;
    Detector::new(cfg, dicts).unwrap()
}

/// Blocky noise: random gray squares of `blocks` px, the kind of texture that makes quads.
fn blocky_noise(w: usize, h: usize, seed: u64, blocks: usize) -> GrayImage {
    let mut rng = tagtrail_geometry::Rng::new(seed);
    let cells: Vec<u8> = (0..(w / blocks + 1) * (h / blocks + 1))
        .map(|_| rng.below(256) as u8)
        .collect();
    let data: Vec<u8> = (0..w * h)
        .map(|i| cells[(i / w / blocks) * (w / blocks + 1) + (i % w) / blocks])
        .collect();
    GrayImage::from_vec(w, h, data).unwrap()
}

/// A case a random run once found, kept so that it is checked every time: a 7 px blob of
/// noise at the image edge read as DICT_4X4_50 id 17.
#[test]
fn noise_found_before_gives_no_markers() {
    let (w, h, seed, blocks) = (61, 85, 3521986326806837828u64, 4);
    let found = detector().detect(&blocky_noise(w, h, seed, blocks));
    assert!(
        found.is_empty(),
        "{w}x{h} noise seed {seed}: {:?}",
        found
            .iter()
            .map(|d| (d.dictionary, d.id, d.corners, d.hamming, d.pattern))
            .collect::<Vec<_>>()
    );
}

proptest! {
    // A fixed seed: the same cases on every run (CI must not pass or fail by chance).
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261217),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn noise_images_give_no_markers(w in 0usize..160, h in 0usize..160, seed in any::<u64>(), blocks in 1usize..12) {
        let found = detector().detect(&blocky_noise(w, h, seed, blocks));
        prop_assert!(found.is_empty(), "{} false markers in {w}x{h} noise seed {seed} blocks {blocks}", found.len());
    }

    #[test]
    fn extreme_images_do_not_panic(w in 0usize..64, h in 0usize..64, v in any::<u8>()) {
        let _ = detector().detect(&GrayImage::filled(w, h, v));
    }
}
