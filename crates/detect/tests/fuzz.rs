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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn noise_images_give_no_markers(w in 0usize..160, h in 0usize..160, seed in any::<u64>(), blocks in 1usize..12) {
        // Blocky noise: random gray squares of `blocks` px, the kind of texture that makes quads.
        let mut rng = tagtrail_geometry::Rng::new(seed);
        let cells: Vec<u8> = (0..(w / blocks + 1) * (h / blocks + 1)).map(|_| rng.below(256) as u8).collect();
        let data: Vec<u8> = (0..w * h).map(|i| cells[(i / w / blocks) * (w / blocks + 1) + (i % w) / blocks]).collect();
        let img = GrayImage::from_vec(w, h, data).unwrap();
        let found = detector().detect(&img);
        prop_assert!(found.is_empty(), "{} false markers in {w}x{h} noise", found.len());
    }

    #[test]
    fn extreme_images_do_not_panic(w in 0usize..64, h in 0usize..64, v in any::<u8>()) {
        let _ = detector().detect(&GrayImage::filled(w, h, v));
    }
}
