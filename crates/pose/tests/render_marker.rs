//! Single-marker pose on renders with exact truth: the renderer draws a marker at 1, 2 and 4 m
//! under a range of tilts through a distorted lens, the detector finds its corners, and
//! `solve_square` must (a) never return the flipped IPPE solution when the solution nearer the
//! truth explains the corners at least twice as well, and (b) keep the translation error
//! within the bounds below. The table of errors in millimetres is printed (`--nocapture`).

use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_geometry::nalgebra::{Point2, UnitQuaternion, Vector3};
use tagtrail_geometry::{CameraModel, Distortion, Pose};
use tagtrail_markers::Dictionary;
use tagtrail_pose::solve_square;
use tagtrail_render::scene::{MarkerTexture, Plane, Texture};
use tagtrail_render::{Degradations, Renderer, Scene};

const SIDE: f64 = 0.12;

fn camera() -> CameraModel {
    CameraModel::new(
        1280,
        720,
        980.0,
        982.0,
        641.3,
        359.2,
        Distortion::brown_conrady(0.11, -0.28, 0.0007, -0.0004, 0.12),
    )
    .unwrap()
}

fn scene(t_camera_marker: Pose) -> Scene {
    Scene {
        camera: camera(),
        t_world_camera: Pose::identity(),
        background: 0.45,
        planes: vec![Plane {
            name: "marker".into(),
            t_world_plane: t_camera_marker,
            texture: Texture::Marker(MarkerTexture {
                dictionary: "DICT_6X6_250".into(),
                id: 23,
                side: SIDE,
                border_bits: 1,
                margin: 0.03,
            }),
        }],
        antialias: Default::default(),
        photometric: Default::default(),
        degradations: Degradations {
            blur_sigma: 0.5,
            noise_sigma: 1.0,
            ..Default::default()
        },
        seed: 3,
    }
}

#[test]
fn marker_pose_on_renders() {
    let detector = Detector::new(
        DetectConfig::default(),
        vec![Dictionary::predefined("DICT_6X6_250").unwrap()],
    )
    .unwrap();
    // Facing the camera: marker z towards −z of the camera, its top edge up in the image.
    let facing = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    println!("distance  tilt°  offset   |Δt| mm   Δangle°  ambiguity");
    let mut worst = [0.0f64; 3];
    let mut flips_checked = 0;
    for (di, &d) in [1.0f64, 2.0, 4.0].iter().enumerate() {
        for &tilt_deg in &[0.0f64, 10.0, 25.0, 40.0, 55.0] {
            for (k, &offset) in [0.0f64, 0.25].iter().enumerate() {
                let axis = if k == 0 {
                    Vector3::y_axis()
                } else {
                    Vector3::x_axis()
                };
                let tilt = UnitQuaternion::from_axis_angle(&axis, tilt_deg.to_radians());
                let t = Vector3::new(offset * d, -0.4 * offset * d, d);
                let truth = Pose::from_parts(t.into(), tilt * facing);
                let out = Renderer::new(scene(truth), &Default::default())
                    .unwrap()
                    .render()
                    .unwrap();
                let dets = detector.detect(&out.image);
                let det = dets
                    .iter()
                    .find(|m| m.id == 23)
                    .unwrap_or_else(|| panic!("marker not detected at {d} m, tilt {tilt_deg}°"));
                let corners: [Point2<f64>; 4] = det.corners;
                let pose = solve_square(&camera(), SIDE, &corners).unwrap();
                let err = |p: &Pose| {
                    (
                        (p.translation.vector - truth.translation.vector).norm(),
                        p.rotation.angle_to(&truth.rotation),
                    )
                };
                let (dt, dr) = err(&pose.best.t_camera_object);
                let (_, dr_alt) = err(&pose.alternative.t_camera_object);
                // Which solution is the true one, and how much better does it explain the corners?
                let (true_rms, other_rms, chose_true) = if dr <= dr_alt {
                    (pose.best.rms, pose.alternative.rms, true)
                } else {
                    (pose.alternative.rms, pose.best.rms, false)
                };
                if other_rms >= 2.0 * true_rms {
                    flips_checked += 1;
                    assert!(
                        chose_true,
                        "flipped solution returned at {d} m tilt {tilt_deg}°: true rms {true_rms}, other {other_rms}"
                    );
                }
                worst[di] = worst[di].max(dt);
                println!(
                    "{d:6.1} m {tilt_deg:6.0} {offset:6.2}  {:9.2} {:9.3} {:10.2}",
                    dt * 1e3,
                    dr.to_degrees(),
                    pose.ambiguity
                );
            }
        }
    }
    println!(
        "worst translation error of the returned pose: 1 m {:.2} mm, 2 m {:.2} mm, 4 m {:.2} mm; {flips_checked} unambiguous cases checked",
        worst[0] * 1e3,
        worst[1] * 1e3,
        worst[2] * 1e3
    );
    assert!(
        flips_checked >= 10,
        "too few unambiguous cases to test the choice"
    );
    // Depth error of a 12 cm marker grows with the square of the distance (measured: 0.34,
    // 0.47 and 10.6 mm).
    for (w, bound) in worst.iter().zip([0.002, 0.005, 0.03]) {
        assert!(*w < bound, "translation error {w} m over {bound} m");
    }
}
