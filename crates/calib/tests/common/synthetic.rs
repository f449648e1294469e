//! Rendered chessboard views with exact truth, shared by the synthetic tests and the bench
//! example (`cargo run --release -p tagtrail-calib --example render_chessboard_set`).

#![allow(dead_code)]

use tagtrail_geometry::nalgebra::{Point3, Translation3, Vector3};
use tagtrail_geometry::{CameraModel, Distortion, Pose, Rng, pose::look_at};
use tagtrail_image::GrayImage;
use tagtrail_render::scene::{Plane, Texture};
use tagtrail_render::{Degradations, Renderer, Scene};

/// Inner corners per row / rows, square side (m) and white margin (m) of the rendered board.
pub const COLS: usize = 9;
pub const ROWS: usize = 6;
pub const SQUARE: f64 = 0.03;
pub const MARGIN: f64 = 0.03;

/// The camera the set is rendered with (known distortion).
pub fn true_camera() -> CameraModel {
    CameraModel::new(
        1280,
        960,
        1002.5,
        1000.8,
        641.7,
        478.3,
        Distortion::brown_conrady(-0.18, 0.09, 0.0006, -0.0004, -0.02),
    )
    .unwrap()
}

/// The board as planes: a white sheet and its black squares as decals (exact edges), the
/// top-left square black as on OpenCV's pattern. The sheet's origin is its bottom-left corner.
pub fn board_planes(t_world_board: &Pose) -> Vec<Plane> {
    let (nx, ny) = (COLS + 1, ROWS + 1);
    let size = [
        nx as f64 * SQUARE + 2.0 * MARGIN,
        ny as f64 * SQUARE + 2.0 * MARGIN,
    ];
    let mut planes = vec![Plane {
        name: "sheet".into(),
        t_world_plane: *t_world_board,
        texture: Texture::Solid { size, level: 0.9 },
    }];
    for j in 0..ny {
        for i in 0..nx {
            if (i + j) % 2 == 0 {
                let x = MARGIN + i as f64 * SQUARE;
                let y = MARGIN + (ny - 1 - j) as f64 * SQUARE;
                planes.push(Plane {
                    name: String::new(),
                    t_world_plane: t_world_board * Translation3::new(x, y, 0.0),
                    texture: Texture::Solid {
                        size: [SQUARE, SQUARE],
                        level: 0.08,
                    },
                });
            }
        }
    }
    planes
}

/// The board's inner corners in the world (board = world frame here), in OpenCV's order for
/// this board (row by row from the top-left; the top-left square is black).
pub fn inner_corners() -> Vec<Point3<f64>> {
    let ny = ROWS + 1;
    let mut v = vec![];
    for r in 1..=ROWS {
        for c in 1..=COLS {
            v.push(Point3::new(
                MARGIN + c as f64 * SQUARE,
                MARGIN + (ny - r) as f64 * SQUARE,
                0.0,
            ));
        }
    }
    v
}

/// `n` camera poses (`T_world_camera`) that see the whole board, spread over tilts and image
/// positions, deterministic from `seed`. As a calibration guide would ask, four of every five
/// views put the board into one of the image's corners (a corner of the board within 15% of
/// the image width of that image corner), where distortion is largest.
pub fn view_poses(n: usize, seed: u64) -> Vec<Pose> {
    let cam = true_camera();
    let centre = Vector3::new(
        MARGIN + (COLS + 1) as f64 * SQUARE / 2.0,
        MARGIN + (ROWS + 1) as f64 * SQUARE / 2.0,
        0.0,
    );
    let corners = inner_corners();
    let mut rng = Rng::new(seed);
    let mut out = vec![];
    while out.len() < n {
        let dist = rng.range(0.38, 0.7);
        let tilt = rng.range(0.0, 50.0f64.to_radians());
        let az = rng.range(0.0, std::f64::consts::TAU);
        let eye =
            centre + Vector3::new(tilt.sin() * az.cos(), tilt.sin() * az.sin(), tilt.cos()) * dist;
        // Aim away from the board centre so the board lands all over the image.
        let aim = centre + Vector3::new(rng.range(-0.2, 0.2), rng.range(-0.15, 0.15), 0.0);
        let up = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), 0.0);
        if up.norm() < 0.2 {
            continue;
        }
        let t_world_camera = look_at(&eye, &aim, &up.normalize());
        let t_camera_world = t_world_camera.inverse();
        let margin = 12.0;
        let visible = corners.iter().all(|p| {
            cam.project(&(t_camera_world * p)).is_some_and(|q| {
                q.x > margin
                    && q.y > margin
                    && q.x < cam.width as f64 - margin
                    && q.y < cam.height as f64 - margin
            })
        });
        let quadrant = out.len() % 5;
        let in_corner = quadrant == 4 || {
            let (w, h) = (cam.width as f64, cam.height as f64);
            let target = [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)][quadrant];
            corners.iter().any(|p| {
                cam.project(&(t_camera_world * p))
                    .is_some_and(|q| (q.x - target.0).hypot(q.y - target.1) < 0.15 * w)
            })
        };
        if visible && in_corner {
            out.push(t_world_camera);
        }
    }
    out
}

/// Renders view `k` of the set (blur 0.7 px, noise 1 DN, 8 bits).
pub fn render_view(t_world_camera: &Pose, k: u64) -> GrayImage {
    let d = Degradations {
        blur_sigma: 0.7,
        noise_sigma: 1.0,
        ..Default::default()
    };
    render_with(t_world_camera, d, Default::default(), k)
}

/// Supersamples per axis at edge pixels. At the renderer's default 6 the coverage of an edge
/// pixel is off by up to 1/72 px in a pattern that repeats along the edge, and that is most of
/// what separates a fitted corner from the truth: without noise, fitted corners of seed 11 lie
/// 0.0066 px (mean) from it at 6, 0.0046 at 12 and 0.0045 at 16, where the rest is the fit's.
const SAMPLES: usize = 16;

/// Renders the board from `t_world_camera` with the given degradations and lighting.
pub fn render_with(
    t_world_camera: &Pose,
    degradations: Degradations,
    photometric: tagtrail_render::Photometric,
    k: u64,
) -> GrayImage {
    let scene = Scene {
        camera: true_camera(),
        t_world_camera: *t_world_camera,
        background: 0.4,
        planes: board_planes(&Pose::identity()),
        antialias: tagtrail_render::Antialias {
            samples: SAMPLES,
            adaptive: true,
        },
        photometric,
        degradations,
        seed: 100 + k,
    };
    let mut r = Renderer::new(scene, &Default::default()).unwrap();
    r.set_parallel(true);
    r.render().unwrap().image
}

/// Largest pixel distance, over a 16 px grid of the image that includes the last row and
/// column (so all four image corners), between where the true camera and `est` put the same
/// ray.
pub fn max_model_difference(truth: &CameraModel, est: &CameraModel) -> f64 {
    let grid = |n: u32| {
        let last = n as f64 - 1.0;
        let mut v: Vec<f64> = (0..)
            .map(|i| i as f64 * 16.0)
            .take_while(|&x| x < last)
            .collect();
        v.push(last);
        v
    };
    let mut worst: f64 = 0.0;
    for &y in &grid(truth.height) {
        for &x in &grid(truth.width) {
            let q = tagtrail_geometry::nalgebra::Point2::new(x, y);
            if let Some(ray) = truth.unproject(&q)
                && let Some(q2) = est.project(&Point3::from(ray))
            {
                worst = worst.max((q2 - q).norm());
            } else {
                return f64::INFINITY;
            }
        }
    }
    worst
}
