//! What the pixels show: cells read back, edges where they should be, the pixel-centre
//! convention, image textures filtered, and rendering agreeing with the truth under distortion.

mod common;

use std::sync::Arc;

use common::*;
use nalgebra::{Point2, Point3, Translation3, UnitQuaternion, Vector3};
use tagtrail_geometry::{CameraModel, Distortion, Pose};
use tagtrail_image::GrayImage;
use tagtrail_markers::Dictionary;
use tagtrail_render::{Antialias, Assets, FloatImage, Plane, RayGrid, Renderer, Scene, Texture};

#[test]
fn fronto_parallel_marker_cells_read_back_exactly() {
    // 6x6 marker + border = 8 cells of 0.05 m at 1 m with f = 400: 20 px per cell.
    for (dict, id) in [
        ("DICT_6X6_250", 17),
        ("DICT_4X4_50", 3),
        ("DICT_APRILTAG_36h11", 100),
    ] {
        let d = Dictionary::predefined(dict).unwrap();
        let n = d.marker_size() + 2;
        let side = 0.05 * n as f64;
        let s = scene(
            pinhole(400, 400, 400.0, 199.5, 199.5),
            vec![marker(dict, id, side, 0.05, facing_plane(0.0, 0.0, 1.0))],
        );
        let out = Renderer::new(s, &Assets::new()).unwrap().render().unwrap();
        let img = &out.image;
        let mut bits = Vec::new();
        for row in 0..n {
            for col in 0..n {
                // Cell centre in the marker frame, then on the image (y up → v down).
                let x = -side / 2.0 + (col as f64 + 0.5) * 0.05;
                let y = side / 2.0 - (row as f64 + 0.5) * 0.05;
                let (u, v) = (199.5 + 400.0 * x, 199.5 - 400.0 * y);
                let white = img.sample_bilinear(u, v) > 127.5;
                if row == 0 || col == 0 || row == n - 1 || col == n - 1 {
                    assert!(!white, "{dict}: border cell {row},{col} is black");
                } else {
                    bits.push(white);
                }
            }
        }
        assert_eq!(bits, d.bits(id).unwrap(), "{dict} id {id}");
        assert!(out.truth.markers[0].visible);
    }
}

/// The black fraction of pixel `(x, y)` in a reflectance image with ink 0 and paper 1.
fn black(r: &tagtrail_render::FloatImage, x: usize, y: usize) -> f64 {
    1.0 - r.get(x, y) as f64
}

#[test]
fn edge_position_is_unbiased_to_the_sampling_bound() {
    // A black sheet whose right edge sits at image column x0, over white paper behind.
    // f = 100 px at 1 m: 1 cm = 1 px. Camera principal point at 0, so u = 100·X.
    for samples in [4usize, 6] {
        let bound = 1.0 / (2.0 * (samples * samples) as f64) + 1e-9;
        let mut worst: f64 = 0.0;
        let mut mean = 0.0;
        let n = 41;
        for k in 0..n {
            let x0 = 20.0 + k as f64 / n as f64;
            let planes = vec![
                solid(2.0, 2.0, 1.0, facing_plane(-1.0, -1.0, 2.0)),
                solid(x0 / 100.0 + 0.5, 0.6, 0.0, facing_plane(-0.5, -0.3, 1.0)),
            ];
            // Principal point at pixel 0: the image sees X in [-0.5, 39.5] cm.
            let mut s = scene(pinhole(40, 20, 100.0, 0.0, 0.0), planes);
            s.antialias = Antialias {
                samples,
                adaptive: true,
            };
            let (r, _) = Renderer::new(s, &tagtrail_render::Assets::new())
                .unwrap()
                .render_reflectance();
            for y in 0..20 {
                // Pixel i spans [i − ½, i + ½]; its black fraction places the edge.
                let i = (x0 + 0.5).floor() as usize;
                let est = i as f64 - 0.5 + black(&r, i, y);
                assert_eq!(black(&r, i - 1, y), 1.0);
                assert_eq!(black(&r, i + 1, y), 0.0);
                worst = worst.max((est - x0).abs());
                mean += (est - x0) / (n * 20) as f64;
            }
        }
        assert!(worst <= bound, "N={samples}: worst {worst} > {bound}");
        assert!(worst <= 0.0313, "N={samples}: {worst}");
        assert!(mean.abs() < 0.003, "N={samples}: biased by {mean}");
        if samples == 6 {
            assert!(
                worst < 0.02,
                "default sampling locates edges within 0.02 px: {worst}"
            );
        }
    }
}

