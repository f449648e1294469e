//! Calibration of 20 rendered chessboard views through a known distorted camera, in the two
//! passes of `tagtrail calibrate chessboard`. Targets (issue): focal error ≤ 0.01%, principal
//! point ≤ 0.3 px, and the largest difference between the true and the estimated model over
//! the image at most half of OpenCV's on the same images: 0.0987 px for this set (seed 8,
//! 16x16 supersampled edges), with OpenCV 5.1's findChessboardCorners + cornerSubPix(11x11) +
//! calibrateCamera (`bash bench/calib.sh`; other seeds: `SYNTH_SEED=N`, and
//! `render_chessboard_set DIR N` for the bench). The grid reaches the last row and column.

mod common;

use common::synthetic::*;
use tagtrail_calib::{CalibConfig, Chessboard, ChessboardConfig, View, calibrate, find_chessboard};
use tagtrail_geometry::Pose;
use tagtrail_geometry::nalgebra::Vector2;
use tagtrail_image::GrayImage;

/// OpenCV's largest model difference on the seed-8 set (module note), pixels.
const OPENCV_MODEL_DIFFERENCE: f64 = 0.0987;

#[test]
fn twenty_rendered_views() {
    let seed = std::env::var("SYNTH_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(8);
    let poses = view_poses(20, seed);
    let config = ChessboardConfig::default();
    let view = |k: usize, b: &Chessboard| View {
        name: format!("view{k:02}"),
        width: 1280,
        height: 960,
        points: b.correspondences(SQUARE),
    };
    let mut find_ms = vec![];
    let found: Vec<(GrayImage, Chessboard)> = poses
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let img = render_view(p, k as u64);
            let t = std::time::Instant::now();
            let b = find_chessboard(&img, COLS, ROWS, &config)
                .unwrap()
                .unwrap_or_else(|| panic!("no board in view {k}"));
            find_ms.push(t.elapsed().as_secs_f64() * 1e3);
            (img, b)
        })
        .collect();
    println!(
        "detection {:.2} ms per view (mean)",
        find_ms.iter().sum::<f64>() / find_ms.len() as f64
    );
    let views = found.iter().enumerate().map(|(k, (_, b))| view(k, b));
    let first = calibrate(views.collect(), &CalibConfig::default()).unwrap();
    // The second pass, as `tagtrail calibrate chessboard` does it: corners fitted to the
    // edges as the first camera's lens bends them.
    let refit: Vec<Chessboard> = found
        .iter()
        .map(|(img, b)| b.refit_through(img, &config, &first.camera))
        .collect();
    let views = refit.iter().enumerate().map(|(k, b)| view(k, b));
    let c = calibrate(views.collect(), &CalibConfig::default()).unwrap();
    println!(
        "first pass: fx {:.4}, max model difference {:.4} px",
        first.camera.fx,
        max_model_difference(&true_camera(), &first.camera)
    );
    // What the second pass removes: the first pass's corners sit towards the image centre,
    // more so far from it (straight-edge fits to lens-bent edges).
    let first_bias = radial_bias(&poses, found.iter().map(|(_, b)| b));
    let second_bias = radial_bias(&poses, refit.iter());
    println!(
        "mean radial corner error 350-650 px from the principal point: first pass {first_bias:.5} px, second {second_bias:.5} px"
    );
    assert!(first_bias < -0.001, "first-pass radial bias {first_bias}");
    assert!(
        second_bias.abs() < 0.3 * first_bias.abs(),
        "second-pass radial bias {second_bias}"
    );
    let t = true_camera();
    let k = &c.camera;
    let fx_err = (k.fx - t.fx).abs() / t.fx;
    let fy_err = (k.fy - t.fy).abs() / t.fy;
    let pp_err = ((k.cx - t.cx).powi(2) + (k.cy - t.cy).powi(2)).sqrt();
    let diff = max_model_difference(&t, k);
    println!(
        "fx {:.4} ({:.4}%), fy {:.4} ({:.4}%), principal point off by {:.3} px, RMS {:.4} px, max model difference {:.4} px, rejected corners {}",
        k.fx,
        fx_err * 100.0,
        k.fy,
        fy_err * 100.0,
        pp_err,
        c.rms,
        diff,
        c.corners_rejected
    );
    println!(
        "distortion {:?} (true {:?})",
        k.distortion.coefficients(),
        t.distortion.coefficients()
    );
    for s in &c.sigmas {
        println!("   {} = {:.6} ± {:.6}", s.name, s.value, s.sigma);
    }
    assert!(fx_err <= 1e-4 && fy_err <= 1e-4, "focal error over 0.01%");
    assert!(pp_err <= 0.3, "principal point error {pp_err}");
    assert!(
        diff <= 0.5 * OPENCV_MODEL_DIFFERENCE,
        "model difference {diff}"
    );
}

/// Mean radial component (outwards positive) of the corner errors against the truth, over the
/// corners 350-650 px from the true principal point, pixels.
fn radial_bias<'a>(poses: &[Pose], boards: impl Iterator<Item = &'a Chessboard>) -> f64 {
    let cam = true_camera();
    let centre = Vector2::new(cam.cx, cam.cy);
    let (mut sum, mut n) = (0.0, 0);
    for (pose, b) in poses.iter().zip(boards) {
        let t_camera_world = pose.inverse();
        for (p, q) in inner_corners().iter().zip(&b.corners) {
            let truth = cam.project(&(t_camera_world * p)).unwrap();
            let out = truth.coords - centre;
            if (350.0..650.0).contains(&out.norm()) {
                sum += (q - truth).dot(&out.normalize());
                n += 1;
            }
        }
    }
    sum / n as f64
}
