//! A tracked marker is re-read from its predicted corners before its window is searched:
//! the sighting must be the search's, to a small fraction of a pixel.

use std::f64::consts::PI;

use tagtrail_dock::frames::Se2;
use tagtrail_dock::sim::SimConfig;
use tagtrail_dock::sim::world::World;
use tagtrail_dock::{DockConfig, Perception, PerceptionConfig};
use tagtrail_markers::Dictionary;

#[test]
fn a_reread_gives_the_search_s_corners() {
    let (sim, cfg) = (SimConfig::default(), DockConfig::default());
    let mut world = World::new(&sim, &Se2::identity()).unwrap();
    let make = |reread: bool| {
        Perception::new(
            sim.camera,
            Dictionary::predefined(&sim.dictionary).unwrap(),
            cfg.dock.marker_id,
            cfg.dock.marker_side,
            PerceptionConfig {
                reread,
                ..PerceptionConfig::default()
            },
        )
        .unwrap()
    };
    let t_robot_camera = cfg.mount.t_robot_camera();
    for (k, (range, side, turn)) in [(0.8, 0.05, 0.1), (0.5, -0.03, -0.2), (0.32, 0.0, 0.02)]
        .into_iter()
        .enumerate()
    {
        let (mut with, mut without) = (make(true), make(false));
        // Found by a search, then seen again a little nearer: odometry predicts it there.
        let first = Se2::new(range + 0.05, side, PI + turn);
        let then = Se2::new(range, side, PI + turn);
        for (per, seed) in [(&mut with, 1), (&mut without, 1)] {
            per.predict(&first, &t_robot_camera);
            let roi = per.roi();
            let img = world
                .render(&(first.to_pose(0.0) * t_robot_camera), roi, 0.0, 0.0, seed)
                .unwrap();
            assert!(per.process_window(&img, roi, 0.0).dock.is_some());
            per.predict(&then, &t_robot_camera);
        }
        let roi = with.roi();
        assert_eq!(roi, without.roi());
        let img = world
            .render(
                &(then.to_pose(0.0) * t_robot_camera),
                roi,
                0.0,
                0.0,
                10 + k as u64,
            )
            .unwrap();
        let a = with.process_window(&img, roi, 0.1).dock.expect("re-read");
        let b = without
            .process_window(&img, roi, 0.1)
            .dock
            .expect("searched");
        let worst = a
            .corners
            .iter()
            .zip(&b.corners)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        // The two start from other quads, so a re-read that ran lands a little elsewhere:
        // the very same corners would mean it fell back to the search.
        assert!(worst > 0.0, "range {range}: the re-read did not run");
        assert!(
            worst < 0.01,
            "range {range}: re-read corners {worst:.4} px from the search's"
        );
    }
}
