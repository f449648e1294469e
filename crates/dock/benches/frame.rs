//! Cost of one simulated camera frame: `cargo bench -p tagtrail-dock`.
//!
//! At 0.9, 0.5 and 0.3 m from the dock (the start, mid-approach, the goal): rendering the
//! whole 640×480 image (a search) and the tracking window, and detection + pose in each.
//! A docking reads ~20-70 frames, mostly windows, plus a few whole-image searches.

use criterion::{Criterion, criterion_group, criterion_main};
use tagtrail_dock::frames::Se2;
use tagtrail_dock::sim::SimConfig;
use tagtrail_dock::sim::world::World;
use tagtrail_dock::{DockConfig, Perception, PerceptionConfig, Roi};
use tagtrail_markers::Dictionary;

fn bench(c: &mut Criterion) {
    let sim = SimConfig::default();
    let cfg = DockConfig::default();
    let mut world = World::new(&sim, &Se2::identity()).expect("world");
    // It measures rendering: every render rasterises.
    world.set_reuse(false);
    let mut per = Perception::new(
        sim.camera,
        Dictionary::predefined(&sim.dictionary).expect("dictionary"),
        cfg.dock.marker_id,
        cfg.dock.marker_side,
        PerceptionConfig::default(),
    )
    .expect("perception");
    let mut g = c.benchmark_group("dock_frame");
    g.sample_size(10);
    let full = Roi::full(&sim.camera);
    for range in [0.9, 0.5, 0.3] {
        let robot = Se2::new(range, 0.02, std::f64::consts::PI + 0.05);
        let t_world_camera = robot.to_pose(0.0) * cfg.mount.t_robot_camera();
        let img = world
            .render(&t_world_camera, full, 0.0, 0.0, 1)
            .expect("renders");
        per.reset();
        assert!(per.process_window(&img, full, 0.0).dock.is_some());
        let roi = per.roi();
        let crop = world
            .render(&t_world_camera, roi, 0.0, 0.0, 1)
            .expect("renders");
        eprintln!("{range} m: window {}x{}", roi.width, roi.height);
        g.bench_function(format!("render_full_{range}m"), |b| {
            b.iter(|| {
                world
                    .render(&t_world_camera, full, 0.0, 0.0, 1)
                    .expect("renders")
            })
        });
        g.bench_function(format!("render_window_{range}m"), |b| {
            b.iter(|| {
                world
                    .render(&t_world_camera, roi, 0.0, 0.0, 1)
                    .expect("renders")
            })
        });
        g.bench_function(format!("detect_full_{range}m"), |b| {
            b.iter(|| {
                per.reset();
                per.process_window(&img, full, 0.0)
            })
        });
        g.bench_function(format!("detect_window_{range}m"), |b| {
            b.iter(|| per.process_window(&crop, roi, 0.0))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
