//! Determinism, degradation statistics, and sequences.

mod common;

use common::*;
use nalgebra::{Point3, Vector3};
use tagtrail_geometry::Pose;
use tagtrail_render::{
    Assets, ClutterSpec, Degradations, Plane, Renderer, Sequence, SequenceSpec, Texture,
};

fn gray_card_scene(level: f64) -> tagtrail_render::Scene {
    scene(
        pinhole(200, 150, 150.0, 99.5, 74.5),
        vec![solid(4.0, 4.0, level, facing_plane(-2.0, -2.0, 1.0))],
    )
}

fn std_of_difference(a: &[u8], b: &[u8]) -> f64 {
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| x as f64 - y as f64)
        .collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt()
}

#[test]
fn noise_has_the_requested_sigma() {
    let clean = Renderer::new(gray_card_scene(0.5), &Assets::new())
        .unwrap()
        .render()
        .unwrap();
    // Read noise alone: σ = 4 DN (quantisation adds 1/12 DN², i.e. 0.01 DN).
    let mut s = gray_card_scene(0.5);
    s.degradations = Degradations {
        noise_sigma: 4.0,
        ..Default::default()
    };
    let noisy = Renderer::new(s, &Assets::new()).unwrap().render().unwrap();
    let sd = std_of_difference(noisy.image.as_bytes(), clean.image.as_bytes());
    assert!((sd - 4.0).abs() < 0.1, "read noise σ {sd}");
    // Shot noise: variance 0.5 per DN at 127.5 DN → σ = 7.98.
    let mut s = gray_card_scene(0.5);
    s.degradations = Degradations {
        shot_noise: 0.5,
        ..Default::default()
    };
    let noisy = Renderer::new(s, &Assets::new()).unwrap().render().unwrap();
    let sd = std_of_difference(noisy.image.as_bytes(), clean.image.as_bytes());
    assert!(
        (sd - (0.5f64 * 127.5).sqrt()).abs() < 0.2,
        "shot noise σ {sd}"
    );
}

#[test]
fn same_seed_same_bytes_threads_or_not() {
    let mut s = scene(
        pinhole(160, 120, 140.0, 80.3, 59.1),
        vec![
            marker("DICT_5X5_250", 4, 0.3, 0.05, facing_plane(-0.1, 0.0, 1.2)),
            Plane {
                name: "clutter".into(),
                t_world_plane: facing_plane(-1.0, -1.0, 1.5),
                texture: Texture::Clutter(ClutterSpec {
                    size: [2.0, 2.0],
                    seed: 3,
                    count: 40,
                    min_side: 0.05,
                    max_side: 0.3,
                }),
            },
        ],
    );
    s.degradations = Degradations {
        blur_sigma: 0.8,
        motion_length: 3.0,
        motion_angle: 0.3,
        noise_sigma: 2.0,
        shot_noise: 0.1,
        jpeg_quality: Some(80),
    };
    let a = Renderer::new(s.clone(), &Assets::new())
        .unwrap()
        .render()
        .unwrap();
    let b = Renderer::new(s.clone(), &Assets::new())
        .unwrap()
        .render()
        .unwrap();
    let mut r = Renderer::new(s.clone(), &Assets::new()).unwrap();
    r.set_parallel(true);
    let c = r.render().unwrap();
    assert_eq!(a.image.as_bytes(), b.image.as_bytes());
    assert_eq!(
        a.image.as_bytes(),
        c.image.as_bytes(),
        "threads do not change the bytes"
    );
    assert_eq!(a.truth, c.truth);
    s.seed = 2;
    let d = Renderer::new(s, &Assets::new()).unwrap().render().unwrap();
    assert_ne!(
        a.image.as_bytes(),
        d.image.as_bytes(),
        "another seed, other noise"
    );
    // Another frame of the same scene draws other noise too.
    let e = Renderer::new(gray_card_scene(0.5), &Assets::new()).unwrap();
    let _ = e.render_frame(1, 0.1).unwrap();
}

#[test]
fn blur_widens_edges_by_sigma_and_jpeg_stays_close() {
    // A black half over a white card: the 8-bit row profile's 16%→84% rise spans ≈ 2σ.
    let planes = vec![
        solid(4.0, 4.0, 1.0, facing_plane(-2.0, -2.0, 2.0)),
        solid(1.0, 2.0, 0.0, facing_plane(-1.0, -1.0, 1.0)),
    ];
    let mut s = scene(pinhole(100, 20, 100.0, 49.5, 9.5), planes);
    s.degradations.blur_sigma = 3.0;
    let out = Renderer::new(s.clone(), &Assets::new())
        .unwrap()
        .render()
        .unwrap();
    let row: Vec<f64> = (0..100)
        .map(|x| out.image.get(x, 10) as f64 / 255.0)
        .collect();
    let cross = |level: f64| {
        let i = row.iter().position(|&v| v >= level).unwrap();
        (i - 1) as f64 + (level - row[i - 1]) / (row[i] - row[i - 1])
    };
    let width = cross(0.8413) - cross(0.1587);
    assert!((width - 6.0).abs() < 0.3, "2σ = {width}");
    s.degradations.blur_sigma = 0.0;
    s.degradations.jpeg_quality = Some(90);
    let sharp = Renderer::new(s.clone(), &Assets::new())
        .unwrap()
        .render()
        .unwrap();
    s.degradations.jpeg_quality = None;
    let exact = Renderer::new(s, &Assets::new()).unwrap().render().unwrap();
    let mse = exact
        .image
        .as_bytes()
        .iter()
        .zip(sharp.image.as_bytes())
        .map(|(&a, &b)| (a as f64 - b as f64).powi(2))
        .sum::<f64>()
        / 2000.0;
    let psnr = 10.0 * (255.0f64 * 255.0 / mse).log10();
    assert!(mse > 0.0 && psnr > 30.0, "PSNR {psnr}");
}

