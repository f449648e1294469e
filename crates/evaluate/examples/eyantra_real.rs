//! Evaluates the real e-Yantra 2012 traces (`../shared/data/eyantra-2012-arena`) against
//! `Ideal_File.txt`, raw and registered, and prints the metrics:
//! `cargo run --release -p tagtrail-evaluate --example eyantra_real [DATA_DIR]`.

use std::path::PathBuf;

use tagtrail_evaluate::{EvaluateConfig, Evaluator, GraphOptions, Sample, Trace, TrackGraph};
use tagtrail_geometry::nalgebra::Point2;
use tagtrail_io::trace::{IdealOptions, LengthUnit, read_ideal, read_trace};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../../shared/data/eyantra-2012-arena")
        });
    if !dir.exists() {
        println!("SKIPPED: {} is absent", dir.display());
        return Ok(());
    }
    let ideal = read_ideal(
        dir.join("Ideal_File.txt").to_str().unwrap_or_default(),
        &IdealOptions::default(),
    )?;
    let graph = TrackGraph::from_track(
        &ideal.track,
        Some(&ideal.branch_ids),
        GraphOptions::default(),
    )?;
    for w in graph.warnings() {
        println!("graph: {w}");
    }
    {
        let ev = Evaluator::new(graph.clone(), EvaluateConfig::default())?;
        for name in ["1.csv", "2.csv"] {
            let f = read_trace(&dir.join("traces").join(name), LengthUnit::Cm)?;
            let all = Trace::new(
                f.rows
                    .iter()
                    .map(|r| Sample {
                        frame: r.frame,
                        t: r.t,
                        p: Point2::new(r.x, r.y),
                        heading: r.heading,
                    })
                    .collect(),
            )?;
            let mut cfg = EvaluateConfig::default();
            cfg.registration.max_samples = 1_000_000;
            let full = Evaluator::new(graph.clone(), cfg)?
                .evaluate(&all)?
                .registration;
            let sub = ev.evaluate(&all)?.registration;
            if let (Some(a), Some(b)) = (full, sub) {
                let (lo, hi) = graph.bounds();
                let d = [lo, hi, Point2::new(lo.x, hi.y), Point2::new(hi.x, lo.y)]
                    .iter()
                    .map(|p| (a.transform.apply(*p) - b.transform.apply(*p)).norm())
                    .fold(0.0, f64::max);
                println!(
                    "{name}: registration from all samples vs {}: differs by at most {:.4} cm over the track",
                    ev.config().registration.max_samples,
                    d * 100.0
                );
            }
            for l in [-0.03, 0.0, 0.03, 0.045, 0.06, 0.09] {
                let trace = Trace::new(
                    f.rows
                        .iter()
                        .map(|r| Sample {
                            frame: r.frame,
                            t: r.t,
                            p: Point2::new(r.x + l * r.heading.cos(), r.y + l * r.heading.sin()),
                            heading: r.heading,
                        })
                        .collect(),
                )?;
                let r = ev.evaluate(&trace)?;
                let mut d: Vec<f64> = r.samples.iter().map(|s| s.deviation).collect();
                d.sort_by(f64::total_cmp);
                println!(
                    "{name} reference {:.1} cm ahead of the marker: mean {:.2} median {:.2} p90 {:.2} cm",
                    l * 100.0,
                    r.metrics.mean_deviation_m * 100.0,
                    d[d.len() / 2] * 100.0,
                    d[d.len() * 9 / 10] * 100.0
                );
            }
        }
    }
    for (apply, ahead) in [(false, 0.0), (false, 0.045), (true, 0.0), (true, 0.045)] {
        let mut cfg = EvaluateConfig::default();
        cfg.registration.apply = apply;
        cfg.trace.reference_offset_m = [ahead, 0.0];
        let ev = Evaluator::new(graph.clone(), cfg)?;
        println!(
            "route {:.1} cm, tolerance {:.2} cm, corridor {:.1} cm, reference {:.1} cm ahead, registration applied: {apply}",
            ev.route().length() * 100.0,
            ev.tolerance() * 100.0,
            ev.corridor() * 100.0,
            ahead * 100.0
        );
        for name in ["1.csv", "2.csv"] {
            let f = read_trace(&dir.join("traces").join(name), LengthUnit::Cm)?;
            let trace = Trace::new(
                f.rows
                    .iter()
                    .map(|r| Sample {
                        frame: r.frame,
                        t: r.t,
                        p: Point2::new(r.x, r.y),
                        heading: r.heading,
                    })
                    .collect(),
            )?;
            let r = ev.evaluate(&trace)?;
            let m = &r.metrics;
            println!(
                "{name}: finished {} start {} completion {:.3} progress {:.3} mean {:.2} rms {:.2} p95 {:.2} max {:.2} cm, off {:.1} s in {} episodes, skipped {:.1} cm (jumps {:.1}), error {:.1} cm.s, time {:.2} s, glitches {}, lost {}",
                m.finished,
                m.start_valid,
                m.completion,
                m.max_progress,
                m.mean_deviation_m * 100.0,
                m.rms_deviation_m * 100.0,
                m.p95_deviation_m * 100.0,
                m.max_deviation_m * 100.0,
                m.off_track_s,
                m.episodes,
                m.skipped_m * 100.0,
                m.skipped_in_jumps_m * 100.0,
                m.accumulated_error_m_s * 100.0,
                m.time_s,
                m.glitches,
                m.lost_samples
            );
            if let Some(fit) = &r.registration {
                let t = fit.transform;
                println!(
                    "  fit: scale {:.5} rot {:.3} deg shift ({:.2}, {:.2}) cm, max shift {:.2} cm, mean {:.2} -> {:.2} cm, {} samples",
                    t.scale,
                    t.rotation.to_degrees(),
                    t.translation[0] * 100.0,
                    t.translation[1] * 100.0,
                    fit.max_shift_m * 100.0,
                    fit.mean_before_m * 100.0,
                    fit.mean_after_m * 100.0,
                    fit.samples_used
                );
            }
            for k in r.skips.iter().filter(|k| k.length_m() >= 0.02) {
                let mid = k.track.get(k.track.len() / 2).copied().unwrap_or([0.0; 2]);
                println!(
                    "  skip {:?} {:.1} cm, progress {:.0}-{:.0} cm, {:.1}-{:.1} s, around ({:.0}, {:.0}) cm",
                    k.kind,
                    k.length_m() * 100.0,
                    k.from_m * 100.0,
                    k.to_m * 100.0,
                    k.leave_s,
                    k.rejoin_s,
                    mid[0] * 100.0,
                    mid[1] * 100.0
                );
            }
            for w in &r.warnings {
                println!("  warning: {w}");
            }
        }
    }
    Ok(())
}
