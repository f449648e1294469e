//! Each method, driven by exact sightings on a perfect base (no rendering, noise, slip or
//! latency), reaches the goal of a known geometry: what is left is the method's own error.

use nalgebra::Vector3;
use tagtrail_dock::frames::{Se2, marker_on_face};
use tagtrail_dock::perception::{FrameResult, MarkerSighting};
use tagtrail_dock::{DockConfig, Docker, Input, Method, Phase};

/// Runs `method` from `start` (world; dock at the origin facing +x) with perfect sensing.
fn dock(method: Method, start: Se2) -> (Phase, Se2, f64) {
    dock_sensing(method, start, |_| 0.0)
}

/// As [`dock`], with the sensed marker turned about its vertical axis by `bias(ψ)`, ψ the
/// true yaw of the goal seen from the robot.
fn dock_sensing(method: Method, start: Se2, bias: impl Fn(f64) -> f64) -> (Phase, Se2, f64) {
    let cfg = DockConfig::default();
    let t_world_marker = marker_on_face(&Se2::identity(), cfg.mount.height);
    let t_robot_camera = cfg.mount.t_robot_camera();
    let hfov_half = 35f64.to_radians();
    let mut docker = Docker::new(method, cfg.clone()).unwrap();
    let mut robot = start;
    let dt = 0.05;
    for k in 0..4000 {
        let t = k as f64 * dt;
        let t_camera_marker = (robot.to_pose(0.0) * t_robot_camera).inverse() * t_world_marker;
        let t_robot_marker = t_robot_camera * t_camera_marker;
        let psi = robot.inverse().compose(&goal()).theta;
        let turn = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), bias(psi));
        let t_robot_marker = nalgebra::Isometry3::from_parts(
            t_robot_marker.translation,
            turn * t_robot_marker.rotation,
        );
        let t_camera_marker = t_robot_camera.inverse() * t_robot_marker;
        let p = t_camera_marker.translation.vector;
        let in_view = p.z > 0.05 && (p.x / p.z).atan().abs() < hfov_half;
        let facing = (t_camera_marker.rotation * Vector3::z()).z < 0.0;
        let frame = FrameResult {
            capture_time: t,
            dock: (in_view && facing).then(|| MarkerSighting {
                t_camera_marker,
                ambiguity: 10.0,
                rms_px: 0.0,
                corners: [nalgebra::Point2::origin(); 4],
            }),
            other_ids: vec![],
        };
        let out = docker.step(&Input {
            time: t,
            odometry: Some(robot),
            frame: Some(frame),
        });
        if out.phase.is_final() {
            return (out.phase, robot, t);
        }
        let c = out.command;
        let (s, co) = (robot.theta + c.w * dt / 2.0).sin_cos();
        robot = Se2::new(
            robot.x + c.v * dt * co,
            robot.y + c.v * dt * s,
            robot.theta + c.w * dt,
        );
    }
    panic!("{method:?} did not finish");
}

/// The goal of the default dock at the origin.
fn goal() -> Se2 {
    Se2::new(0.3, 0.0, std::f64::consts::PI)
}

#[test]
fn every_method_reaches_the_goal_with_perfect_sensing() {
    let goal = goal();
    let starts = [
        Se2::new(0.9, 0.0, std::f64::consts::PI),
        Se2::new(0.85, 0.25, std::f64::consts::PI - 0.4),
        Se2::new(0.8, -0.3, std::f64::consts::PI + 0.3),
    ];
    for method in [
        Method::Straight,
        Method::Manhattan,
        Method::Curvature,
        Method::Best,
    ] {
        for start in starts {
            let (phase, end, t) = dock(method, start);
            assert_eq!(phase, Phase::Docked, "{method:?} from {start:?}");
            let pos = (end.x - goal.x).hypot(end.y - goal.y);
            let head = tagtrail_dock::frames::wrap(end.theta - goal.theta)
                .abs()
                .to_degrees();
            let (max_pos, max_head) = match method {
                Method::Curvature => (0.012, 1.5),
                Method::Best => (0.004, 0.6),
                _ => (0.005, 0.5),
            };
            assert!(
                pos < max_pos && head < max_head,
                "{method:?} from {start:?}: {pos} m {head} deg after {t} s"
            );
        }
    }
}

