//! Bad input is a clear error naming the view, never a panic or a silently wrong camera:
//! too few views, mixed resolutions, all boards parallel, non-planar or non-finite points.

use tagtrail_calib::{
    CalibConfig, CalibError, Correspondence, View, calibrate, chessboard_object_points,
};
use tagtrail_geometry::nalgebra::{UnitQuaternion, Vector3};
use tagtrail_geometry::{CameraModel, Distortion, Pose};

fn camera() -> CameraModel {
    CameraModel::new(
        640,
        480,
        520.0,
        521.0,
        320.5,
        240.2,
        Distortion::brown_conrady(-0.2, 0.05, 0.0, 0.0, 0.0),
    )
    .unwrap()
}

fn view(name: &str, t_camera_board: Pose) -> View {
    let cam = camera();
    let obj = chessboard_object_points(9, 6, 0.025);
    View {
        name: name.into(),
        width: 640,
        height: 480,
        points: obj
            .iter()
            .enumerate()
            .map(|(id, p)| Correspondence {
                id,
                object: *p,
                image: cam.project(&(t_camera_board * p)).unwrap(),
            })
            .collect(),
    }
}

fn tilted(ax: f64, ay: f64, x: f64) -> Pose {
    let r = UnitQuaternion::from_euler_angles(ax, ay, 0.1);
    Pose::from_parts(Vector3::new(x - 0.1, -0.06, 0.5).into(), r)
}

#[test]
fn exact_views_give_the_exact_camera() {
    let views: Vec<View> = (0..6)
        .map(|k| {
            view(
                &format!("v{k}"),
                tilted(
                    0.3 * (k as f64 - 2.5) / 2.5,
                    0.25 * ((k % 3) as f64 - 1.0),
                    0.02 * k as f64,
                ),
            )
        })
        .collect();
    let c = calibrate(views, &CalibConfig::default()).unwrap();
    assert!(
        (c.camera.fx - 520.0).abs() < 1e-6 && (c.camera.cy - 240.2).abs() < 1e-6,
        "{:?}",
        c.camera
    );
    assert!(c.rms < 1e-6);
}

#[test]
fn too_few_views() {
    let e = calibrate(
        vec![view("only.png", tilted(0.3, 0.2, 0.0))],
        &CalibConfig::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            CalibError::TooFewViews {
                needed: 3,
                got: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = calibrate(vec![], &CalibConfig::default()).unwrap_err();
    assert!(matches!(e, CalibError::TooFewViews { got: 0, .. }));
}

#[test]
fn mixed_resolutions_name_the_view() {
    let mut views: Vec<View> = (0..4)
        .map(|k| view(&format!("v{k}.png"), tilted(0.1 * k as f64, 0.2, 0.0)))
        .collect();
    views[2].width = 1280;
    let e = calibrate(views, &CalibConfig::default()).unwrap_err();
    assert!(
        e.to_string().contains("v2.png") && e.to_string().contains("same size"),
        "{e}"
    );
}

#[test]
fn parallel_boards_are_degenerate() {
    // Same orientation, different positions and distances: the focal length is not observable.
    let r = UnitQuaternion::from_euler_angles(0.3, 0.2, 0.1);
    let views: Vec<View> = (0..5)
        .map(|k| {
            view(
                &format!("p{k}"),
                Pose::from_parts(
                    Vector3::new(-0.1 + 0.02 * k as f64, -0.05, 0.45 + 0.05 * k as f64).into(),
                    r,
                ),
            )
        })
        .collect();
    let e = calibrate(views, &CalibConfig::default()).unwrap_err();
    assert!(matches!(e, CalibError::Degenerate { .. }), "{e}");
    assert!(e.to_string().contains("parallel"), "{e}");
}

#[test]
fn non_planar_and_non_finite_points_name_the_view() {
    let mut views: Vec<View> = (0..4)
        .map(|k| view(&format!("v{k}"), tilted(0.1 * k as f64, 0.2, 0.0)))
        .collect();
    views[1].points[3].object.z = 0.01;
    let e = calibrate(views.clone(), &CalibConfig::default()).unwrap_err();
    assert!(
        e.to_string().contains("v1") && e.to_string().contains("planar"),
        "{e}"
    );
    views[1].points[3].object.z = 0.0;
    views[3].points[0].image.x = f64::NAN;
    let e = calibrate(views, &CalibConfig::default()).unwrap_err();
    assert!(
        e.to_string().contains("v3") && e.to_string().contains("not finite"),
        "{e}"
    );
}
