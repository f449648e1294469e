//! Calibration of OpenCV's 13 real `left*.jpg` photos against OpenCV's own results on the same
//! photos: OpenCV 5.1 findChessboardCorners + cornerSubPix(11x11) + calibrateCamera (run with
//! `bash bench/calib.sh`) gives fx 536.0734, fy 536.0163, RMS 0.40869 (no flags) and
//! fx = fy = 536.1079, RMS 0.40871 (CALIB_FIX_ASPECT_RATIO); `left_intrinsics.yml`, OpenCV's
//! published file, has fx = fy = 535.9157.
//!
//! With OpenCV's refinement window (`max_window_fraction: None`) our corners are OpenCV's to
//! 0.004 px and the calibration must match OpenCV's. With our default window (capped at 45% of
//! the corner spacing) the corners of `left02.jpg` are no longer pulled towards their
//! neighbours: the RMS falls from 0.41 to 0.24 px and fx moves to 533.9, where an independent
//! detector (calib-targets 0.16, fx 533.7 at RMS 0.23) also puts it.

mod common;

use tagtrail_calib::{CalibConfig, ChessboardConfig, ModelFlags, View, calibrate, find_chessboard};

fn views(config: &ChessboardConfig) -> Option<Vec<View>> {
    let dir = common::data_dir("opencv-chessboard-9x6")?;
    Some(
        common::files(&dir, "jpg")
            .iter()
            .map(|p| {
                let img = tagtrail_io::image::load_gray(p).unwrap();
                let b = find_chessboard(&img, 9, 6, config).unwrap().expect("board");
                View {
                    name: p.file_name().unwrap().to_string_lossy().into_owned(),
                    width: img.width() as u32,
                    height: img.height() as u32,
                    points: b.correspondences(0.025),
                }
            })
            .collect(),
    )
}

fn report(name: &str, c: &tagtrail_calib::Calibration) {
    let k = &c.camera;
    println!(
        "{name}: fx {:.4} fy {:.4} cx {:.4} cy {:.4} dist {:?} rms {:.5} worst {:.3} px (view {}), rejected corners {}, iterations {}",
        k.fx,
        k.fy,
        k.cx,
        k.cy,
        k.distortion.coefficients(),
        c.rms,
        c.worst.2,
        c.worst.0,
        c.corners_rejected,
        c.iterations
    );
    for s in &c.sigmas {
        println!(
            "   {} = {:.6} ± {:.6}{}",
            s.name,
            s.value,
            s.sigma,
            if s.fixed { " (fixed)" } else { "" }
        );
    }
    for w in &c.warnings {
        println!("   warning: {w}");
    }
    for v in &c.views {
        print!("{}:{:.3} ", v.view.name, v.rms);
    }
    println!();
}

#[test]
fn matches_opencv_on_the_same_photos() {
    let opencv_window = ChessboardConfig {
        max_window_fraction: None,
        subpix: tagtrail_calib::SubpixConfig::default(),
        ..Default::default()
    };
    let Some(views) = views(&opencv_window) else {
        return;
    };
    assert_eq!(views.len(), 13, "all 13 boards are found");
    let no_reject = CalibConfig {
        reject: tagtrail_calib::robust::RejectConfig {
            enabled: false,
            ..Default::default()
        },
        ..Default::default()
    };
    let free = calibrate(views.clone(), &no_reject).unwrap();
    report("no flags, no rejection", &free);
    let fixed_cfg = CalibConfig {
        flags: ModelFlags {
            fix_aspect_ratio: true,
            ..Default::default()
        },
        ..no_reject
    };
    let fixed = calibrate(views.clone(), &fixed_cfg).unwrap();
    report("fixed aspect, no rejection", &fixed);
    let robust = calibrate(views.clone(), &CalibConfig::default()).unwrap();
    report("no flags, default rejection", &robust);
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    assert!(
        rel(free.camera.fx, 536.0734) < 1e-3,
        "fx {}",
        free.camera.fx
    );
    assert!(
        rel(free.camera.fy, 536.0163) < 1e-3,
        "fy {}",
        free.camera.fy
    );
    assert!((free.rms - 0.40869).abs() < 0.02, "rms {}", free.rms);
    assert!(rel(fixed.camera.fx, 536.1079) < 1e-3);
    assert!((fixed.rms - 0.40871).abs() < 0.02);
    let published = tagtrail_io::camera::read_camera(
        &common::data_dir("opencv-chessboard-9x6")
            .unwrap()
            .join("left_intrinsics.yml"),
        None,
    )
    .unwrap()
    .camera;
    assert!(
        rel(fixed.camera.fx, published.fx) < 2e-3,
        "{} vs published {}",
        fixed.camera.fx,
        published.fx
    );
}

#[test]
fn default_window_fits_better_than_opencv() {
    let Some(views) = views(&ChessboardConfig::default()) else {
        return;
    };
    assert_eq!(views.len(), 13);
    let no_reject = CalibConfig {
        reject: tagtrail_calib::robust::RejectConfig {
            enabled: false,
            ..Default::default()
        },
        ..Default::default()
    };
    let c = calibrate(views.clone(), &no_reject).unwrap();
    report("default window, no rejection", &c);
    assert!(c.rms < 0.3, "rms {}", c.rms);
    let left02 = c
        .views
        .iter()
        .find(|v| v.view.name == "left02.jpg")
        .unwrap();
    assert!(left02.rms < 0.5, "left02 rms {}", left02.rms);
    // Within 3σ of the independent detector's focal length.
    let fx_sigma = c.sigmas.iter().find(|s| s.name == "fx").unwrap().sigma;
    assert!(
        (c.camera.fx - 533.73).abs() < 3.0 * fx_sigma + 0.2,
        "fx {} ± {fx_sigma}",
        c.camera.fx
    );
    let robust = calibrate(views, &CalibConfig::default()).unwrap();
    report("default window, default rejection", &robust);
    assert!(robust.corners_rejected <= 20 && robust.used_views().count() == 13);
    assert!(robust.worst.2 < 1.0);
}