#[test]
fn pixel_centres_are_at_integer_coordinates() {
    // Marker of 0.4 m at 1 m, f = 100, principal point (40, 40): its corners project to
    // (20, 20), (60, 20), (60, 60), (20, 60) exactly, on pixel centres.
    let s = scene(
        pinhole(80, 80, 100.0, 40.0, 40.0),
        vec![marker(
            "DICT_4X4_50",
            0,
            0.4,
            0.1,
            facing_plane(0.0, 0.0, 1.0),
        )],
    );
    let r = Renderer::new(s.clone(), &Assets::new()).unwrap();
    let truth = r.truth(0, 0.0);
    let want = [[20.0, 20.0], [60.0, 20.0], [60.0, 60.0], [20.0, 60.0]];
    for (c, w) in truth.markers[0].corners.iter().zip(want) {
        let c = c.unwrap();
        assert!(
            (c[0] - w[0]).abs() < 1e-12 && (c[1] - w[1]).abs() < 1e-12,
            "{c:?}"
        );
    }
    let (img, _) = r.render_reflectance();
    for y in 25..55 {
        // The left border edge runs through the centres of column 20: half black.
        assert_eq!(black(&img, 20, y), 0.5, "row {y}");
        assert_eq!(black(&img, 19, y), 0.0);
        assert_eq!(black(&img, 21, y), 1.0);
        assert_eq!(black(&img, 60, y), 0.5);
    }
    // The corner pixel is a quarter black.
    assert_eq!(black(&img, 20, 20), 0.25);
    assert_eq!(black(&img, 60, 60), 0.25);
    // In 8 bits with ink 0 and paper 1: 127.5 rounds to 128.
    let out = r.render().unwrap();
    assert_eq!(out.image.get(20, 30), 128);
}

/// A 320x240 lens with strong barrel distortion and the rational terms.
fn strong_barrel() -> CameraModel {
    CameraModel::new(
        320,
        240,
        260.0,
        262.0,
        161.3,
        118.9,
        Distortion::BrownConrady {
            k1: -0.32,
            k2: 0.12,
            p1: 0.001,
            p2: -0.0015,
            k3: -0.02,
            k4: 0.05,
            k5: 0.01,
            k6: 0.0,
        },
    )
    .unwrap()
}

#[test]
fn rendering_and_truth_agree_under_strong_distortion() {
    let cameras = [
        strong_barrel(),
        CameraModel::new(
            320,
            240,
            150.0,
            150.0,
            159.5,
            119.5,
            Distortion::KannalaBrandt {
                k1: -0.02,
                k2: 0.004,
                k3: -0.001,
                k4: 0.0,
            },
        )
        .unwrap(),
    ];
    for camera in cameras {
        // A tilted marker off-centre, with a quiet zone; corner pixels are where the black
        // border starts: just inside (towards the centre) dark, just outside bright.
        let pose = facing_plane(0.18, 0.1, 0.7)
            * Pose::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_euler_angles(0.4, -0.3, 0.5),
            );
        let s = scene(camera, vec![marker("DICT_5X5_250", 9, 0.2, 0.06, pose)]);
        let out = Renderer::new(s, &Assets::new()).unwrap().render().unwrap();
        let m = &out.truth.markers[0];
        assert!(m.visible);
        let c: Vec<Point2<f64>> = m.corners.iter().map(|c| Point2::from(c.unwrap())).collect();
        let centre = Point2::from((c[0].coords + c[1].coords + c[2].coords + c[3].coords) / 4.0);
        for q in &c {
            let dir = (centre - q).normalize();
            let inside = q + dir * 2.0;
            let outside = q - dir * 2.0;
            assert!(
                out.image.sample_bilinear(inside.x, inside.y) < 60.0,
                "{camera:?} {q}"
            );
            assert!(
                out.image.sample_bilinear(outside.x, outside.y) > 200.0,
                "{camera:?} {q}"
            );
        }
    }
}

/// Largest difference between `a` and the window of `b` at `(x0, y0)`.
fn window_difference(a: &FloatImage, b: &FloatImage, x0: usize, y0: usize) -> f32 {
    let mut worst = 0.0f32;
    for y in 0..a.height {
        for x in 0..a.width {
            worst = worst.max((a.get(x, y) - b.get(x + x0, y + y0)).abs());
        }
    }
    worst
}

/// A DICT_5X5_250 marker turned on all three axes in front of `camera`.
fn tilted_marker_scene(camera: CameraModel) -> Scene {
    let pose = facing_plane(0.05, 0.02, 0.7)
        * Pose::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_euler_angles(0.4, -0.3, 0.5),
        );
    scene(camera, vec![marker("DICT_5X5_250", 9, 0.2, 0.06, pose)])
}