#[test]
fn control_trusts_navigation_and_stops_at_once() {
    let start = Se2::new(0.9, 0.1, 3.0);
    let (phase, end, t) = dock(Method::Control, start);
    assert_eq!(phase, Phase::Docked);
    assert_eq!(end, start);
    assert_eq!(t, 0.0);
}

#[test]
fn best_settles_when_the_heading_reads_twice_the_truth_face_on() {
    // Seen face on, the marker's normal is poorly conditioned: in the simulator the measured
    // goal heading is about twice the truth within ±0.6°. Correcting by the reading overshoots
    // into a ±0.5° limit cycle; `best` measures the reading's gain and settles.
    let max = 0.6f64.to_radians();
    for start in [
        Se2::new(0.9, 0.0, std::f64::consts::PI - 0.01),
        Se2::new(0.85, 0.25, std::f64::consts::PI - 0.4),
        Se2::new(0.8, -0.3, std::f64::consts::PI + 0.3),
    ] {
        let (phase, end, t) = dock_sensing(Method::Best, start, |psi| psi.clamp(-max, max));
        assert_eq!(phase, Phase::Docked, "from {start:?} after {t} s");
        let head = tagtrail_dock::frames::wrap(end.theta - goal().theta).abs();
        assert!(head < 0.35f64.to_radians(), "from {start:?}: {head} rad");
    }
}

#[test]
fn the_search_sweeps_left_then_turns_right_once_round() {
    let cfg = DockConfig::default();
    let mut docker = Docker::new(Method::Best, cfg.clone()).unwrap();
    let (mut heading, dt) = (0.0f64, 0.05);
    let (mut highest, mut lowest) = (0.0f64, 0.0f64);
    for k in 0..4000 {
        let t = k as f64 * dt;
        let out = docker.step(&Input {
            time: t,
            odometry: Some(Se2::new(0.0, 0.0, heading)),
            frame: Some(FrameResult {
                capture_time: t,
                dock: None,
                other_ids: vec![],
            }),
        });
        if let Phase::Failed(f) = &out.phase {
            assert!(
                matches!(f, tagtrail_dock::Failure::MarkerNotFound { .. }),
                "{f:?}"
            );
            let step = cfg.search_rate * dt;
            // Left by the sweep first, then right until a full turn from there.
            assert!((highest - cfg.search_sweep).abs() <= step, "{highest}");
            let end = cfg.search_sweep - std::f64::consts::TAU;
            assert!((lowest - end).abs() <= step, "{lowest} vs {end}");
            return;
        }
        assert!(!out.phase.is_final(), "{:?}", out.phase);
        if out.command.w < 0.0 {
            assert!(
                highest >= cfg.search_sweep,
                "turned right before the sweep's end"
            );
        }
        heading += out.command.w * dt;
        highest = highest.max(heading);
        lowest = lowest.min(heading);
    }
    panic!("the search never ended");
}

#[test]
fn a_marker_beside_the_view_is_found_without_a_turn_round() {
    // The marker 50° to the left or right: outside the 70° view. A search in one direction
    // turns ~300° (10 s at 0.5 rad/s) when it starts the wrong way; the sweep finds it on
    // its first leg, or on the second after about 35 + 35 + 15°.
    let goal = goal();
    let mut times = Vec::new();
    for side in [1.0, -1.0] {
        let start = Se2::new(0.9, 0.0, std::f64::consts::PI - side * 50f64.to_radians());
        let (phase, end, t) = dock(Method::Best, start);
        assert_eq!(phase, Phase::Docked);
        let err = (end.x - goal.x).hypot(end.y - goal.y);
        assert!(err < 0.002, "{err}");
        times.push(t);
    }
    let right = DockConfig::default().search_sweep * 2.0 / DockConfig::default().search_rate;
    assert!(times[1] - times[0] < right + 1.0, "{times:?}");
    assert!(times[1] - times[0] > right - 1.0, "{times:?}");
}
