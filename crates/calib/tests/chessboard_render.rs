//! Chessboard detection against the renderer's exact truth under blur, strong perspective and
//! uneven lighting: every board is found, in OpenCV's order (checked corner by corner against
//! the projected truth), with the corner errors below.

mod common;

use common::synthetic::*;
use tagtrail_calib::{ChessboardConfig, find_chessboard};
use tagtrail_geometry::nalgebra::Vector3;
use tagtrail_geometry::pose::look_at;
use tagtrail_render::{Degradations, Photometric};

#[test]
fn blur_perspective_and_lighting() {
    let cam = true_camera();
    let centre = Vector3::new(MARGIN + 5.0 * SQUARE, MARGIN + 3.5 * SQUARE, 0.0);
    let cases: Vec<(&str, Vector3<f64>, Degradations, Photometric)> = vec![
        (
            "frontal, sharp",
            Vector3::new(0.0, 0.0, 0.5),
            Degradations::default(),
            Photometric::default(),
        ),
        (
            "blur σ 2.5 px",
            Vector3::new(0.1, -0.1, 0.5),
            Degradations {
                blur_sigma: 2.5,
                noise_sigma: 2.0,
                ..Default::default()
            },
            Photometric::default(),
        ),
        (
            "motion blur 6 px",
            Vector3::new(-0.1, 0.05, 0.5),
            Degradations {
                motion_length: 6.0,
                motion_angle: 0.4,
                noise_sigma: 1.0,
                ..Default::default()
            },
            Photometric::default(),
        ),
        (
            "60° tilt",
            Vector3::new(0.5, 0.0, 0.29),
            Degradations {
                blur_sigma: 0.7,
                noise_sigma: 1.0,
                ..Default::default()
            },
            Photometric::default(),
        ),
        (
            "shadow gradient + vignetting",
            Vector3::new(0.05, 0.15, 0.45),
            Degradations {
                blur_sigma: 0.7,
                noise_sigma: 1.5,
                jpeg_quality: Some(80),
                ..Default::default()
            },
            Photometric {
                gradient: [-0.7, 0.3],
                vignetting: 0.5,
                exposure: 0.8,
                ..Default::default()
            },
        ),
    ];
    for (k, (name, offset, deg, photo)) in cases.into_iter().enumerate() {
        let t_world_camera = look_at(&(centre + offset), &centre, &Vector3::y());
        let img = render_with(&t_world_camera, deg, photo, k as u64);
        let board = find_chessboard(&img, COLS, ROWS, &ChessboardConfig::default())
            .unwrap()
            .unwrap_or_else(|| panic!("{name}: no board"));
        let t_camera_world = t_world_camera.inverse();
        let errs: Vec<f64> = inner_corners()
            .iter()
            .zip(&board.corners)
            .map(|(p, q)| (cam.project(&(t_camera_world * p)).unwrap() - q).norm())
            .collect();
        let max = errs.iter().cloned().fold(0.0, f64::max);
        let mean = errs.iter().sum::<f64>() / errs.len() as f64;
        println!("{name}: mean {mean:.4} px, max {max:.4} px");
        // A wrong order or orientation would put corners a square (tens of px) away.
        assert!(max < 0.1 && mean < 0.04, "{name}: mean {mean} max {max}");
    }
}
