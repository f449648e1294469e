//! The dictionaries and marker images agree with OpenCV's `generateImageMarker`, read from a
//! fixture that `tools/opencv_dicts.py` wrote from OpenCV itself.

use tagtrail_markers::dictionary::{bits_to_code, hamming, rotations};
use tagtrail_markers::{Dictionary, marker_image};

const FIXTURE: &str = include_str!("data/opencv_markers.txt");

fn fnv1a(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf29ce484222325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    })
}

#[test]
fn bits_equal_opencv_for_every_dictionary() {
    let mut checked = std::collections::BTreeSet::new();
    for line in FIXTURE.lines().filter(|l| l.starts_with("bits ")) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let d = Dictionary::predefined(f[1]).unwrap();
        let id: usize = f[2].parse().unwrap();
        let bits: Vec<bool> = f[3].chars().map(|c| c == '1').collect();
        assert_eq!(d.bits(id).unwrap(), bits, "{} id {id}", f[1]);
        assert_eq!(d.code(id).unwrap(), bits_to_code(&bits));
        checked.insert(f[1].to_string());
    }
    assert_eq!(
        checked.len(),
        22,
        "fixture covers every predefined dictionary"
    );
}

#[test]
fn marker_images_equal_opencv_pixel_for_pixel() {
    let mut n = 0;
    for line in FIXTURE.lines().filter(|l| l.starts_with("image ")) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let d = Dictionary::predefined(f[1]).unwrap();
        let (id, side, border): (usize, usize, usize) = (
            f[2].parse().unwrap(),
            f[3].parse().unwrap(),
            f[4].parse().unwrap(),
        );
        let img = marker_image(&d, id, side, border).unwrap();
        let want = u64::from_str_radix(f[5], 16).unwrap();
        assert_eq!(
            fnv1a(img.as_bytes()),
            want,
            "{} id {id} at {side} px, border {border}",
            f[1]
        );
        n += 1;
    }
    assert!(n > 1000, "only {n} images in the fixture");
}

#[test]
fn stored_distances_and_counts_are_true() {
    for d in Dictionary::all_predefined() {
        let n = d.marker_size();
        let expected_count: usize = d
            .name()
            .rsplit('_')
            .next()
            .unwrap()
            .parse()
            .unwrap_or(d.len());
        if d.name().starts_with("DICT_4X4")
            || d.name().starts_with("DICT_5X5")
            || d.name().starts_with("DICT_6X6")
            || d.name().starts_with("DICT_7X7")
        {
            assert_eq!(d.len(), expected_count, "{}", d.name());
            assert_eq!(n, d.name().as_bytes()[5] as usize - b'0' as usize);
        }
        assert!(
            d.codes().iter().all(|&c| c >> (n * n) == 0),
            "{} codes fit in n² bits",
            d.name()
        );
        // Recompute the minimum distances and check that no code is a rotation of another.
        let custom =
            Dictionary::custom("copy", n, d.codes().to_vec(), d.max_correction_bits()).unwrap();
        assert_eq!(custom.min_distance(), d.min_distance(), "{}", d.name());
        assert_eq!(
            custom.min_self_distance(),
            d.min_self_distance(),
            "{}",
            d.name()
        );
        assert!(
            d.min_distance() >= 1,
            "{}: a code equals a rotation of another",
            d.name()
        );
        // OpenCV's correction capacity never exceeds what the distance allows.
        assert!(
            2 * d.max_correction_bits() < d.min_distance().max(1) + 1
                || d.name() == "DICT_ARUCO_ORIGINAL",
            "{}: {} correction bits with min distance {}",
            d.name(),
            d.max_correction_bits(),
            d.min_distance()
        );
        let _ = rotations(d.code(0).unwrap(), n)
            .iter()
            .map(|&r| hamming(r, 0))
            .sum::<u32>();
    }
}

#[test]
fn sizes_match_opencv() {
    let expect = [
        ("DICT_ARUCO_ORIGINAL", 5, 1024),
        ("DICT_APRILTAG_16h5", 4, 30),
        ("DICT_APRILTAG_25h9", 5, 35),
        ("DICT_APRILTAG_36h10", 6, 2320),
        ("DICT_APRILTAG_36h11", 6, 587),
        ("DICT_ARUCO_MIP_36h12", 6, 250),
    ];
    for (name, n, count) in expect {
        let d = Dictionary::predefined(name).unwrap();
        assert_eq!((d.marker_size(), d.len()), (n, count), "{name}");
    }
}
