//! A whole-image search reads the image binned 2×2: the simulator renders that binned image
//! directly, and it must be what binning the full render gives; perception must read it as
//! it reads a full image it bins itself, with corners in full-image pixels.

use std::f64::consts::PI;

use tagtrail_dock::frames::Se2;
use tagtrail_dock::sim::SimConfig;
use tagtrail_dock::sim::world::World;
use tagtrail_dock::{DockConfig, Perception, PerceptionConfig, Roi};
use tagtrail_image::GrayImage;
use tagtrail_markers::Dictionary;

fn perception(sim: &SimConfig, cfg: &DockConfig, config: PerceptionConfig) -> Perception {
    Perception::new(
        sim.camera,
        Dictionary::predefined(&sim.dictionary).unwrap(),
        cfg.dock.marker_id,
        cfg.dock.marker_side,
        config,
    )
    .unwrap()
}

/// Mean and largest absolute difference, gray levels.
fn diff(a: &GrayImage, b: &GrayImage) -> (f64, u8) {
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
    let d: Vec<u8> = a
        .as_bytes()
        .iter()
        .zip(b.as_bytes())
        .map(|(x, y)| x.abs_diff(*y))
        .collect();
    let mean = d.iter().map(|&v| v as f64).sum::<f64>() / d.len() as f64;
    (mean, d.iter().copied().max().unwrap_or(0))
}

/// Standard deviation of `img - other` over the image.
fn noise_std(img: &GrayImage, other: &GrayImage) -> f64 {
    let d: Vec<f64> = img
        .as_bytes()
        .iter()
        .zip(other.as_bytes())
        .map(|(x, y)| *x as f64 - *y as f64)
        .collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt()
}

#[test]
fn a_binned_render_is_the_binned_full_render() {
    let cfg = DockConfig::default();
    let full_roi = Roi::full(&SimConfig::default().camera);
    // The signal without noise, against the truth: a full render at 8×8 samples a pixel,
    // binned. The simulator's own full render (2×2 samples), binned, is off by a little at
    // edges; the binned render may be off by a little more, where its blur kernels take
    // the signal inside a binned pixel as its mean.
    let quiet = SimConfig {
        noise_sigma: 0.0,
        shot_noise: 0.0,
        ..SimConfig::default()
    };
    let fine = SimConfig {
        antialias_samples: 8,
        ..quiet.clone()
    };
    let mut world = World::new(&quiet, &Se2::identity()).unwrap();
    let mut reference = World::new(&fine, &Se2::identity()).unwrap();
    let mut noisy = World::new(&SimConfig::default(), &Se2::identity()).unwrap();
    for (range, turn, w) in [(0.8, 0.1, 0.0), (0.5, -0.2, 0.0), (0.7, 0.3, 0.5)] {
        let pose = Se2::new(range, 0.03, PI + turn).to_pose(0.0) * cfg.mount.t_robot_camera();
        let truth = reference
            .render(&pose, full_roi, 0.0, w, 1)
            .unwrap()
            .binned(2);
        let full = world.render(&pose, full_roi, 0.0, w, 1).unwrap();
        let direct = world.render_binned(&pose, full_roi, 2, 0.0, w, 1).unwrap();
        assert_eq!((direct.width(), direct.height()), (320, 240));
        let (full_mean, full_max) = diff(&full.binned(2), &truth);
        let (mean, max) = diff(&direct, &truth);
        let at = format!("range {range} turn {turn} w {w}");
        assert!(
            full_mean < 0.2 && full_max < 30,
            "{at}: full {full_mean:.3} {full_max}"
        );
        assert!(
            mean < full_mean + 0.7 && max < full_max + 20,
            "{at}: binned render {mean:.3} {max}, binned full render {full_mean:.3} {full_max}"
        );
        // With noise, the binned image's noise is the mean of four pixels' noise: half the
        // read noise, a quarter of the shot noise's variance.
        let of_full = noise_std(
            &noisy.render(&pose, full_roi, 0.0, w, 2).unwrap().binned(2),
            &full.binned(2),
        );
        let of_direct = noise_std(
            &noisy.render_binned(&pose, full_roi, 2, 0.0, w, 3).unwrap(),
            &direct,
        );
        assert!(
            (of_direct / of_full - 1.0).abs() < 0.1 && of_full > 0.5,
            "{at}: noise of the binned render {of_direct:.3}, of the binned full render {of_full:.3}"
        );
    }
}

#[test]
fn a_search_reads_the_binned_image_and_reports_full_image_corners() {
    let (sim, cfg) = (SimConfig::default(), DockConfig::default());
    let mut world = World::new(&sim, &Se2::identity()).unwrap();
    let full_roi = Roi::full(&sim.camera);
    let unbinned = PerceptionConfig {
        search_binning: 1,
        ..PerceptionConfig::default()
    };
    for (k, (range, turn)) in [(0.9, 0.15), (0.6, -0.3), (0.4, 0.0)]
        .into_iter()
        .enumerate()
    {
        let pose = Se2::new(range, -0.02, PI + turn).to_pose(0.0) * cfg.mount.t_robot_camera();
        let img = world.render(&pose, full_roi, 0.0, 0.0, k as u64).unwrap();
        let mut per = perception(&sim, &cfg, PerceptionConfig::default());
        assert_eq!(per.binning_of(&full_roi), 2);
        // A whole image is binned by perception itself, the same as binned by the caller.
        let own = per.process_window(&img, full_roi, 0.0);
        per.reset();
        let given = per.process_window(&img.binned(2), full_roi, 0.0);
        assert_eq!(own, given, "range {range}");
        let binned = own.dock.expect("the marker is found in the binned image");
        let mut plain = perception(&sim, &cfg, unbinned.clone());
        assert_eq!(plain.binning_of(&full_roi), 1);
        let exact = plain
            .process_window(&img, full_roi, 0.0)
            .dock
            .expect("and in the full image");
        for (a, b) in binned.corners.iter().zip(&exact.corners) {
            assert!(
                (a - b).norm() < 0.5,
                "range {range}: binned corner {a:?} against {b:?}"
            );
        }
        // The next image is a window around the marker, read at full resolution.
        let roi = per.roi();
        assert!(roi != full_roi && per.binning_of(&roi) == 1, "{roi:?}");
        let window = world.render(&pose, roi, 0.0, 0.0, 9).unwrap();
        assert!(per.process_window(&window, roi, 0.0).dock.is_some());
    }
}

#[test]
fn binning_out_of_range_is_refused_by_name() {
    let (sim, cfg) = (SimConfig::default(), DockConfig::default());
    for b in [0, 5] {
        let err = Perception::new(
            sim.camera,
            Dictionary::predefined(&sim.dictionary).unwrap(),
            cfg.dock.marker_id,
            cfg.dock.marker_side,
            PerceptionConfig {
                search_binning: b,
                ..PerceptionConfig::default()
            },
        )
        .unwrap_err();
        assert!(err.to_string().contains("search_binning"), "{err}");
    }
    let mut world = World::new(&sim, &Se2::identity()).unwrap();
    let pose = Se2::new(0.5, 0.0, PI).to_pose(0.0) * cfg.mount.t_robot_camera();
    let err = world
        .render_binned(&pose, Roi::full(&sim.camera), 0, 0.0, 0.0, 1)
        .unwrap_err();
    assert!(err.to_string().contains("binning"), "{err}");
}
