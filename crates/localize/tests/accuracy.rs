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
