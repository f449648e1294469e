//! The rendered closed loop: determinism, real accuracy, and clear failures on bad setups.

use tagtrail_dock::sim::{RunResult, SimConfig, simulate};
use tagtrail_dock::{DockConfig, Failure, Method, PerceptionConfig, Phase};

fn run(
    sim: &SimConfig,
    cfg: &DockConfig,
    method: Method,
    runs: usize,
    seed: u64,
    threads: usize,
) -> Vec<RunResult> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        simulate(
            sim,
            cfg,
            &PerceptionConfig::default(),
            method,
            runs,
            seed,
            None,
        )
    })
    .unwrap()
    .0
}

#[test]
fn same_seed_same_runs_whatever_the_thread_count() {
    let (sim, cfg) = (SimConfig::default(), DockConfig::default());
    let a = run(&sim, &cfg, Method::Curvature, 3, 42, 1);
    let b = run(&sim, &cfg, Method::Curvature, 3, 42, 2);
    assert_eq!(a, b);
    assert!(a.iter().all(|r| r.cpu_s.is_none()));
    let c = run(&sim, &cfg, Method::Curvature, 1, 43, 1);
    assert_ne!(a[0].start, c[0].start, "another seed starts elsewhere");
    // Every method meets the same starts.
    let d = run(&sim, &cfg, Method::Control, 3, 42, 2);
    for (x, y) in a.iter().zip(&d) {
        assert_eq!(x.start, y.start);
        assert!(
            (0.5..=0.7).contains(&y.position_error_m),
            "{}",
            y.position_error_m
        );
    }
}

#[test]
fn best_docks_within_millimetres_through_rendered_images() {
    let runs = run(
        &SimConfig::default(),
        &DockConfig::default(),
        Method::Best,
        2,
        7,
        2,
    );
    for r in &runs {
        assert_eq!(r.phase, Phase::Docked, "{r:?}");
        assert!(r.position_error_m < 0.006, "{}", r.position_error_m);
        assert!(r.heading_error_deg < 1.5, "{}", r.heading_error_deg);
        assert!(r.success && r.frames > 10 && r.detected > 10);
    }
}

fn failure(r: &RunResult) -> &Failure {
    match &r.phase {
        Phase::Failed(f) => f,
        p => panic!("expected a failure, got {p:?} ({r:?})"),
    }
}

#[test]
fn marker_never_visible_fails_after_the_search() {
    let sim = SimConfig::default();
    let mut cfg = DockConfig::default();
    // The camera looks backwards: the dock never comes into view... except when the search
    // turns the robot round, so it also faces up into the ceiling.
    cfg.mount.yaw = std::f64::consts::PI;
    cfg.mount.tilt = 1.2;
    for method in [Method::Straight, Method::Curvature, Method::Best] {
        let r = &run(&sim, &cfg, method, 1, 3, 1)[0];
        assert!(
            matches!(failure(r), Failure::MarkerNotFound { .. }),
            "{r:?}"
        );
        assert!(r.time_s < cfg.timeout_s, "{}", r.time_s);
    }
}

#[test]
fn wrong_marker_id_is_reported_with_the_ids_seen() {
    let sim = SimConfig::default();
    let cfg = DockConfig {
        dock: tagtrail_dock::DockSpec {
            marker_id: 3,
            ..DockConfig::default().dock
        },
        ..DockConfig::default()
    };
    let r = &run(&sim, &cfg, Method::Best, 1, 3, 1)[0];
    match failure(r) {
        Failure::MarkerNotFound { other_ids, .. } => assert_eq!(other_ids, &vec![sim.printed_id]),
        f => panic!("{f:?}"),
    }
    assert!(
        failure(r).to_string().contains("wrong id"),
        "{}",
        failure(r)
    );
}

#[test]
fn camera_mounted_so_the_marker_leaves_the_view_fails_clearly() {
    let sim = SimConfig::default();
    let mut cfg = DockConfig::default();
    // High and level: the marker (at 0.12 m) drops out of the bottom of the view as the
    // robot closes in.
    cfg.mount.height = 0.32;
    for method in [Method::Curvature, Method::Best] {
        let r = &run(&sim, &cfg, method, 1, 5, 1)[0];
        assert!(
            matches!(failure(r), Failure::MarkerLost { .. }),
            "{method:?}: {r:?}"
        );
        assert!(r.time_s < cfg.timeout_s);
    }
}

