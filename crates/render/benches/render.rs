//! Render throughput on one thread: `cargo bench -p tagtrail-render`.
//!
//! Scenes (1920×1080, default anti-aliasing, no degradations):
//! - `20_markers_distorted`: 20 markers at various poses and distances in front of a clutter
//!   wall, through a Brown-Conrady lens (the target: under 1 s per frame on one core);
//! - `20_markers_pinhole`: the same without distortion;
//! - `arena_floor`: the built-in arena layout (28 markers and the track) seen obliquely.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tagtrail_geometry::pose::look_at;
use tagtrail_geometry::{CameraModel, Distortion, Pose};
use tagtrail_render::{
    Antialias, Assets, ClutterSpec, Degradations, LayoutSource, MarkerTexture, Photometric, Plane,
    Renderer, Scene, Texture,
};

const DICTS: [&str; 4] = [
    "DICT_4X4_50",
    "DICT_5X5_250",
    "DICT_6X6_250",
    "DICT_APRILTAG_36h11",
];

fn camera(distortion: Distortion) -> CameraModel {
    CameraModel::new(1920, 1080, 1450.0, 1452.0, 955.3, 541.7, distortion).expect("valid camera")
}

/// 20 markers spread over the view at 0.6-2.5 m, tilted up to ±50°, in front of a wall.
fn markers_scene(distortion: Distortion) -> Scene {
    // Camera at the origin looking along world +y, world +z up the image.
    let t_world_camera = look_at(&Vector3::zeros(), &Vector3::y(), &Vector3::z());
    let mut planes = vec![Plane {
        name: "wall".into(),
        t_world_plane: Pose::from_parts(
            Translation3::new(-3.0, 3.0, -2.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        ),
        texture: Texture::Clutter(ClutterSpec {
            size: [6.0, 4.0],
            seed: 1,
            count: 60,
            min_side: 0.05,
            max_side: 0.4,
        }),
    }];
    for k in 0..20 {
        let (col, row) = ((k % 5) as f64, (k / 5) as f64);
        let depth = 0.6 + 0.1 * k as f64;
        let x = (col - 2.0) * 0.3 * depth;
        let z = (row - 1.5) * 0.22 * depth;
        let facing =
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let tilt = UnitQuaternion::from_euler_angles(
            0.8 * (k as f64 * 0.7).sin(),
            0.8 * (k as f64 * 1.3).cos(),
            0.4 * k as f64,
        );
        planes.push(Plane {
            name: format!("m{k}"),
            t_world_plane: Pose::from_parts(Translation3::new(x, depth, z), facing * tilt),
            texture: Texture::Marker(MarkerTexture {
                dictionary: DICTS[k % 4].into(),
                id: k,
                side: 0.1,
                border_bits: 1,
                margin: 0.01,
            }),
        });
    }
    Scene {
        camera: camera(distortion),
        t_world_camera,
        background: 0.4,
        planes,
        antialias: Antialias::default(),
        photometric: Photometric::default(),
        degradations: Degradations::default(),
        seed: 0,
    }
}

fn arena_scene() -> Scene {
    Scene {
        camera: camera(Distortion::brown_conrady(
            0.12, -0.31, 0.0008, -0.0005, 0.17,
        )),
        t_world_camera: look_at(
            &Vector3::new(0.9, -0.8, 1.5),
            &Vector3::new(0.9, 0.9, 0.0),
            &Vector3::z(),
        ),
        background: 0.4,
        planes: vec![Plane {
            name: "floor".into(),
            t_world_plane: Pose::identity(),
            texture: Texture::Layout {
                layout: LayoutSource::Builtin("builtin".into()),
            },
        }],
        antialias: Antialias::default(),
        photometric: Photometric::default(),
        degradations: Degradations::default(),
        seed: 0,
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("render_1080p");
    g.sample_size(10);
    g.throughput(Throughput::Elements(1920 * 1080));
    let distorted = Distortion::brown_conrady(0.12, -0.31, 0.0008, -0.0005, 0.17);
    for (name, scene) in [
        ("20_markers_distorted", markers_scene(distorted)),
        ("20_markers_pinhole", markers_scene(Distortion::None)),
        ("arena_floor", arena_scene()),
    ] {
        let r = Renderer::new(scene, &Assets::new()).expect("bench scene is valid");
        let first = r.render().expect("renders");
        let visible = first.truth.markers.iter().filter(|m| m.visible).count();
        eprintln!("{name}: {visible} markers visible, {:?}", first.stats);
        g.bench_function(name, |b| b.iter(|| r.render().expect("renders")));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