#[test]
fn a_ray_grid_renders_the_same_image_whole_and_in_windows() {
    let camera = strong_barrel();
    let s = tilted_marker_scene(camera);
    let plain = Renderer::new(s, &Assets::new()).unwrap();
    let mut gridded = plain.clone();
    gridded.set_ray_grid(Some(Arc::new(RayGrid::new(&camera))));
    let (a, sa) = plain.render_reflectance();
    let (b, sb) = gridded.render_reflectance();
    assert!(sa.supersampled > 1000, "the marker's edges are in view");
    assert_eq!(sa, sb, "the same pixels are probed and supersampled");
    assert!(window_difference(&a, &b, 0, 0) < 1e-6);
    // Windows (principal point shifted by whole pixels) read the same grid.
    let mut windowed = plain.clone();
    for (x0, y0, w, h) in [(40, 30, 100, 80), (0, 0, 320, 1), (219, 139, 101, 101)] {
        let win = CameraModel {
            width: w,
            height: h,
            cx: camera.cx - x0 as f64,
            cy: camera.cy - y0 as f64,
            ..camera
        };
        gridded.set_camera(win).unwrap();
        windowed.set_camera(win).unwrap();
        let (c, _) = gridded.render_reflectance();
        let (d, _) = windowed.render_reflectance();
        assert!(window_difference(&c, &b, x0, y0) < 1e-6, "{x0},{y0}");
        assert!(window_difference(&d, &b, x0, y0) < 1e-6, "{x0},{y0}");
    }
    // Another lens, or a half-pixel shift, is not in the grid: it solves its own rays.
    for other in [
        CameraModel {
            fx: 250.0,
            ..camera
        },
        CameraModel {
            cx: camera.cx - 0.5,
            ..camera
        },
    ] {
        gridded.set_camera(other).unwrap();
        windowed.set_camera(other).unwrap();
        let (c, _) = gridded.render_reflectance();
        let (d, _) = windowed.render_reflectance();
        assert_eq!(c.data, d.data);
    }
}

#[test]
fn image_textures_are_area_filtered() {
    // A 1-texel checker of 512² texels on a 0.5 m square, seen at 1 m by f = 100: about 10
    // texels per pixel. Point sampling would give black/white noise; filtering gives gray.
    let n = 512;
    let data = (0..n * n)
        .map(|i| if (i % n + i / n) % 2 == 0 { 0 } else { 255 })
        .collect();
    let mut assets = Assets::new();
    assets.insert(
        "checker",
        Arc::new(GrayImage::from_vec(n, n, data).unwrap()),
    );
    let plane = Plane {
        name: "art".into(),
        t_world_plane: facing_plane(-0.25, -0.25, 1.0),
        texture: Texture::Image {
            source: "checker".into(),
            size: [0.5, 0.5],
            markers: None,
        },
    };
    let s = scene(pinhole(60, 60, 100.0, 29.5, 29.5), vec![plane.clone()]);
    let (r, _) = Renderer::new(s, &assets).unwrap().render_reflectance();
    for y in 10..50 {
        for x in 10..50 {
            assert!(
                (r.get(x, y) - 0.5).abs() < 0.02,
                "({x},{y}) = {}",
                r.get(x, y)
            );
        }
    }
    // Close up (0.05 m away, f = 100 → 1 texel ≈ 2 px) the checker is resolved.
    let mut near = plane;
    near.t_world_plane = facing_plane(-0.25, -0.25, 0.05);
    let s = scene(pinhole(60, 60, 100.0, 29.5, 29.5), vec![near]);
    let (r, _) = Renderer::new(s, &assets).unwrap().render_reflectance();
    let contrast = (10..50)
        .flat_map(|y| (10..50).map(move |x| (x, y)))
        .map(|(x, y)| (r.get(x, y) - 0.5).abs())
        .fold(0.0f32, f32::max);
    assert!(contrast > 0.4, "{contrast}");
    // A missing image names the plane.
    let e = Renderer::new(
        scene(
            pinhole(8, 8, 10.0, 4.0, 4.0),
            vec![Plane {
                name: String::new(),
                t_world_plane: Pose::identity(),
                texture: Texture::Image {
                    source: "nope.png".into(),
                    size: [1.0, 1.0],
                    markers: None,
                },
            }],
        ),
        &Assets::new(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("nope.png") && e.to_string().contains("planes[0]"));
}

#[test]
fn nearer_planes_hide_farther_ones_and_backs_are_blank() {
    // A white card in front of half of a marker.
    let planes = vec![
        marker("DICT_4X4_50", 1, 0.4, 0.05, facing_plane(0.0, 0.0, 1.0)),
        solid(0.5, 0.5, 0.7, facing_plane(0.0, -0.25, 0.8)),
    ];
    let s = scene(pinhole(100, 100, 100.0, 49.5, 49.5), planes);
    let out = Renderer::new(s, &Assets::new()).unwrap();
    let (r, _) = out.render_reflectance();
    let t = out.truth(0, 0.0);
    let m = &t.markers[0];
    // TR and BR are behind the card (x > 0), TL and BL are not.
    assert_eq!(m.occluded, [false, true, true, false]);
    assert!(
        !m.visible && (m.hidden_fraction - 4.0 / 9.0).abs() < 0.12,
        "{}",
        m.hidden_fraction
    );
    assert!((r.get(80, 50) - 0.7).abs() < 1e-6, "the card's gray");
    // Turned around, the marker shows its blank back (paper) and does not face the camera.
    let back = Pose::from_parts(
        Translation3::new(0.0, 0.0, -1.0),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI),
    );
    let s = scene(
        pinhole(100, 100, 100.0, 49.5, 49.5),
        vec![marker("DICT_4X4_50", 1, 0.4, 0.05, back)],
    );
    let r = Renderer::new(s, &Assets::new()).unwrap();
    let (img, _) = r.render_reflectance();
    assert_eq!(img.get(49, 49), 1.0);
    let t = r.truth(0, 0.0);
    assert!(!t.markers[0].facing && !t.markers[0].visible && !t.planes[0].facing);
    let _ = Point3::<f64>::origin();
}

