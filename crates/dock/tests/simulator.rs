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