const TRIPOD: &str = r#"
fps = 10
[scene]
t_world_camera = { eye = [0.9, -0.9, 1.6], target = [0.9, 0.7, 0.0] }
[scene.camera]
width = 320
height = 240
fx = 260.0
fy = 260.0
cx = 159.5
cy = 119.5
[[scene.plane]]
name = "floor"
t_world_plane = { rvec = [0, 0, 0], tvec = [0, 0, 0] }
texture = { kind = "layout", layout = "builtin" }
[motion]
kind = "tripod"
branches = [0, 1]
speed = 0.5
"#;

#[test]
fn tripod_robot_drives_the_track_heading_forward() {
    let spec: SequenceSpec = toml::from_str(TRIPOD).unwrap();
    let seq = Sequence::new(spec, &Assets::new()).unwrap();
    // Route: 0.9 m straight + π·0.3/2 arc + 0.4 m straight = 1.771 m at 0.5 m/s, 10 fps.
    let length = 0.9 + std::f64::consts::PI * 0.15 + 0.4;
    assert_eq!(seq.frames(), (length / 0.5 * 10.0).floor() as usize + 1);
    let mut n = 0;
    for frame in seq.take(12) {
        let f = frame.unwrap();
        assert_eq!(f.index, n);
        assert!((f.timestamp - n as f64 / 10.0).abs() < 1e-12);
        let robot = f.truth.robot.clone().unwrap();
        assert!((robot.distance - 0.05 * n as f64).abs() < 1e-12);
        let m = f
            .truth
            .markers
            .iter()
            .find(|m| m.plane == robot.plane)
            .unwrap();
        assert_eq!((m.dictionary.as_str(), m.id), ("DICT_7X7_50", 0));
        // Marker at the robot's height, its top edge (marker +y) pointing forward.
        let c = m.t_world_marker.translation.vector;
        assert!((c.z - 0.105).abs() < 1e-12);
        let forward = robot.t_world_robot.transform_vector(&Vector3::x());
        let up_edge = m.t_world_marker.transform_vector(&Vector3::y());
        assert!((forward - up_edge).norm() < 1e-12);
        if n < 10 {
            // On the first straight (y = 0.25) heading +x.
            assert!((c.y - 0.25).abs() < 1e-9 && (forward - Vector3::x()).norm() < 1e-9);
            assert!((c.x - (0.30 + 0.05 * n as f64)).abs() < 1e-9);
        }
        assert!(m.visible, "frame {n}");
        n += 1;
    }
    assert_eq!(n, 12);
}

#[test]
fn sweep_frames_stream_and_repeat() {
    let text = TRIPOD.replace("fps = 10", "fps = 10\nframes = 4").replace(
        "kind = \"tripod\"\nbranches = [0, 1]\nspeed = 0.5",
        "kind = \"sweep\"\ntarget = [0.9, 0.9, 0.0]\ndistance = [1.5, 2.2]\nseed = 9",
    );
    let spec: SequenceSpec = toml::from_str(&text).unwrap();
    let a: Vec<_> = Sequence::new(spec.clone(), &Assets::new())
        .unwrap()
        .map(|f| f.unwrap())
        .collect();
    let b: Vec<_> = Sequence::new(spec.clone(), &Assets::new())
        .unwrap()
        .map(|f| f.unwrap())
        .collect();
    assert_eq!(a.len(), 4);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.image.as_bytes(), y.image.as_bytes());
        assert_eq!(x.truth, y.truth);
    }
    assert_ne!(a[0].truth.t_world_camera, a[1].truth.t_world_camera);
    // The arena centre stays in view.
    for f in &a {
        let p = f.truth.t_world_camera.inverse() * Point3::new(0.9, 0.9, 0.0);
        assert!(p.z > 0.0);
        assert!(f.truth.markers.iter().filter(|m| m.visible).count() >= 4);
    }
    let mut no_frames = spec;
    no_frames.frames = None;
    let e = Sequence::new(no_frames, &Assets::new()).unwrap_err();
    assert!(e.to_string().contains("frames"), "{e}");
    let _ = Pose::identity();
}
