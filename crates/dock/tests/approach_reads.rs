//! `best` reads an image every `approach_frame_period_s` while approaching (the goal is
//! filtered in the odometry frame), and still docks.

use tagtrail_dock::frames::Se2;
use tagtrail_dock::sim::batch::run_seed;
use tagtrail_dock::sim::world::World;
use tagtrail_dock::sim::{SimConfig, Step, run_one_observed};
use tagtrail_dock::{DockConfig, Method, Perception, PerceptionConfig, Phase};
use tagtrail_markers::Dictionary;

/// Per control step of run `index`: time, phase, dropped, rendered; and whether it docked.
fn steps(cfg: &DockConfig, index: usize) -> (Vec<(f64, String, bool, bool)>, bool) {
    let sim = SimConfig::default();
    let mut world = World::new(&sim, &Se2::identity()).unwrap();
    let mut per = Perception::new(
        sim.camera,
        Dictionary::predefined(&sim.dictionary).unwrap(),
        cfg.dock.marker_id,
        cfg.dock.marker_side,
        PerceptionConfig::default(),
    )
    .unwrap();
    let mut out = Vec::new();
    let mut record = |s: &Step| {
        out.push((
            s.t,
            s.output.phase.name().to_string(),
            s.dropped,
            s.rendered.is_some(),
        ))
    };
    let r = run_one_observed(
        &sim,
        cfg,
        Method::Best,
        index,
        run_seed(11, index),
        &mut world,
        &mut per,
        &mut record,
    )
    .unwrap();
    (out, r.phase == Phase::Docked && r.success)
}

#[test]
fn the_approach_reads_an_image_per_period_and_still_docks() {
    let every = DockConfig {
        approach_frame_period_s: 0.0,
        ..DockConfig::default()
    };
    let sparse = DockConfig {
        approach_frame_period_s: 0.3,
        ..DockConfig::default()
    };
    for index in 0..2 {
        let (all, docked_all) = steps(&every, index);
        let (few, docked_few) = steps(&sparse, index);
        assert!(docked_all && docked_few, "run {index}");
        // The phase of a step is the controller's output after it: an image rendered at a
        // step whose output is "approaching" was exposed while approaching.
        let approach = |s: &[(f64, String, bool, bool)]| -> Vec<f64> {
            s.windows(2)
                .filter(|w| w[0].1 == "approaching" && w[1].1 == "approaching" && w[1].3)
                .map(|w| w[1].0)
                .collect()
        };
        let (a, b) = (approach(&all), approach(&few));
        // Every image: each step not dropped is read.
        let offered = all
            .windows(2)
            .filter(|w| w[0].1 == "approaching" && w[1].1 == "approaching" && !w[1].2)
            .count();
        assert_eq!(a.len(), offered, "run {index}: every image read");
        // Sparse: never two within one period (0.3 s at 10 Hz: one step in three).
        assert!(
            b.windows(2).all(|t| t[1] - t[0] > 0.25),
            "run {index}: {b:?}"
        );
        assert!(
            b.len() * 2 < a.len() && b.len() >= 3,
            "run {index}: {} images approaching against {}",
            b.len(),
            a.len()
        );
    }
}

#[test]
fn a_negative_period_is_refused_by_name() {
    let cfg = DockConfig {
        approach_frame_period_s: -0.1,
        ..DockConfig::default()
    };
    let err = tagtrail_dock::Docker::new(Method::Best, cfg).unwrap_err();
    assert!(err.to_string().contains("approach_frame_period_s"), "{err}");
}