#[test]
fn odometry_carries_the_window_and_spares_searches_while_the_marker_is_out_of_view() {
    use std::f64::consts::PI;
    use tagtrail_dock::frames::Se2;
    use tagtrail_dock::sim::world::World;
    use tagtrail_dock::{Perception, Roi};
    let (sim, cfg) = (SimConfig::default(), DockConfig::default());
    let mut world = World::new(&sim, &Se2::identity()).unwrap();
    let dictionary = tagtrail_markers::Dictionary::predefined(&sim.dictionary).unwrap();
    let config = PerceptionConfig::default();
    let mut per = Perception::new(
        sim.camera,
        dictionary,
        sim.printed_id,
        sim.marker_side,
        config.clone(),
    )
    .unwrap();
    let t_robot_camera = cfg.mount.t_robot_camera();
    let full = Roi::full(&sim.camera);
    // The odometry frame is the world here: odometry is the truth.
    let mut look = |per: &mut Perception, robot: Se2, seed: u64| {
        per.predict(&robot, &t_robot_camera);
        if !per.will_read() {
            per.skip();
            return None;
        }
        let roi = per.roi();
        let img = world
            .render(&(robot.to_pose(0.0) * t_robot_camera), roi, 0.0, 0.0, seed)
            .unwrap();
        Some((roi, per.process_window(&img, roi, 0.0).dock.is_some()))
    };
    // 0.7 m out, facing the dock: found in the whole image.
    let facing = Se2::new(0.7, 0.02, PI + 0.05);
    assert_eq!(look(&mut per, facing, 1), Some((full, true)));
    // Turned 60° away, the marker out of the 70° view: only every
    // `unseen_search_every`-th image is searched, whole.
    let away = Se2::new(0.7, 0.02, PI + 0.05 + 60f64.to_radians());
    let reads: Vec<_> = (0..2 * config.unseen_search_every)
        .filter_map(|k| look(&mut per, away, 2 + k as u64))
        .collect();
    assert_eq!(reads, vec![(full, false); 2]);
    // Back towards it and 0.2 m nearer: the window, from odometry alone, holds the marker.
    let nearer = Se2::new(0.5, -0.01, PI - 0.1);
    let (roi, found) = look(&mut per, nearer, 99).unwrap();
    assert!(found && roi.area() * 10 < full.area(), "{roi:?} {found}");
}

#[test]
fn a_standing_robot_reuses_the_render_and_gets_the_same_image() {
    use tagtrail_dock::Roi;
    use tagtrail_dock::frames::Se2;
    use tagtrail_dock::sim::world::World;
    let (sim, cfg) = (SimConfig::default(), DockConfig::default());
    let pose = Se2::new(0.5, 0.0, std::f64::consts::PI).to_pose(0.0) * cfg.mount.t_robot_camera();
    let roi = Roi {
        x0: 200,
        y0: 150,
        width: 180,
        height: 140,
    };
    let mut reusing = World::new(&sim, &Se2::identity()).unwrap();
    let mut fresh = reusing.clone();
    fresh.set_reuse(false);
    for seed in [1, 2, 3] {
        let a = reusing.render(&pose, roi, 0.0, 0.0, seed).unwrap();
        let b = fresh.render(&pose, roi, 0.0, 0.0, seed).unwrap();
        assert_eq!(a, b, "seed {seed}");
    }
    // Only the noise differs between frames of a standing robot.
    let a = reusing.render(&pose, roi, 0.0, 0.0, 4).unwrap();
    let b = reusing.render(&pose, roi, 0.0, 0.0, 5).unwrap();
    assert_ne!(a, b);
}

#[test]
fn impossible_perception_parameters_are_refused_by_name() {
    let sim = SimConfig::default();
    let dictionary = tagtrail_markers::Dictionary::predefined(&sim.dictionary).unwrap();
    for (config, name) in [
        (
            PerceptionConfig {
                search_every: 0,
                ..PerceptionConfig::default()
            },
            "search_every",
        ),
        (
            PerceptionConfig {
                predicted_grow: f64::NAN,
                ..PerceptionConfig::default()
            },
            "predicted_grow",
        ),
        (
            PerceptionConfig {
                unseen_search_every: 0,
                ..PerceptionConfig::default()
            },
            "unseen_search_every",
        ),
        (
            PerceptionConfig {
                search_turn: 0.0,
                ..PerceptionConfig::default()
            },
            "search_turn",
        ),
        (
            PerceptionConfig {
                search_still_every: 0,
                ..PerceptionConfig::default()
            },
            "search_still_every",
        ),
    ] {
        let e = tagtrail_dock::Perception::new(
            sim.camera,
            dictionary.clone(),
            sim.printed_id,
            sim.marker_side,
            config,
        )
        .unwrap_err();
        assert!(e.to_string().contains(name), "{e}");
    }
}
