//! Judging speed: `cargo bench -p tagtrail-evaluate`.
//!
//! - `judge_1000x2500`: 1000 synthetic runs of 2500 samples each (100 s at 25 fps, noise
//!   7 mm, each with an excursion, every third with a shortcut) on the built-in arena's
//!   track, evaluated (registration estimated, map matching, metrics) on all cores and
//!   ranked. Target: under 1 s on 2 cores.
//! - `one_run_2500`: one of those runs on one core.

use criterion::{Criterion, criterion_group, criterion_main};
use rayon::prelude::*;
use tagtrail_evaluate::synth::{Bump, SynthRun, synth_trace};
use tagtrail_evaluate::{
    EvaluateConfig, Evaluator, GraphOptions, RankRule, Trace, TrackGraph, rank,
};

fn setup() -> (Evaluator, Vec<Trace>) {
    let track = tagtrail_markers::builtin::builtin_arena()
        .track
        .expect("a track");
    let graph = TrackGraph::from_track(&track, None, GraphOptions::default()).expect("a graph");
    let ev = Evaluator::new(graph, EvaluateConfig::default()).expect("valid config");
    let len = ev.route().length();
    let traces: Vec<Trace> = (0..1000u64)
        .map(|i| {
            let run = SynthRun {
                // 2500 samples over the route at 25 fps.
                speed_m_s: len / 99.0,
                noise_m: 0.007,
                seed: i,
                bumps: vec![Bump {
                    start_m: 0.2 + (i % 7) as f64 * 0.05,
                    length_m: 0.3,
                    height_m: 0.05,
                }],
                shortcut: (i % 3 == 0).then_some((3.0, 3.4)),
                ..Default::default()
            };
            let t = synth_trace(ev.graph(), ev.route(), &run).expect("a trace");
            Trace::new(t.samples()[..t.len().min(2500)].to_vec()).expect("a trace")
        })
        .collect();
    (ev, traces)
}

fn bench(c: &mut Criterion) {
    let (ev, traces) = setup();
    let total: usize = traces.iter().map(Trace::len).sum();
    assert!(total >= 2_400_000, "{total} samples");
    let mut g = c.benchmark_group("evaluate");
    g.sample_size(10);
    g.bench_function("judge_1000x2500", |b| {
        b.iter(|| {
            let results: Vec<_> = traces
                .par_iter()
                .map(|t| ev.evaluate(t).expect("evaluates"))
                .collect();
            let metrics: Vec<_> = results.iter().map(|r| &r.metrics).collect();
            rank(&metrics, &RankRule::default())
        })
    });
    g.bench_function("one_run_2500", |b| {
        b.iter(|| ev.evaluate(&traces[0]).expect("evaluates"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
