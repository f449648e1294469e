//! ChArUco corners against the renderer's exact truth: a 5x7 board (40 mm squares, 20 mm
//! DICT_6X6_250 markers; also the legacy pattern of a 6x8 board) seen through a distorted
//! lens at several poses, blurred, noisy and JPEG-compressed. Every visible corner must be
//! interpolated, and the median/max errors stay within the bounds below.

use tagtrail_calib::{CharucoConfig, MarkerObservation, interpolate_corners};
use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_geometry::nalgebra::{Point2, Vector3};
use tagtrail_geometry::{CameraModel, Distortion, Pose, pose::look_at};
use tagtrail_markers::{Dictionary, Layout};
use tagtrail_render::scene::{LayoutSource, Plane, Texture};
use tagtrail_render::{Degradations, Renderer, Scene};

fn layout(sx: usize, sy: usize, legacy: bool) -> Layout {
    Layout::from_toml_str(&format!(
        "name = 'b'\ndictionary = 'DICT_6X6_250'\nsize = [{}, {}]\n[charuco]\nsquares_x = {sx}\nsquares_y = {sy}\nsquare = 0.04\nmarker = 0.02\norigin = [0.02, 0.02]\nlegacy = {legacy}\n",
        sx as f64 * 0.04 + 0.04,
        sy as f64 * 0.04 + 0.04
    ))
    .unwrap()
}

fn errors(fraction: f64, presmooth: f64, sx: usize, sy: usize, legacy: bool) -> (Vec<f64>, usize) {
    let camera = CameraModel::new(
        800,
        600,
        620.0,
        621.0,
        401.2,
        298.7,
        Distortion::brown_conrady(0.08, -0.2, 0.0005, -0.0003, 0.1),
    )
    .unwrap();
    let lay = layout(sx, sy, legacy);
    let spec = lay.charuco.clone().unwrap();
    let detector = Detector::new(
        DetectConfig::default(),
        vec![Dictionary::predefined("DICT_6X6_250").unwrap()],
    )
    .unwrap();
    let centre = Vector3::new(lay.size[0] / 2.0, lay.size[1] / 2.0, 0.0);
    let mut errs = vec![];
    let mut missed = 0;
    for (k, (dx, dy, dz)) in [
        (0.0, -0.25, 0.55),
        (0.2, 0.1, 0.5),
        (-0.25, 0.0, 0.45),
        (0.05, 0.3, 0.6),
        (0.0, 0.0, 0.7),
    ]
    .iter()
    .enumerate()
    {
        let eye = centre + Vector3::new(*dx, *dy, *dz);
        let scene = Scene {
            camera,
            t_world_camera: look_at(&eye, &centre, &Vector3::y()),
            background: 0.4,
            planes: vec![Plane {
                name: "board".into(),
                t_world_plane: Pose::identity(),
                texture: Texture::Layout {
                    layout: LayoutSource::Inline(Box::new(lay.clone())),
                },
            }],
            antialias: Default::default(),
            photometric: Default::default(),
            degradations: Degradations {
                blur_sigma: 0.8,
                noise_sigma: 1.5,
                jpeg_quality: Some(90),
                ..Default::default()
            },
            seed: k as u64,
        };
        let out = Renderer::new(scene, &Default::default())
            .unwrap()
            .render()
            .unwrap();
        let markers: Vec<MarkerObservation> = detector
            .detect(&out.image)
            .iter()
            .map(|d| MarkerObservation {
                id: d.id,
                corners: d.corners,
            })
            .collect();
        let mut cfg = CharucoConfig {
            window_fraction: fraction,
            ..Default::default()
        };
        cfg.subpix.presmooth_sigma = presmooth;
        let found = interpolate_corners(&out.image, &spec, &markers, &cfg);
        for t in out.truth.charuco_corners.iter().filter(|t| t.visible) {
            let Some(px) = t.pixel else { continue };
            match found.iter().find(|c| c.id == t.id) {
                Some(c) => errs.push((c.image - Point2::new(px[0], px[1])).norm()),
                None => missed += 1,
            }
        }
    }
    errs.sort_by(f64::total_cmp);
    (errs, missed)
}

#[test]
fn corners_match_the_truth() {
    for (sx, sy, legacy) in [(5, 7, false), (6, 8, true), (6, 8, false)] {
        for (fraction, presmooth) in [(0.5, 0.0), (0.85, 0.0), (0.5, 1.0), (0.5, 1.5)] {
            let (e, missed) = errors(fraction, presmooth, sx, sy, legacy);
            let med = e[e.len() / 2];
            let max = *e.last().unwrap();
            println!(
                "{sx}x{sy} legacy {legacy}, window fraction {fraction}, presmooth {presmooth}: {} corners, {missed} missed, median error {med:.4} px, max {max:.4} px",
                e.len()
            );
            if (fraction, presmooth) == (0.5, 1.5) {
                // The defaults.
                assert_eq!(missed, 0);
                assert!(med < 0.03 && max < 0.1, "median {med} max {max}");
            }
        }
    }
}
