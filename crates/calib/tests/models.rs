//! Every lens model and flag on exact synthetic correspondences (points projected through the
//! true camera, no noise): the solve must return the true camera, and fixed parameters must
//! stay at their fixed values.

use tagtrail_calib::{
    CalibConfig, Correspondence, LensModel, ModelFlags, View, calibrate, chessboard_object_points,
};
use tagtrail_geometry::nalgebra::{UnitQuaternion, Vector3};
use tagtrail_geometry::{CameraModel, Distortion, Pose};

fn views(cam: &CameraModel) -> Vec<View> {
    let obj = chessboard_object_points(11, 8, 0.03);
    (0..9)
        .map(|k| {
            let (a, b) = (0.35 * ((k % 3) as f64 - 1.0), 0.3 * ((k / 3) as f64 - 1.0));
            let r = UnitQuaternion::from_euler_angles(a, b, 0.2 * k as f64);
            let c = r * Vector3::new(0.15, 0.105, 0.0);
            let t = Pose::from_parts((Vector3::new(0.04 * a, 0.03 * b, 0.42) - c).into(), r);
            View {
                name: format!("v{k}"),
                width: cam.width,
                height: cam.height,
                points: obj
                    .iter()
                    .enumerate()
                    .map(|(id, p)| Correspondence {
                        id,
                        object: *p,
                        image: cam.project(&(t * p)).unwrap(),
                    })
                    .collect(),
            }
        })
        .collect()
}

fn solve(cam: &CameraModel, flags: ModelFlags) -> CameraModel {
    let c = calibrate(
        views(cam),
        &CalibConfig {
            flags,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(c.rms < 1e-5, "rms {}", c.rms);
    c.camera
}

#[test]
fn rational_and_fisheye_models_are_recovered() {
    let rational = CameraModel::new(
        800,
        600,
        610.0,
        612.0,
        401.5,
        298.2,
        Distortion::BrownConrady {
            k1: 0.3,
            k2: -0.05,
            p1: 0.001,
            p2: -0.0005,
            k3: 0.01,
            k4: 0.25,
            k5: 0.01,
            k6: 0.0,
        },
    )
    .unwrap();
    let c = solve(
        &rational,
        ModelFlags {
            lens: LensModel::Rational,
            ..Default::default()
        },
    );
    assert!(
        (c.fx - 610.0).abs() < 1e-4 && (c.cy - 298.2).abs() < 1e-4,
        "{c:?}"
    );
    let fisheye = CameraModel::new(
        800,
        600,
        300.0,
        300.5,
        399.0,
        301.0,
        Distortion::KannalaBrandt {
            k1: -0.02,
            k2: 0.01,
            k3: -0.003,
            k4: 0.0005,
        },
    )
    .unwrap();
    let c = solve(
        &fisheye,
        ModelFlags {
            lens: LensModel::Fisheye,
            ..Default::default()
        },
    );
    assert!(
        (c.fx - 300.0).abs() < 1e-4 && (c.fy - 300.5).abs() < 1e-4,
        "{c:?}"
    );
    let Distortion::KannalaBrandt { k1, .. } = c.distortion else {
        panic!("fisheye expected")
    };
    assert!((k1 + 0.02).abs() < 1e-5);
}

#[test]
fn flags_hold_their_parameters() {
    let cam = CameraModel::new(
        800,
        600,
        610.0,
        610.0,
        399.5,
        299.5,
        Distortion::brown_conrady(-0.25, 0.08, 0.0, 0.0, 0.0),
    )
    .unwrap();
    let flags = ModelFlags {
        fix_aspect_ratio: true,
        fix_principal_point: true,
        zero_tangential: true,
        fix_k3: true,
        ..Default::default()
    };
    let c = solve(&cam, flags);
    assert_eq!((c.cx, c.cy), (399.5, 299.5));
    assert_eq!(c.fx, c.fy);
    assert!((c.fx - 610.0).abs() < 1e-5);
    let co = c.distortion.coefficients();
    assert_eq!((co[2], co[3], co[4]), (0.0, 0.0, 0.0));
    assert!((co[0] + 0.25).abs() < 1e-7);
    // The σ report marks the fixed parameters.
    let report = calibrate(
        views(&cam),
        &CalibConfig {
            flags,
            ..Default::default()
        },
    )
    .unwrap();
    let fixed: Vec<&str> = report
        .sigmas
        .iter()
        .filter(|s| s.fixed)
        .map(|s| s.name.as_str())
        .collect();
    assert_eq!(fixed, ["cx", "cy", "p1", "p2", "k3"]);
}
