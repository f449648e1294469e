//! ChArUco calibration of OpenCV's four tutorial views (`charuco_calibration/img_00..03.jpg`,
//! 5x7 squares of 40 mm, 20 mm DICT_6X6_250 markers, current pattern) against the camera
//! OpenCV's tutorial published from them (`params/tutorial_camera_charuco.yml`, flags 0, RMS
//! 0.182 px). Four views determine the focal length only to σ ≈ 2.4% and cy to 7 px, and on
//! these views the result moves by about 4% of fx per 0.1 px of systematic corner difference.
//! OpenCV 5.1 on the same views (`bench/charuco_tutorial.py`): CharucoDetector + calibrateCamera
//! gives fx 457.29 fy 461.32 cx 317.22 cy 275.61 (1.06, 1.00, 0.15, 0.77% from the file), the
//! tutorial's own pipeline (marker calibration, then interpolation with that camera) 0.63,
//! 0.77, 0.08, 0.28%. Our default corners (smoothed, smaller window; more accurate on renders,
//! `tests/charuco_render.rs`) lie 0.093 px (mean) from OpenCV's and give 4.6%; cv2.calibrateCamera
//! on our corners gives our camera to 0.01 px, so the gap is the corners, not the solver.
//! `CharucoConfig::opencv()` reproduces OpenCV's corners (0.013 px mean) and the 2% target.
//! Asserted: every corner is found; the default fit is at least as good as the published one
//! with the published camera within 3σ; the OpenCV mode within 2% of the published camera.

mod common;

use tagtrail_calib::{
    CalibConfig, CharucoConfig, MarkerObservation, View, calibrate, interpolate_corners,
};
use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_markers::{Dictionary, Layout};

pub const BOARD: &str = r#"
name = "opencv tutorial charuco"
dictionary = "DICT_6X6_250"
size = [0.2, 0.28]
[charuco]
squares_x = 5
squares_y = 7
square = 0.04
marker = 0.02
"#;

/// OpenCV 5.1 on the same four views (CharucoDetector, calibrateCamera flags 0):
/// `bench/charuco_tutorial.py`.
const OPENCV: [(&str, f64); 4] = [
    ("fx", 457.29),
    ("fy", 461.32),
    ("cx", 317.22),
    ("cy", 275.61),
];

fn tutorial_views(dir: &std::path::Path, config: &CharucoConfig) -> Vec<View> {
    let layout = Layout::from_toml_str(BOARD).unwrap();
    let spec = layout.charuco.clone().unwrap();
    let detector = Detector::new(
        DetectConfig::default(),
        vec![Dictionary::predefined("DICT_6X6_250").unwrap()],
    )
    .unwrap();
    let mut views = vec![];
    for p in common::files(&dir.join("charuco_calibration"), "jpg") {
        let img = tagtrail_io::image::load_gray(&p).unwrap();
        let markers: Vec<MarkerObservation> = detector
            .detect(&img)
            .iter()
            .map(|d| MarkerObservation {
                id: d.id,
                corners: d.corners,
            })
            .collect();
        let corners = interpolate_corners(&img, &spec, &markers, config);
        println!(
            "{}: {} markers, {} ChArUco corners",
            p.display(),
            markers.len(),
            corners.len()
        );
        views.push(View {
            name: p.file_name().unwrap().to_string_lossy().into_owned(),
            width: img.width() as u32,
            height: img.height() as u32,
            points: corners,
        });
    }
    assert_eq!(views.len(), 4);
    assert!(
        views.iter().all(|v| v.points.len() == 24),
        "all 24 ChArUco corners in every view"
    );
    views
}

fn published(dir: &std::path::Path) -> tagtrail_io::camera::CameraFile {
    tagtrail_io::camera::read_camera(
        &dir.join("params/tutorial_camera_charuco.yml"),
        Some((640, 480)),
    )
    .unwrap()
}

