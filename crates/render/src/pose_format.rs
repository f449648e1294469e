//! How a pose is written in scene, sequence and truth files.
//!
//! Written as `{ rvec = [..], tvec = [..] }` (OpenCV's rotation vector, radians, and translation,
//! metres). Read from any one of:
//! - `{ rvec, tvec }`;
//! - `{ translation, rpy }`: `rpy = [roll, pitch, yaw]` radians, `R = Rz(yaw)·Ry(pitch)·Rx(roll)`
//!   (ROS's fixed-axis convention);
//! - `{ eye, target, up }` (`up` defaults to world +z): the camera convention of
//!   [`look_at`], z from `eye` towards `target`, y down the image. Meant for `t_world_camera`.
//!
//! Use with `#[serde(with = "crate::pose_format")]` on a [`Pose`] field.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use tagtrail_geometry::Pose;
use tagtrail_geometry::pose::{from_rvec_tvec, look_at, rvec};

/// The written form.
#[derive(Serialize)]
struct Written {
    rvec: [f64; 3],
    tvec: [f64; 3],
}

/// Every accepted field; exactly one group must be present.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Read {
    rvec: Option<[f64; 3]>,
    tvec: Option<[f64; 3]>,
    translation: Option<[f64; 3]>,
    rpy: Option<[f64; 3]>,
    eye: Option<[f64; 3]>,
    target: Option<[f64; 3]>,
    up: Option<[f64; 3]>,
}

/// Writes `{ rvec, tvec }`.
pub fn serialize<S: Serializer>(pose: &Pose, s: S) -> Result<S::Ok, S::Error> {
    let r = rvec(pose);
    let t = pose.translation.vector;
    Written {
        rvec: [r.x, r.y, r.z],
        tvec: [t.x, t.y, t.z],
    }
    .serialize(s)
}

/// Reads any of the accepted forms.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Pose, D::Error> {
    let r = Read::deserialize(d)?;
    to_pose(r).map_err(serde::de::Error::custom)
}

fn to_pose(r: Read) -> Result<Pose, &'static str> {
    let v = |a: [f64; 3]| Vector3::new(a[0], a[1], a[2]);
    match r {
        Read {
            rvec: Some(rv),
            tvec: Some(tv),
            translation: None,
            rpy: None,
            eye: None,
            target: None,
            up: None,
        } => Ok(from_rvec_tvec(&v(rv), &v(tv))),
        Read {
            rvec: None,
            tvec: None,
            translation: Some(t),
            rpy,
            eye: None,
            target: None,
            up: None,
        } => {
            let [roll, pitch, yaw] = rpy.unwrap_or([0.0; 3]);
            Ok(Isometry3::from_parts(
                Translation3::from(v(t)),
                UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            ))
        }
        Read {
            rvec: None,
            tvec: None,
            translation: None,
            rpy: None,
            eye: Some(eye),
            target: Some(target),
            up,
        } => {
            let (eye, target, up) = (v(eye), v(target), v(up.unwrap_or([0.0, 0.0, 1.0])));
            let gap = (target - eye).norm();
            if gap.is_nan() || gap <= 0.0 {
                return Err("pose `eye` and `target` must differ");
            }
            Ok(look_at(&eye, &target, &up))
        }
        _ => Err(
            "a pose is one of { rvec, tvec }, { translation, rpy }, or { eye, target, up } (up optional)",
        ),
    }
}

/// True when every number of the pose is finite.
pub fn is_finite(pose: &Pose) -> bool {
    pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.coords.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, Deserialize)]
    struct Holder {
        #[serde(with = "super")]
        pose: Pose,
    }

    #[test]
    fn all_forms_read_and_rvec_tvec_round_trips() {
        let h: Holder =
            serde_json::from_str(r#"{"pose":{"rvec":[0.1,-0.2,0.3],"tvec":[1,2,3]}}"#).unwrap();
        let back: Holder = serde_json::from_str(&serde_json::to_string(&h).unwrap()).unwrap();
        assert!((back.pose.to_homogeneous() - h.pose.to_homogeneous()).norm() < 1e-12);

        let h: Holder =
            toml::from_str("pose = { translation = [1, 0, 0], rpy = [0, 0, 1.5707963267948966] }")
                .unwrap();
        let x = h.pose.transform_vector(&Vector3::x());
        assert!((x - Vector3::y()).norm() < 1e-12, "yaw turns x onto y");

        let h: Holder = toml::from_str("pose = { eye = [0, -2, 1], target = [0, 0, 0] }").unwrap();
        let z = h.pose.transform_vector(&Vector3::z());
        assert!((z - Vector3::new(0.0, 2.0, -1.0).normalize()).norm() < 1e-12);

        for bad in [
            "pose = { rvec = [0, 0, 0] }",
            "pose = { rvec = [0, 0, 0], tvec = [0, 0, 0], eye = [0, 0, 0] }",
            "pose = { eye = [0, 0, 0], target = [0, 0, 0] }",
            "pose = { tvec = [0, 0, 0], rvecs = [0, 0, 0] }",
        ] {
            assert!(toml::from_str::<Holder>(bad).is_err(), "{bad}");
        }
    }
}
