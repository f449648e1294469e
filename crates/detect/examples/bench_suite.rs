//! Renders the fixed detection benchmark suite: `cargo run --release -p tagtrail-detect
//! --example bench_suite -- OUT_DIR [--quick] [--holdout N]`. Each set is a folder of PNGs plus
//! `truth.jsonl` (one line per image: markers with their exact corners). `bench/detect.sh`
//! runs tagtrail and OpenCV on the same files and compares. `--holdout N` renders only
//! `clutter_480_holdout`: N more marker-free images (scene indices from 200 on, so none is in
//! `clutter_480`), to count false positives on images no detector rule was tuned on.

use std::io::Write;
use std::path::Path;

use nalgebra::{Point2, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde_json::json;
use tagtrail_geometry::pose::look_at;
use tagtrail_geometry::{CameraModel, Distortion, Pose, Rng};
use tagtrail_markers::Dictionary;
use tagtrail_render::{
    Assets, ClutterSpec, Degradations, MarkerTexture, Photometric, Plane, Renderer, Scene, Texture,
};

const DICTS: [&str; 4] = [
    "DICT_4X4_50",
    "DICT_6X6_250",
    "DICT_ARUCO_ORIGINAL",
    "DICT_APRILTAG_36h11",
];

struct Set {
    name: &'static str,
    width: u32,
    height: u32,
    images: usize,
    /// Scene index of the first image (the scene's seed comes from it).
    first: usize,
    degraded: bool,
    markers: bool,
}

fn camera(w: u32, h: u32) -> CameraModel {
    let fx = (w as f64 / 2.0) / (65f64.to_radians() / 2.0).tan();
    CameraModel::new(
        w,
        h,
        fx,
        fx * 1.001,
        w as f64 / 2.0 - 0.7,
        h as f64 / 2.0 + 0.4,
        Distortion::brown_conrady(0.08, -0.15, 0.0005, -0.0003, 0.05),
    )
    .unwrap()
}

fn facing_camera() -> UnitQuaternion<f64> {
    // Plane z (its printed face) towards the camera at the origin looking along +y.
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
}

fn scene(set: &Set, index: usize) -> Scene {
    let seed = (set.width as u64) << 32
        ^ (index as u64) << 8
        ^ set.degraded as u64
        ^ (set.markers as u64) << 1;
    let mut rng = Rng::new(seed);
    let cam = camera(set.width, set.height);
    let mut planes = vec![Plane {
        name: "wall".into(),
        t_world_plane: Pose::from_parts(Translation3::new(-4.0, 5.0, -3.0), facing_camera()),
        texture: Texture::Clutter(ClutterSpec {
            size: [8.0, 6.0],
            seed: seed ^ 0xC1,
            count: 120,
            min_side: 0.04,
            max_side: 0.5,
        }),
    }];
    let dict_name = DICTS[index % DICTS.len()];
    if set.markers {
        let dict = Dictionary::predefined(dict_name).unwrap();
        let grids = [(4usize, 3usize), (3, 2), (2, 1)];
        let (gx, gy) = grids[index % grids.len()];
        let cell = (set.width as f64 / gx as f64).min(set.height as f64 / gy as f64);
        let max_px = (cell * 0.55).min(400.0);
        let mut ids: Vec<usize> = Vec::new();
        for cy in 0..gy {
            for cx in 0..gx {
                let q = Point2::new(
                    (cx as f64 + 0.5 + rng.range(-0.1, 0.1)) * set.width as f64 / gx as f64,
                    (cy as f64 + 0.5 + rng.range(-0.1, 0.1)) * set.height as f64 / gy as f64,
                );
                let px = (15f64.ln() + rng.uniform() * (max_px.ln() - 15f64.ln())).exp();
                let depth = rng.range(0.5, 3.0);
                let ray = cam.unproject(&q).unwrap();
                // Camera frame (x right, y down, z forward) to world (camera looks along +y, z up).
                let p = Vector3::new(ray.x, ray.z, -ray.y) * depth;
                let side = px * depth / cam.fx;
                let tilt_axis = rng.range(0.0, std::f64::consts::TAU);
                let tilt = rng.range(0.0, 70f64.to_radians());
                let spin = rng.range(0.0, std::f64::consts::TAU);
                let axis = nalgebra::Unit::new_normalize(Vector3::new(
                    tilt_axis.cos(),
                    tilt_axis.sin(),
                    0.0,
                ));
                let r = facing_camera()
                    * UnitQuaternion::from_axis_angle(&axis, tilt)
                    * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spin);
                let mut id = rng.below(dict.len() as u64) as usize;
                while ids.contains(&id) {
                    id = rng.below(dict.len() as u64) as usize;
                }
                ids.push(id);
                planes.push(Plane {
                    name: format!("m{}", ids.len()),
                    t_world_plane: Pose::from_parts(Translation3::from(p), r),
                    texture: Texture::Marker(MarkerTexture {
                        dictionary: dict_name.into(),
                        id,
                        side,
                        border_bits: 1,
                        margin: side / (dict.marker_size() + 2) as f64,
                    }),
                });
            }
        }
    } else {
        // Marker-free: clutter sheets at several depths and angles.
        for k in 0..3 {
            let depth = rng.range(0.8, 2.5);
            let tilt =
                UnitQuaternion::from_euler_angles(rng.range(-0.6, 0.6), rng.range(-0.6, 0.6), 0.0);
            planes.push(Plane {
                name: format!("clutter{k}"),
                t_world_plane: Pose::from_parts(
                    Translation3::new(rng.range(-1.5, 0.5), depth, rng.range(-1.0, 0.2)),
                    facing_camera() * tilt,
                ),
                texture: Texture::Clutter(ClutterSpec {
                    size: [1.2, 0.9],
                    seed: seed ^ k,
                    count: 40,
                    min_side: 0.01,
                    max_side: 0.15,
                }),
            });
        }
    }
    let mut photometric = Photometric::default();
    let mut degradations = Degradations::default();
    if set.degraded {
        photometric.gradient = [rng.range(-0.4, 0.4), rng.range(-0.4, 0.4)];
        photometric.vignetting = rng.range(0.0, 0.35);
        photometric.exposure = rng.range(0.75, 1.05);
        degradations.blur_sigma = rng.range(0.5, 1.5);
        degradations.noise_sigma = rng.range(2.0, 6.0);
        degradations.shot_noise = 0.3;
        degradations.jpeg_quality = Some(rng.range(60.0, 90.0) as u8);
        if rng.uniform() < 0.3 {
            degradations.motion_length = rng.range(2.0, 5.0);
            degradations.motion_angle = rng.range(0.0, std::f64::consts::PI);
        }
    }
    Scene {
        camera: cam,
        t_world_camera: look_at(&Vector3::zeros(), &Vector3::y(), &Vector3::z()),
        background: 0.5,
        planes,
        antialias: Default::default(),
        photometric,
        degradations,
        seed,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = Path::new(
        args.first()
            .map(String::as_str)
            .unwrap_or("bench/out/suite"),
    )
    .to_path_buf();
    let quick = args.iter().any(|a| a == "--quick");
    let n = |full: usize| if quick { (full / 5).max(2) } else { full };
    let sets = [
        Set {
            name: "clean_480",
            width: 640,
            height: 480,
            images: n(30),
            first: 0,
            degraded: false,
            markers: true,
        },
        Set {
            name: "clean_1080",
            width: 1920,
            height: 1080,
            images: n(30),
            first: 0,
            degraded: false,
            markers: true,
        },
        Set {
            name: "degraded_1080",
            width: 1920,
            height: 1080,
            images: n(30),
            first: 0,
            degraded: true,
            markers: true,
        },
        Set {
            name: "clean_4k",
            width: 3840,
            height: 2160,
            images: n(10),
            first: 0,
            degraded: false,
            markers: true,
        },
        Set {
            name: "degraded_4k",
            width: 3840,
            height: 2160,
            images: n(10),
            first: 0,
            degraded: true,
            markers: true,
        },
        Set {
            name: "clutter_480",
            width: 640,
            height: 480,
            images: n(200),
            first: 0,
            degraded: true,
            markers: false,
        },
    ];
    let holdout = args.iter().position(|a| a == "--holdout").map(|i| {
        args.get(i + 1)
            .and_then(|n| n.parse::<usize>().ok())
            .expect("--holdout N")
    });
    let holdout_set = holdout.map(|n| Set {
        name: "clutter_480_holdout",
        width: 640,
        height: 480,
        images: n,
        first: 200,
        degraded: true,
        markers: false,
    });
    let chosen: Vec<&Set> = match &holdout_set {
        Some(h) => vec![h],
        None => sets.iter().collect(),
    };
    for set in chosen {
        let dir = out.join(set.name);
        std::fs::create_dir_all(&dir).unwrap();
        let lines: Vec<String> = (set.first..set.first + set.images)
            .into_par_iter()
            .map(|i| {
                let sc = scene(set, i);
                let dicts: Vec<&str> = if set.markers { vec![DICTS[i % DICTS.len()]] } else { DICTS.to_vec() };
                let r = Renderer::new(sc, &Assets::new()).unwrap().render().unwrap();
                let file = format!("{:04}.png", i);
                tagtrail_io::image::save_gray_png(&dir.join(&file), &r.image).unwrap();
                let markers: Vec<_> = r
                    .truth
                    .markers
                    .iter()
                    .map(|m| {
                        let c: Vec<[f64; 2]> = m.corners.iter().map(|c| c.unwrap_or([f64::NAN, f64::NAN])).collect();
                        let px = (0..4).map(|k| ((c[k][0] - c[(k + 1) % 4][0]).powi(2) + (c[k][1] - c[(k + 1) % 4][1]).powi(2)).sqrt()).fold(0.0, f64::max);
                        json!({"dict": m.dictionary, "id": m.id, "corners": c, "visible": m.visible && m.hidden_fraction == 0.0, "px": px})
                    })
                    .collect();
                json!({"file": file, "width": set.width, "height": set.height, "dicts": dicts, "markers": markers}).to_string()
            })
            .collect();
        let mut f = std::fs::File::create(dir.join("truth.jsonl")).unwrap();
        for l in lines {
            writeln!(f, "{l}").unwrap();
        }
        eprintln!("{}: {} images", set.name, set.images);
    }
}