#[test]
fn four_tutorial_views_match_the_published_camera() {
    let Some(dir) = common::data_dir("opencv-aruco-tutorial") else {
        return;
    };
    let views = tutorial_views(&dir, &CharucoConfig::default());
    let c = calibrate(views, &CalibConfig::default()).unwrap();
    let reference = published(&dir);
    let r = reference.camera;
    let k = c.camera;
    println!(
        "ours: fx {:.2} fy {:.2} cx {:.2} cy {:.2} dist {:?} rms {:.4} (reference rms {:?})",
        k.fx,
        k.fy,
        k.cx,
        k.cy,
        k.distortion.coefficients(),
        c.rms,
        reference.rms
    );
    println!(
        "reference: fx {:.2} fy {:.2} cx {:.2} cy {:.2} dist {:?}",
        r.fx,
        r.fy,
        r.cx,
        r.cy,
        r.distortion.coefficients()
    );
    for s in &c.sigmas {
        println!("   {} = {:.5} ± {:.5}", s.name, s.value, s.sigma);
    }
    for v in &c.views {
        println!(
            "   {} rms {:.3} active {}/{}",
            v.view.name,
            v.rms,
            v.active.iter().filter(|a| **a).count(),
            v.active.len()
        );
    }
    for w in &c.warnings {
        println!("warning: {w}");
    }
    assert!(c.rms <= reference.rms.unwrap() + 0.01, "rms {}", c.rms);
    for (name, a, b) in [
        ("fx", k.fx, r.fx),
        ("fy", k.fy, r.fy),
        ("cx", k.cx, r.cx),
        ("cy", k.cy, r.cy),
    ] {
        let rel = (a - b).abs() / b;
        let sigma = c.sigmas.iter().find(|s| s.name == name).unwrap().sigma;
        let cv = OPENCV.iter().find(|(n, _)| *n == name).unwrap().1;
        println!(
            "{name}: {:.2}% from the reference ({:.2}σ); OpenCV 5.1 on the same views {:.2}% (not met by the default corners: see the module doc)",
            rel * 100.0,
            (a - b).abs() / sigma,
            (cv - b).abs() / b * 100.0
        );
        assert!((a - b).abs() < 3.0 * sigma, "{name} {a} vs {b} (σ {sigma})");
    }
}

/// OpenCV's ChArUco refinement (`CharucoConfig::opencv`) reproduces OpenCV's calibration of the
/// four views, and so the published camera to 2%.
#[test]
fn opencv_mode_matches_the_published_camera_to_two_percent() {
    let Some(dir) = common::data_dir("opencv-aruco-tutorial") else {
        return;
    };
    let views = tutorial_views(&dir, &CharucoConfig::opencv());
    let c = calibrate(views, &CalibConfig::default()).unwrap();
    let r = published(&dir).camera;
    let k = c.camera;
    println!(
        "OpenCV mode: fx {:.2} fy {:.2} cx {:.2} cy {:.2} rms {:.4}",
        k.fx, k.fy, k.cx, k.cy, c.rms
    );
    for (name, a, b) in [
        ("fx", k.fx, r.fx),
        ("fy", k.fy, r.fy),
        ("cx", k.cx, r.cx),
        ("cy", k.cy, r.cy),
    ] {
        let cv = OPENCV.iter().find(|(n, _)| *n == name).unwrap().1;
        let rel = (a - b).abs() / b;
        println!(
            "{name}: {:.2}% from the reference (OpenCV 5.1: {:.2}%); {:.2}% from OpenCV 5.1",
            rel * 100.0,
            (cv - b).abs() / b * 100.0,
            (a - cv).abs() / cv * 100.0
        );
        assert!(rel <= 0.02, "{name} {a} vs {b}: {:.2}%", rel * 100.0);
        assert!((a - cv).abs() / cv <= 0.01, "{name} {a} vs OpenCV {cv}");
    }
}
