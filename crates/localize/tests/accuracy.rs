//! Rendered tripod videos with exact robot truth: position and heading errors.

mod common;

use common::{VecSource, render, tripod_spec, xy_heading};
use tagtrail_localize::{LocalizeConfig, Quiet, Status, localize};
use tagtrail_markers::builtin;

fn errors(
    trace: &tagtrail_localize::Trace,
    truth: &[tagtrail_geometry::Pose],
) -> (f64, f64, f64, usize) {
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    let mut head: f64 = 0.0;
    let mut n = 0;
    for r in &trace.records {
        if r.status != Status::Ok {
            continue;
        }
        let e = r.raw.unwrap();
        let (p, h) = xy_heading(&truth[r.frame as usize]);
        let d = ((e.x - p.x).powi(2) + (e.y - p.y).powi(2)).sqrt();
        sum += d;
        max = max.max(d);
        head = head.max(tagtrail_localize::robot::wrap(e.heading - h).abs());
        n += 1;
    }
    (sum / n.max(1) as f64, max, head, n)
}

#[test]
fn builtin_arena_tripod_per_frame_and_fixed() {
    let (frames, camera, truth) = render(&tripod_spec(8, 10.0, 0.3, 1.5));
    let layout = builtin::builtin_arena();
    let config = LocalizeConfig::default();
    let trace = localize(
        &mut VecSource::new(frames.clone()),
        &layout,
        &camera,
        &config,
        &mut Quiet,
    )
    .unwrap();
    assert_eq!(trace.records.len(), 8);
    let (mean, max, head, n) = errors(&trace, &truth);
    eprintln!(
        "per-frame: mean {:.4} cm max {:.4} cm heading {:.4} deg over {n}",
        mean * 100.0,
        max * 100.0,
        head.to_degrees()
    );
    assert_eq!(n, 8, "{:?}", trace.status_counts());
    assert!(mean < 0.0002 && max < 0.0005 && head.to_degrees() < 0.1);

    let fixed = LocalizeConfig {
        fixed_camera: Some(Default::default()),
        ..Default::default()
    };
    let trace = localize(
        &mut VecSource::new(frames),
        &layout,
        &camera,
        &fixed,
        &mut Quiet,
    )
    .unwrap();
    let (mean, max, head, n) = errors(&trace, &truth);
    eprintln!(
        "fixed: mean {:.4} cm max {:.4} cm heading {:.4} deg over {n}",
        mean * 100.0,
        max * 100.0,
        head.to_degrees()
    );
    assert_eq!(trace.periods.len(), 1);
    assert_eq!(n, 8);
    assert!(mean < 0.0002 && max < 0.0005 && head.to_degrees() < 0.1);
}

#[test]
fn fixed_camera_finds_the_bump_and_searches_windows_when_settled() {
    // 12 frames from one tripod position, then the tripod is bumped (5 cm, a slight turn) and
    // 12 more frames follow: two still periods, each localized with its own pose.
    let (mut frames, camera, mut truth) = render(&common::tripod_spec_from(
        [0.95, -0.75, 1.55],
        12,
        10.0,
        0.3,
        1.5,
    ));
    let (more, _, more_truth) = render(&common::tripod_spec_from(
        [1.0, -0.73, 1.56],
        12,
        10.0,
        0.6,
        1.5,
    ));
    for (k, mut f) in more.into_iter().enumerate() {
        f.index = 12 + k as u64;
        f.pts_seconds = (12 + k) as f64 / 10.0;
        frames.push(f);
    }
    truth.extend(more_truth);
    let layout = builtin::builtin_arena();
    // Batches of two frames, so that frames get hints (the state two batches back) well
    // before the bump: the pool fills, frames re-read the markers where the pose puts them,
    // and after the bump those re-reads fail and the frames are searched whole.
    let config = LocalizeConfig {
        fixed_camera: Some(tagtrail_localize::FixedCameraConfig {
            pool_frames: 4,
            ..Default::default()
        }),
        batch: 2,
        ..Default::default()
    };
    let trace = localize(
        &mut VecSource::new(frames),
        &layout,
        &camera,
        &config,
        &mut Quiet,
    )
    .unwrap();
    let periods: Vec<(u64, u64)> = trace
        .periods
        .iter()
        .map(|p| (p.first_frame, p.last_frame))
        .collect();
    assert_eq!(periods, vec![(0, 11), (12, 23)], "{periods:?}");
    assert!(
        trace
            .records
            .iter()
            .all(|r| r.period == Some((r.frame >= 12) as usize))
    );
    assert!(
        trace.windowed_frames >= 8,
        "windowed {}",
        trace.windowed_frames
    );
    let (mean, max, head, n) = errors(&trace, &truth);
    eprintln!(
        "bumped: mean {:.4} cm max {:.4} cm heading {:.4} deg over {n}, windowed {}",
        mean * 100.0,
        max * 100.0,
        head.to_degrees(),
        trace.windowed_frames
    );
    assert_eq!(n, 24);
    assert!(mean < 0.0002 && max < 0.0005 && head.to_degrees() < 0.1);
}

#[test]
fn robot_offset_and_forward_axis_come_from_the_layout() {
    // The robot's reference point 6 cm behind and 2 cm left of the marker centre, and the
    // marker mounted with its right edge forward.
    let spec = tripod_spec(4, 10.0, 0.6, 1.5).replace(
        "start = 0.6",
        "start = 0.6\nrobot = { dictionary = \"DICT_7X7_50\", id = 0, side = 0.09, height = 0.105, forward = \"right\", offset = [-0.06, 0.02] }",
    );
    let (frames, camera, truth) = render(&spec);
    let mut layout = builtin::builtin_arena();
    let robot = layout.robot.as_mut().unwrap();
    robot.forward = tagtrail_markers::layout::Forward::Right;
    robot.offset = [-0.06, 0.02];
    let trace = localize(
        &mut VecSource::new(frames.clone()),
        &layout,
        &camera,
        &LocalizeConfig::default(),
        &mut Quiet,
    )
    .unwrap();
    let (mean, max, head, n) = errors(&trace, &truth);
    eprintln!(
        "offset: mean {:.4} cm max {:.4} cm heading {:.4} deg",
        mean * 100.0,
        max * 100.0,
        head.to_degrees()
    );
    assert_eq!(n, 4);
    assert!(mean < 0.0003 && max < 0.0006 && head.to_degrees() < 0.1);
    // With the default (top edge forward, no offset) the same video reads 90° off and the
    // marker centre instead of the reference point.
    let trace = localize(
        &mut VecSource::new(frames),
        &builtin::builtin_arena(),
        &camera,
        &LocalizeConfig::default(),
        &mut Quiet,
    )
    .unwrap();
    let (_, _, head, _) = errors(&trace, &truth);
    assert!(
        (head.to_degrees() - 90.0).abs() < 0.2,
        "{}",
        head.to_degrees()
    );
}
