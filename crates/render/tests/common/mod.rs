//! Scene builders shared by the integration tests.
#![allow(dead_code)]

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tagtrail_geometry::{CameraModel, Distortion, Pose};
use tagtrail_render::{Antialias, Degradations, MarkerTexture, Photometric, Plane, Scene, Texture};

/// A pinhole camera `w×h` with focal `f` and the principal point at `(cx, cy)`.
pub fn pinhole(w: u32, h: u32, f: f64, cx: f64, cy: f64) -> CameraModel {
    CameraModel::new(w, h, f, f, cx, cy, Distortion::None).unwrap()
}

/// A camera at the world origin looking along world −z, with world +y up the image and
/// world +x to its right: a world point `(X, Y, −d)` is seen at `(cx + f·X/d, cy − f·Y/d)`.
pub fn camera_at_origin() -> Pose {
    // Camera y (down the image) is world −y: a half turn about x.
    Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

/// A plane at depth `z` in front of [`camera_at_origin`], facing it, with its x to the image
/// right and y up the image, origin at `(x, y)` in world metres.
pub fn facing_plane(x: f64, y: f64, z: f64) -> Pose {
    // Camera looks along world −z (half turn about x maps camera z to world −z).
    Pose::from_parts(Translation3::new(x, y, -z), UnitQuaternion::identity())
}

/// Scene with a camera at the origin, ink 0 and paper 1 under exposure 1 (so DN = 255·r).
pub fn scene(camera: CameraModel, planes: Vec<Plane>) -> Scene {
    Scene {
        camera,
        t_world_camera: camera_at_origin(),
        background: 0.5,
        planes,
        antialias: Antialias::default(),
        photometric: Photometric {
            ink: 0.0,
            paper: 1.0,
            ..Photometric::default()
        },
        degradations: Degradations::default(),
        seed: 1,
    }
}

/// A marker plane.
pub fn marker(dictionary: &str, id: usize, side: f64, margin: f64, pose: Pose) -> Plane {
    Plane {
        name: format!("{dictionary}/{id}"),
        t_world_plane: pose,
        texture: Texture::Marker(MarkerTexture {
            dictionary: dictionary.into(),
            id,
            side,
            border_bits: 1,
            margin,
        }),
    }
}

/// A solid plane `[0, w] × [0, h]`.
pub fn solid(w: f64, h: f64, level: f64, pose: Pose) -> Plane {
    Plane {
        name: String::new(),
        t_world_plane: pose,
        texture: Texture::Solid {
            size: [w, h],
            level,
        },
    }
}
