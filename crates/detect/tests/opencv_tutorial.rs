//! Real photos from OpenCV's aruco tutorial with the expected detections of OpenCV's own
//! tests (`ground_truth.json`): every marker must be found with its id and corners within the
//! stated tolerance, and nothing else may be found.

use std::path::{Path, PathBuf};

use nalgebra::Point2;
use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_markers::Dictionary;

fn data_dir() -> Option<PathBuf> {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/opencv-aruco-tutorial");
    if p.exists() {
        Some(p)
    } else {
        eprintln!("SKIPPED: {} not found (../shared is absent)", p.display());
        None
    }
}

fn dictionary(dir: &Path, spec: &str) -> Dictionary {
    if spec.starts_with("custom") {
        tagtrail_io::dictionary::read_dictionary(&dir.join("params/tutorial_dict.yml")).unwrap()
    } else {
        Dictionary::predefined(spec).unwrap()
    }
}

#[test]
fn every_ground_truth_marker_is_found_and_nothing_else() {
    let Some(dir) = data_dir() else { return };
    let gt: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ground_truth.json")).unwrap())
            .unwrap();
    let mut checked = 0;
    for (file, entry) in gt["images"].as_object().unwrap() {
        let Some(markers) = entry.get("markers").and_then(|m| m.as_object()) else {
            continue;
        };
        let dict = dictionary(&dir, entry["dictionary"].as_str().unwrap());
        let tol = entry["tolerance_px"].as_f64().unwrap();
        let img = tagtrail_io::image::load_gray(&dir.join(file)).unwrap();
        let det = Detector::new(DetectConfig::default(), vec![dict]).unwrap();
        let found = det.detect(&img);
        let mut worst: f64 = 0.0;
        for (id, c) in markers {
            let id: usize = id.parse().unwrap();
            let c: Vec<f64> = c
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let truth: Vec<Point2<f64>> = c.chunks(2).map(|p| Point2::new(p[0], p[1])).collect();
            let d = found
                .iter()
                .find(|d| d.id == id && (d.corners[0] - truth[0]).norm() < 10.0)
                .unwrap_or_else(|| panic!("{file}: marker {id} not found"));
            for k in 0..4 {
                let e = (d.corners[k] - truth[k]).norm();
                worst = worst.max(e);
                assert!(
                    e <= tol + 0.5 * std::f64::consts::SQRT_2,
                    "{file}: marker {id} corner {k} off by {e:.2} px: {:?} vs {:?}",
                    d.corners,
                    truth
                );
            }
        }
        assert_eq!(
            found.len(),
            markers.len(),
            "{file}: extra detections {:?}",
            found.iter().map(|d| d.id).collect::<Vec<_>>()
        );
        let refined = found.iter().filter(|d| d.refined).count();
        eprintln!(
            "{file}: {} markers ({refined} refined), worst corner difference from OpenCV's rounded output {worst:.2} px",
            markers.len()
        );
        assert!(
            refined * 10 >= found.len() * 9,
            "{file}: only {refined} of {} markers refined",
            found.len()
        );
        checked += 1;
    }
    assert_eq!(checked, 4);
}

#[test]
fn diamond_photo_has_the_expected_marker_ids() {
    let Some(dir) = data_dir() else { return };
    let dict = dictionary(&dir, "custom");
    let img = tagtrail_io::image::load_gray(&dir.join("images/diamondmarkers.png")).unwrap();
    let det = Detector::new(DetectConfig::default(), vec![dict]).unwrap();
    let mut ids: Vec<usize> = det.detect(&img).iter().map(|d| d.id).collect();
    ids.sort_unstable();
    let mut want = vec![4, 12, 11, 3, 12, 10, 12, 10, 10, 11, 2, 11];
    want.sort_unstable();
    assert_eq!(ids, want);
}
