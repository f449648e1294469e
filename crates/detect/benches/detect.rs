//! Detector throughput on fixed rendered frames, one thread: `cargo bench -p tagtrail-detect`.
//!
//! Frames (rendered in-process, deterministic): 1920x1080 with 12 DICT_6X6_250 markers of
//! 20-200 px at tilts up to 60° in front of a clutter wall, clean and degraded (blur, noise,
//! JPEG); and the same scene at 640x480 and 3840x2160. `bench/detect.sh` compares with OpenCV.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_detect::{Tracker, TrackerConfig};
use tagtrail_geometry::pose::look_at;
use tagtrail_geometry::{CameraModel, Distortion, Pose, Rng};
use tagtrail_image::GrayImage;
use tagtrail_markers::Dictionary;
use tagtrail_render::{
    Assets, ClutterSpec, Degradations, MarkerTexture, Plane, Renderer, Scene, Texture,
};

fn frame(width: u32, height: u32, degraded: bool) -> GrayImage {
    let fx = (width as f64 / 2.0) / (65f64.to_radians() / 2.0).tan();
    let camera = CameraModel::new(
        width,
        height,
        fx,
        fx,
        width as f64 / 2.0 - 0.5,
        height as f64 / 2.0 - 0.5,
        Distortion::brown_conrady(0.08, -0.15, 0.0, 0.0, 0.05),
    )
    .expect("camera");
    let facing = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    let mut planes = vec![Plane {
        name: "wall".into(),
        t_world_plane: Pose::from_parts(Translation3::new(-4.0, 5.0, -3.0), facing),
        texture: Texture::Clutter(ClutterSpec {
            size: [8.0, 6.0],
            seed: 7,
            count: 120,
            min_side: 0.04,
            max_side: 0.5,
        }),
    }];
    let mut rng = Rng::new(11);
    for k in 0..12 {
        let (col, row) = ((k % 4) as f64, (k / 4) as f64);
        let depth = 1.5;
        let px = 20.0 + 180.0 * (k as f64 / 11.0);
        let side = px * depth / fx * (width as f64 / 1920.0);
        let p = Vector3::new((col - 1.5) * 0.5, depth, (1.0 - row) * 0.42);
        let tilt = UnitQuaternion::from_euler_angles(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(0.0, std::f64::consts::TAU),
        );
        planes.push(Plane {
            name: format!("m{k}"),
            t_world_plane: Pose::from_parts(Translation3::from(p), facing * tilt),
            texture: Texture::Marker(MarkerTexture {
                dictionary: "DICT_6X6_250".into(),
                id: 10 * k,
                side,
                border_bits: 1,
                margin: side / 8.0,
            }),
        });
    }
    let mut degradations = Degradations::default();
    if degraded {
        degradations.blur_sigma = 1.0;
        degradations.noise_sigma = 4.0;
        degradations.jpeg_quality = Some(75);
    }
    let scene = Scene {
        camera,
        t_world_camera: look_at(&Vector3::zeros(), &Vector3::y(), &Vector3::z()),
        background: 0.5,
        planes,
        antialias: Default::default(),
        photometric: Default::default(),
        degradations,
        seed: 3,
    };
    Renderer::new(scene, &Assets::new())
        .expect("scene")
        .render()
        .expect("render")
        .image
}

fn bench(c: &mut Criterion) {
    let detector = Detector::new(
        DetectConfig::default(),
        vec![Dictionary::predefined("DICT_6X6_250").expect("dict")],
    )
    .expect("detector");
    let mut group = c.benchmark_group("detect");
    group.sample_size(20);
    for (name, w, h, degraded) in [
        ("480p_clean", 640, 480, false),
        ("1080p_clean", 1920, 1080, false),
        ("1080p_degraded", 1920, 1080, true),
        ("4k_clean", 3840, 2160, false),
    ] {
        let img = frame(w, h, degraded);
        let found = detector.detect(&img).len();
        eprintln!("{name}: {found} of 12 markers found");
        group.throughput(Throughput::Elements((w * h) as u64));
        group.bench_function(name, |b| {
            b.iter(|| detector.detect(std::hint::black_box(&img)))
        });
        if name == "1080p_clean" {
            // Video mode on a still scene: windows around the markers, the whole frame every
            // 10th frame (the default), amortised.
            let mut tracker = Tracker::new(detector.clone(), TrackerConfig::default());
            group.bench_function("1080p_clean_tracked", |b| {
                b.iter(|| tracker.detect(std::hint::black_box(&img)))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
