//! The truth against independent computations: hand-written lens formulas and the plane
//! homography; layouts, ChArUco corners, degenerate scenes.

mod common;

use common::*;
use nalgebra::{Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use tagtrail_geometry::pose::{from_rvec_tvec, look_at};
use tagtrail_geometry::{CameraModel, Distortion, Pose};
use tagtrail_markers::layout::CharucoSpec;
use tagtrail_markers::{Layout, builtin};
use tagtrail_render::{Assets, LayoutSource, Plane, Renderer, Scene, Texture};

/// OpenCV's projection written out by hand: rotate, divide, distort, apply K.
fn hand_project(cam: &CameraModel, t_world_camera: &Pose, p_world: [f64; 3]) -> [f64; 2] {
    let r: Matrix3<f64> = *t_world_camera.rotation.to_rotation_matrix().matrix();
    let t = t_world_camera.translation.vector;
    let pw = Vector3::from(p_world);
    let pc = r.transpose() * (pw - t);
    let (x, y) = (pc.x / pc.z, pc.y / pc.z);
    let (xd, yd) = match cam.distortion {
        Distortion::None => (x, y),
        Distortion::BrownConrady {
            k1,
            k2,
            p1,
            p2,
            k3,
            k4,
            k5,
            k6,
        } => {
            let r2 = x * x + y * y;
            let radial = (1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2)
                / (1.0 + k4 * r2 + k5 * r2 * r2 + k6 * r2 * r2 * r2);
            (
                x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
            )
        }
        Distortion::KannalaBrandt { k1, k2, k3, k4 } => {
            let r = (x * x + y * y).sqrt();
            let th = r.atan();
            let thd =
                th * (1.0 + k1 * th.powi(2) + k2 * th.powi(4) + k3 * th.powi(6) + k4 * th.powi(8));
            (x * thd / r, y * thd / r)
        }
    };
    [cam.fx * xd + cam.cx, cam.fy * yd + cam.cy]
}

fn cameras() -> Vec<CameraModel> {
    vec![
        CameraModel::new(1280, 720, 900.0, 905.0, 641.2, 358.7, Distortion::None).unwrap(),
        CameraModel::new(
            1280,
            720,
            900.0,
            905.0,
            641.2,
            358.7,
            Distortion::brown_conrady(0.11, -0.27, 0.0009, -0.0004, 0.09),
        )
        .unwrap(),
        CameraModel::new(
            1280,
            720,
            900.0,
            905.0,
            641.2,
            358.7,
            Distortion::BrownConrady {
                k1: 0.4,
                k2: -0.1,
                p1: 0.001,
                p2: 0.0005,
                k3: 0.02,
                k4: 0.35,
                k5: -0.05,
                k6: 0.01,
            },
        )
        .unwrap(),
        CameraModel::new(
            1280,
            720,
            500.0,
            500.0,
            640.0,
            360.0,
            Distortion::KannalaBrandt {
                k1: 0.05,
                k2: -0.01,
                k3: 0.002,
                k4: -0.0003,
            },
        )
        .unwrap(),
    ]
}

/// A layout floor seen obliquely plus a few loose markers at arbitrary poses.
fn busy_scene(camera: CameraModel) -> Scene {
    let mut planes = vec![Plane {
        name: "floor".into(),
        t_world_plane: Pose::identity(),
        texture: Texture::Layout {
            layout: LayoutSource::Builtin("builtin".into()),
        },
    }];
    for k in 0..6 {
        let a = k as f64;
        planes.push(marker(
            "DICT_6X6_250",
            k,
            0.08,
            0.01,
            from_rvec_tvec(
                &Vector3::new(0.3 * a.sin(), 0.2 * a.cos(), 0.7 * a),
                &Vector3::new(0.4 + 0.2 * a, 0.5 + 0.1 * a, 0.05 + 0.02 * a),
            ),
        ));
    }
    let mut s = scene(camera, planes);
    s.t_world_camera = look_at(
        &Vector3::new(0.9, -0.6, 1.3),
        &Vector3::new(0.9, 0.9, 0.0),
        &Vector3::z(),
    );
    s
}

#[test]
fn corners_match_hand_written_lens_formulas() {
    for camera in cameras() {
        let s = busy_scene(camera);
        let twc = s.t_world_camera;
        let truth = Renderer::new(s, &Assets::new()).unwrap().truth(0, 0.0);
        assert_eq!(truth.markers.len(), 28 + 6);
        let mut checked = 0;
        for m in &truth.markers {
            for (k, c) in m.corners.iter().enumerate() {
                let Some(c) = c else { continue };
                let want = hand_project(&camera, &twc, m.corners_world[k]);
                assert!(
                    (c[0] - want[0]).abs() < 1e-6 && (c[1] - want[1]).abs() < 1e-6,
                    "{:?} marker {} corner {k}: {c:?} vs {want:?}",
                    camera.distortion,
                    m.id
                );
                checked += 1;
            }
        }
        assert!(checked > 60, "{checked}");
        assert!(truth.markers.iter().filter(|m| m.visible).count() > 10);
    }
}

#[test]
fn corners_world_follow_the_marker_frame_and_the_homography() {
    // For a pinhole camera the layout plane maps to the image by H = K [r1 r2 t].
    let camera = cameras()[0];
    let s = busy_scene(camera);
    let t_camera_world = s.t_world_camera.inverse();
    let truth = Renderer::new(s, &Assets::new()).unwrap().truth(0, 0.0);
    let rt = t_camera_world.to_homogeneous();
    let mut h = Matrix3::zeros();
    for r in 0..3 {
        h[(r, 0)] = rt[(r, 0)];
        h[(r, 1)] = rt[(r, 1)];
        h[(r, 2)] = rt[(r, 3)];
    }
    let h = camera.k_matrix() * h;
    let layout = builtin::builtin_arena();
    for (m, placed) in truth.markers.iter().zip(layout.placed_markers()) {
        assert_eq!(m.id, placed.id);
        assert_eq!(m.plane, 0);
        for k in 0..4 {
            let c = placed.corners[k];
            assert!((Point3::from(m.corners_world[k]) - c).norm() < 1e-12);
            let q = h * Vector3::new(c.x, c.y, 1.0);
            if let Some(px) = m.corners[k] {
                assert!((px[0] - q.x / q.z).abs() < 1e-6 && (px[1] - q.y / q.z).abs() < 1e-6);
            }
        }
        // TL is the marker frame's (−s/2, +s/2).
        let tl = m.t_world_marker * Point3::new(-m.side / 2.0, m.side / 2.0, 0.0);
        assert!((tl - Point3::from(m.corners_world[0])).norm() < 1e-12);
    }
}

#[test]
fn charuco_corners_have_opencv_ids() {
    let layout = Layout {
        name: "board".into(),
        dictionary: "DICT_4X4_50".into(),
        size: [0.3, 0.24],
        border_bits: 1,
        markers: vec![],
        grids: vec![],
        charuco: Some(CharucoSpec {
            squares_x: 5,
            squares_y: 4,
            square: 0.05,
            marker: 0.035,
            origin: [0.025, 0.02],
            first_id: 0,
            legacy: false,
        }),
        track: None,
        robot: None,
    };
    let plane = Plane {
        name: "board".into(),
        t_world_plane: facing_plane(-0.15, -0.12, 0.6),
        texture: Texture::Layout {
            layout: LayoutSource::Inline(Box::new(layout)),
        },
    };
    let s = scene(pinhole(640, 480, 600.0, 319.5, 239.5), vec![plane]);
    let truth = Renderer::new(s, &Assets::new()).unwrap().truth(0, 0.0);
    assert_eq!(truth.markers.len(), 10);
    assert_eq!(truth.charuco_corners.len(), 12);
    // Corner 0: one square right of and below the board's top-left, (0.075, 0.17) on the
    // sheet, i.e. world (-0.075, 0.05, -0.6) → u = 319.5 − 600·0.075/0.6.
    let c0 = &truth.charuco_corners[0];
    assert_eq!(c0.id, 0);
    let px = c0.pixel.unwrap();
    assert!((px[0] - (319.5 - 75.0)).abs() < 1e-9 && (px[1] - (239.5 - 50.0)).abs() < 1e-9);
    assert!(truth.charuco_corners.iter().all(|c| c.visible));
    // Corner ids run row by row: corner 1 is to the right of corner 0.
    assert!(truth.charuco_corners[1].pixel.unwrap()[0] > px[0]);
}

#[test]
fn camera_behind_everything_gives_an_empty_view_not_a_panic() {
    let mut s = busy_scene(cameras()[1]);
    // Looking up at the sky from above the floor.
    s.t_world_camera = look_at(
        &Vector3::new(0.9, 0.9, 1.0),
        &Vector3::new(0.9, 0.95, 3.0),
        &Vector3::y(),
    );
    s.camera = CameraModel::new(64, 48, 50.0, 50.0, 31.5, 23.5, s.camera.distortion).unwrap();
    let out = Renderer::new(s, &Assets::new()).unwrap().render().unwrap();
    assert!(out.truth.markers.iter().all(|m| !m.visible));
    assert!(
        out.truth
            .markers
            .iter()
            .all(|m| m.corners.iter().all(|c| c.is_none()))
    );
    // Everything is background: 0.5 reflectance → 127.5 → 128.
    assert!(out.image.as_bytes().iter().all(|&v| v == 128));
}

#[test]
fn bad_input_is_an_error_never_a_panic() {
    let good = busy_scene(cameras()[2]);
    let mut s = good.clone();
    s.planes[1].t_world_plane = Pose::from_parts(
        Translation3::new(f64::NAN, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
    let e = Renderer::new(s, &Assets::new()).unwrap_err().to_string();
    assert!(e.contains("planes[1].t_world_plane"), "{e}");

    let mut s = good.clone();
    s.planes.push(solid(0.0, 1.0, 0.5, Pose::identity()));
    let e = Renderer::new(s, &Assets::new()).unwrap_err().to_string();
    assert!(e.contains("planes[7].texture.size[0]"), "{e}");

    let mut s = good.clone();
    s.t_world_camera.translation.vector.z = f64::INFINITY;
    assert!(Renderer::new(s, &Assets::new()).is_err());

    let mut s = good.clone();
    s.planes
        .push(marker("DICT_4X4_50", 50, 0.1, 0.0, Pose::identity()));
    let e = Renderer::new(s, &Assets::new()).unwrap_err().to_string();
    assert!(e.contains("50"), "{e}");

    let mut r = Renderer::new(good.clone(), &Assets::new()).unwrap();
    assert!(r.set_plane_pose(99, Pose::identity()).is_err());
    let nan = Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0)),
    );
    assert!(r.set_camera_pose(nan).is_err());

    // Degenerate but valid: the camera inside a plane, and a plane seen edge-on.
    let mut s = good;
    s.camera = CameraModel::new(48, 32, 40.0, 40.0, 23.5, 15.5, s.camera.distortion).unwrap();
    s.t_world_camera = look_at(
        &Vector3::new(0.5, 0.5, 0.0),
        &Vector3::new(1.5, 0.5, 0.0),
        &Vector3::z(),
    );
    let out = Renderer::new(s, &Assets::new()).unwrap().render().unwrap();
    assert_eq!(out.image.width(), 48);
}
