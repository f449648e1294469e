//! Calibration of 20 rendered chessboard views through a known distorted camera. Targets
//! (issue): focal error ≤ 0.01%, principal point ≤ 0.3 px, and the largest difference between
//! the true and the estimated model over the image at most half of OpenCV's on the same images
//! (0.1512 px for this set, seed 8, with OpenCV 5.1's findChessboardCorners +
//! cornerSubPix(11x11) + calibrateCamera: `bash bench/calib.sh`; seeds 7, 9, 10 give ratios
//! 0.51, 0.49, 0.15 there). The grid reaches the last row and column of the image (before
//! December 2026 it stopped 15 px short of the right and bottom edges: OpenCV 0.1461 here).

mod common;

use common::synthetic::*;
use tagtrail_calib::{
    CalibConfig, ChessboardConfig, Correspondence, View, calibrate, chessboard_object_points,
    find_chessboard,
};

#[test]
fn twenty_rendered_views() {
    let seed = std::env::var("SYNTH_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(8);
    let poses = view_poses(20, seed);
    let obj = chessboard_object_points(COLS, ROWS, SQUARE);
    let mut find_ms = vec![];
    let views: Vec<View> = poses
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let img = render_view(p, k as u64);
            let t = std::time::Instant::now();
            let b = find_chessboard(&img, COLS, ROWS, &ChessboardConfig::default())
                .unwrap()
                .unwrap_or_else(|| panic!("no board in view {k}"));
            find_ms.push(t.elapsed().as_secs_f64() * 1e3);
            View {
                name: format!("view{k:02}"),
                width: img.width() as u32,
                height: img.height() as u32,
                points: b
                    .corners
                    .iter()
                    .zip(&obj)
                    .enumerate()
                    .map(|(id, (q, p))| Correspondence {
                        id,
                        object: *p,
                        image: *q,
                    })
                    .collect(),
            }
        })
        .collect();
    println!(
        "detection {:.2} ms per view (mean)",
        find_ms.iter().sum::<f64>() / find_ms.len() as f64
    );
    let c = calibrate(views, &CalibConfig::default()).unwrap();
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
    assert!(diff <= 0.5 * 0.1512, "model difference {diff}");
}