#[test]
fn fast_fidelity_renders_the_reference_image_up_to_noise_draws() {
    use tagtrail_render::{Degradations, Fidelity};
    let camera = strong_barrel();
    let mut s = tilted_marker_scene(camera);
    s.antialias.samples = 2;
    s.degradations = Degradations {
        blur_sigma: 0.6,
        motion_length: 3.3,
        motion_angle: 0.4,
        ..Degradations::default()
    };
    let mut reference = Renderer::new(s.clone(), &Assets::new()).unwrap();
    reference.set_ray_grid(Some(Arc::new(RayGrid::new(&camera))));
    let mut fast = reference.clone();
    fast.set_fidelity(Fidelity::Fast);
    // Without noise: interpolated supersample rays and the kernel streak change a handful of
    // pixels (an edge sample on the other side), by rounding elsewhere.
    let (a, b) = (
        reference.render().unwrap().image,
        fast.render().unwrap().image,
    );
    let diffs: Vec<u8> = a
        .as_bytes()
        .iter()
        .zip(b.as_bytes())
        .map(|(p, q)| p.abs_diff(*q))
        .collect();
    let changed = diffs.iter().filter(|&&d| d > 1).count();
    assert!(
        changed * 1000 < diffs.len(),
        "{changed} of {} pixels differ by more than 1",
        diffs.len()
    );
    // With noise: other draws of the same distribution, so the difference from the noiseless
    // image has the same spread (σ = 3 DN read noise here).
    let mut noisy = s;
    noisy.degradations.noise_sigma = 3.0;
    let spread = |f: Fidelity| {
        let mut r = Renderer::new(noisy.clone(), &Assets::new()).unwrap();
        r.set_fidelity(f);
        let img = r.render().unwrap().image;
        let n = img.as_bytes().len() as f64;
        let sum: f64 = img
            .as_bytes()
            .iter()
            .zip(a.as_bytes())
            .map(|(p, q)| (*p as f64 - *q as f64).powi(2))
            .sum();
        (sum / n).sqrt()
    };
    let (sr, sf) = (spread(Fidelity::Reference), spread(Fidelity::Fast));
    assert!(
        (sr - 3.0).abs() < 0.15 && (sf - 3.0).abs() < 0.15,
        "{sr} {sf}"
    );
    assert!((sr - sf).abs() < 0.1, "{sr} {sf}");
}

#[test]
fn with_two_samples_a_side_pixels_beside_an_edge_are_sampled_not_probed() {
    // Four samples are fewer rays than the five probes, which would lead to the same four
    // samples: every pixel on or beside an edge is sampled, and the image is the one that
    // samples every pixel, but where a feature thinner than a pixel hides from all the
    // lattice points around a pixel.
    let camera = strong_barrel();
    let mut s = tilted_marker_scene(camera);
    for (samples, probes) in [(2, false), (3, true)] {
        s.antialias = Antialias {
            samples,
            adaptive: true,
        };
        let adaptive = Renderer::new(s.clone(), &Assets::new()).unwrap();
        let mut every = s.clone();
        every.antialias.adaptive = false;
        let every = Renderer::new(every, &Assets::new()).unwrap();
        let (a, sa) = adaptive.render_reflectance();
        let (b, sb) = every.render_reflectance();
        assert_eq!(sa.probed > 0, probes, "{samples} samples: {sa:?}");
        assert!(sa.supersampled > 1000 && sb.supersampled as usize == a.data.len());
        let differ = a
            .data
            .iter()
            .zip(&b.data)
            .filter(|(x, y)| (**x - **y).abs() > 1e-6)
            .count();
        assert!(
            differ * 1000 < a.data.len(),
            "{samples} samples: {differ} pixels differ"
        );
    }
}
