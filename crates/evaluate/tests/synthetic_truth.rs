//! Synthetic truth: runs made from the built-in arena's route with known perturbations give
//! the known answers (skip and completion within 1 %, deviation within 0.5 mm).

use tagtrail_evaluate::synth::{Bump, Ride, SynthRun, route_polyline, synth_trace};
use tagtrail_evaluate::{
    EvaluateConfig, Evaluator, GraphOptions, RankRule, RunResult, Similarity, TrackGraph, rank,
};

fn evaluator(cfg: EvaluateConfig) -> Evaluator {
    let track = tagtrail_markers::builtin::builtin_arena().track.unwrap();
    let graph = TrackGraph::from_track(&track, None, GraphOptions::default()).unwrap();
    Evaluator::new(graph, cfg).unwrap()
}

fn run(ev: &Evaluator, r: &SynthRun) -> RunResult {
    let trace = synth_trace(ev.graph(), ev.route(), r).unwrap();
    ev.evaluate(&trace).unwrap()
}

/// Route progress of node `id` (it lies on the route's shortest way).
fn progress_of(ev: &Evaluator, id: u32) -> f64 {
    let g = ev.graph();
    let n = g.node_index(id).unwrap();
    ev.route().length() - g.node_distance(n, g.finish())
}

fn close(what: &str, got: f64, want: f64, tol: f64) {
    eprintln!(
        "{what}: got {got:.6}, want {want:.6}, error {:.6} (allowed {tol})",
        (got - want).abs()
    );
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} ± {tol}"
    );
}

#[test]
fn a_clean_run_is_perfect() {
    let ev = evaluator(EvaluateConfig::default());
    let r = run(&ev, &SynthRun::default());
    let m = &r.metrics;
    assert!(m.finished && m.start_valid, "{m:?}");
    close("completion", m.completion, 1.0, 1e-9);
    close("skipped", m.skipped_m, 0.0, 1e-9);
    assert!(m.max_deviation_m < 1e-9, "{}", m.max_deviation_m);
    assert_eq!(m.episodes, 0);
    // Time from the start line (10 cm) to the finish line (10 cm before the end).
    close("time", m.time_s, (ev.route().length() - 0.2) / 0.12, 0.01);
}

#[test]
fn noise_gives_the_expected_mean_deviation() {
    let ev = evaluator(EvaluateConfig::default());
    let sigma = 0.005;
    let r = run(
        &ev,
        &SynthRun {
            noise_m: sigma,
            seed: 7,
            ..Default::default()
        },
    );
    let m = &r.metrics;
    // The distance to a line of a point with isotropic noise is |N(0, σ²)|: mean σ√(2/π).
    close(
        "mean deviation",
        m.mean_deviation_m,
        sigma * (2.0 / std::f64::consts::PI).sqrt(),
        0.0005,
    );
    close("rms deviation", m.rms_deviation_m, sigma, 0.0005);
    assert!(m.finished);
    close("completion", m.completion, 1.0, 0.01);
    assert!(m.skipped_m < 0.01 * ev.route().length(), "{}", m.skipped_m);
    assert_eq!(m.episodes, 0);
}

#[test]
fn a_known_excursion_is_measured() {
    let cfg = EvaluateConfig::default();
    let ev = evaluator(cfg.clone());
    let (start, len, h) = (0.2, 0.4, 0.06);
    let r = run(
        &ev,
        &SynthRun {
            bumps: vec![Bump {
                start_m: start,
                length_m: len,
                height_m: h,
            }],
            ..Default::default()
        },
    );
    let m = &r.metrics;
    close("max deviation", m.max_deviation_m, h, 0.0005);
    assert_eq!(m.episodes, 1, "{:?}", r.episodes);
    // Off the line where h·sin²(πw) > tol, back on below tol - hysteresis; the track is
    // skipped where the bump is outside the following corridor: h·sin²(πw) > corridor.
    let tol = ev.tolerance();
    let w1 = (tol / h).sqrt().asin() / std::f64::consts::PI;
    let w2 = ((tol - cfg.hysteresis_m) / h).sqrt().asin() / std::f64::consts::PI;
    let wc = (ev.corridor() / h).sqrt().asin() / std::f64::consts::PI;
    let skip = len * (1.0 - 2.0 * wc);
    close("corridor", ev.corridor(), 0.04, 1e-12);
    close("skipped", m.skipped_m, skip, 0.01 * skip);
    assert_eq!(r.skips.len(), 1, "{:?}", r.skips);
    close("skip from", r.skips[0].from_m, start + len * wc, 0.002);
    let e = &r.episodes[0];
    close("episode skip", e.skipped_m, skip, 0.01 * skip);
    close("episode max", e.max_deviation_m, h, 0.0005);
    close(
        "leave",
        e.leave_progress_m.unwrap(),
        start + len * w1,
        0.002,
    );
    // The robot drives the bump's curve at 0.12 m/s: the episode lasts the curve's length
    // between the crossings (integrated here) over the speed, within a frame.
    let (u1, u2) = (start + len * w1, start + len * (1.0 - w2));
    let k = std::f64::consts::PI / len;
    let steps = 10_000;
    let curve: f64 = (0..steps)
        .map(|i| {
            let u = u1 + (u2 - u1) * (i as f64 + 0.5) / steps as f64;
            let slope = h * 2.0 * (k * (u - start)).sin() * (k * (u - start)).cos() * k;
            (1.0 + slope * slope).sqrt() * (u2 - u1) / steps as f64
        })
        .sum();
    close("episode duration", e.duration_s(), curve / 0.12, 0.04);
    close(
        "completion",
        m.completion,
        1.0 - skip / ev.route().length(),
        0.0005,
    );
    assert!(m.finished);
    // A smaller excursion that stays inside the tolerance: measured, not an episode.
    let r = run(
        &ev,
        &SynthRun {
            bumps: vec![Bump {
                start_m: start,
                length_m: len,
                height_m: 0.015,
            }],
            ..Default::default()
        },
    );
    close("max deviation", r.metrics.max_deviation_m, 0.015, 0.0005);
    assert_eq!(r.metrics.episodes, 0);
    close("completion", r.metrics.completion, 1.0, 1e-6);
}

#[test]
fn a_known_shortcut_is_skipped_length() {
    let ev = evaluator(EvaluateConfig::default());
    // The route turns down at grid node 7 (an L corner): cut it with a chord from d before
    // to d after: the robot truly leaves the line and rejoins it farther along.
    let c = progress_of(&ev, 7);
    let d = 0.2;
    let r = run(
        &ev,
        &SynthRun {
            shortcut: Some((c - d, c + d)),
            ..Default::default()
        },
    );
    // Skipped where the chord is outside the corridor around both legs (it leaves leg 1
    // at corridor·1 from it, 45°: progress c - d + corridor; symmetric on leg 2).
    let skip = 2.0 * d - 2.0 * ev.corridor();
    let m = &r.metrics;
    assert_eq!(m.episodes, 1, "{:?}", r.episodes);
    close("skipped", m.skipped_m, skip, 0.01 * skip);
    close("episode skip", r.episodes[0].skipped_m, skip, 0.01 * skip);
    assert!(
        r.skips[0].track.len() >= 3,
        "the skipped track goes round the corner: {:?}",
        r.skips[0].track
    );
    // Every sample on the chord is min(distance to either leg) from the line; node 7 is at
    // (0.30, 1.55), the legs run along y = 1.55 and x = 0.30.
    let errors: Vec<f64> = r
        .samples
        .iter()
        .filter(|s| (0.3..=0.5).contains(&s.p[0]) && (1.35..=1.55).contains(&s.p[1]))
        .map(|s| (s.deviation - (1.55 - s.p[1]).min(s.p[0] - 0.3)).abs())
        .collect();
    assert!(errors.len() > 50, "{}", errors.len());
    close(
        "worst deviation error on the chord",
        errors.iter().copied().fold(0.0, f64::max),
        0.0,
        0.0005,
    );
    close("max deviation", m.max_deviation_m, d / 2.0, 0.003);
    close(
        "completion",
        m.completion,
        1.0 - skip / ev.route().length(),
        0.01,
    );
    assert!(m.finished);
}

/// +1 where the route turns left at progress `u`, -1 where it turns right.
fn turn_sign(ev: &Evaluator, u: f64) -> f64 {
    let pts = route_polyline(ev.graph(), ev.route());
    let at = |s: f64| {
        let mut acc = 0.0;
        for w in pts.windows(2) {
            let l = (w[1] - w[0]).norm();
            if acc + l >= s {
                return w[0] + (w[1] - w[0]) * ((s - acc) / l);
            }
            acc += l;
        }
        *pts.last().unwrap()
    };
    let (a, b, c) = (at(u - 0.02), at(u), at(u + 0.02));
    let (v, w) = (b - a, c - b);
    (v.x * w.y - v.y * w.x).signum()
}

#[test]
fn riding_parallel_inside_a_curve_is_off_track_but_skips_nothing() {
    let cfg = EvaluateConfig::default();
    let ev = evaluator(cfg.clone());
    // The marker rides 3 cm inside the first quarter turn (progress 0.90..1.37, R 30 cm)
    // and inside the loop (1.77..2.24, R 15 cm), eased in and out over 8 cm.
    let rides: Vec<Ride> = [(0.80, 0.70), (1.69, 0.63)]
        .iter()
        .map(|&(start_m, length_m)| Ride {
            start_m,
            length_m,
            offset_m: 0.03 * turn_sign(&ev, start_m + length_m / 2.0),
            ramp_m: 0.08,
        })
        .collect();
    assert!(rides.iter().all(|r| r.offset_m.abs() == 0.03));
    let synth = SynthRun {
        rides: rides.clone(),
        ..Default::default()
    };
    let r = run(&ev, &synth);
    let m = &r.metrics;
    close("max deviation", m.max_deviation_m, 0.03, 0.0005);
    assert!(m.episodes >= 2 && m.off_track_s > 5.0, "{m:?}");
    close("skipped", m.skipped_m, 0.0, 1e-6);
    close("completion", m.completion, 1.0, 1e-6);
    assert!(m.finished && r.skips.is_empty(), "{:?}", r.skips);
    // The corridor decides: narrowed to 2.5 cm, the first ride's plateau (offset above
    // 2.5 cm where (1 - cos πx)/2 > 5/6 on the ramps) is skipped. (Only the first: beside
    // the loop's junction a point 3 cm off the stem is within 2.5 cm of the other half.)
    let narrow = evaluator(EvaluateConfig {
        corridor_m: Some(0.025),
        ..cfg
    });
    let one = SynthRun {
        rides: rides[..1].to_vec(),
        ..Default::default()
    };
    let r = run(&narrow, &one);
    let x = (-2.0f64 / 3.0).acos() / std::f64::consts::PI;
    let want = rides[0].length_m - 2.0 * rides[0].ramp_m * x;
    close(
        "skipped, corridor 2.5 cm",
        r.metrics.skipped_m,
        want,
        0.01 * want,
    );
    assert_eq!(r.skips.len(), 1, "{:?}", r.skips);
    assert_eq!(r.skips[0].kind, tagtrail_evaluate::SkipKind::Shortcut);
}

#[test]
fn a_run_stopped_at_60_percent() {
    let ev = evaluator(EvaluateConfig::default());
    let r = run(
        &ev,
        &SynthRun {
            stop_at: 0.6,
            noise_m: 0.004,
            ..Default::default()
        },
    );
    let m = &r.metrics;
    assert!(!m.finished);
    close("completion", m.completion, 0.6, 0.006);
    close("max progress", m.max_progress, 0.6, 0.006);
    assert!(m.finish_time_s.is_none());
}

#[test]
fn registration_finds_and_corrects_a_mis_registered_frame() {
    let truth = Similarity {
        scale: 1.0048,
        rotation: 0.002,
        translation: [0.0169, 0.0275],
    };
    let mut cfg = EvaluateConfig::default();
    let ev = evaluator(cfg.clone());
    let clean = synth_trace(
        ev.graph(),
        ev.route(),
        &SynthRun {
            noise_m: 0.004,
            ..Default::default()
        },
    )
    .unwrap();
    // The trace as a mis-registered judge would see it: in another frame.
    let inv = truth.inverse();
    let moved = clean.map_positions(|p| inv.apply(p));
    let raw = ev.evaluate(&moved).unwrap();
    let fit = raw.registration.unwrap();
    assert!(fit.warn, "{fit:?}");
    // The fitted transform puts every point of the arena within 2 mm of where the true one
    // does (300 samples of a run with 4 mm noise).
    let (lo, hi) = ev.graph().bounds();
    let worst = [
        lo,
        hi,
        nalgebra::Point2::new(lo.x, hi.y),
        nalgebra::Point2::new(hi.x, lo.y),
    ]
    .iter()
    .map(|p| (fit.transform.apply(*p) - truth.apply(*p)).norm())
    .fold(0.0, f64::max);
    close("registration error over the arena", worst, 0.0, 0.002);
    close("scale", fit.transform.scale, truth.scale, 1e-3);
    assert!(
        raw.metrics.mean_deviation_m > 0.01,
        "{}",
        raw.metrics.mean_deviation_m
    );
    cfg.registration.apply = true;
    let fixed = evaluator(cfg).evaluate(&moved).unwrap();
    assert!(fixed.registered);
    let base = ev.evaluate(&clean).unwrap();
    close(
        "corrected mean deviation",
        fixed.metrics.mean_deviation_m,
        base.metrics.mean_deviation_m,
        0.0005,
    );
    assert!(fixed.metrics.finished && fixed.metrics.episodes == 0);
}

#[test]
fn glitches_and_gaps_do_not_break_the_run() {
    let ev = evaluator(EvaluateConfig::default());
    let trace = synth_trace(ev.graph(), ev.route(), &SynthRun::default()).unwrap();
    let mut s = trace.samples().to_vec();
    // One-frame jump of 20 cm, and 10 frames missing.
    s[300].p.x += 0.2;
    s.drain(500..510);
    let r = ev
        .evaluate(&tagtrail_evaluate::Trace::new(s).unwrap())
        .unwrap();
    let m = &r.metrics;
    assert_eq!(m.glitches, 1);
    assert_eq!(m.gaps, 1);
    assert_eq!(m.missing_frames, 10);
    assert_eq!(m.episodes, 0);
    close("completion", m.completion, 1.0, 1e-6);
    assert!(m.skipped_m < 1e-9);
}

#[test]
fn ranking_puts_finished_first_and_ties_are_explicit() {
    let ev = evaluator(EvaluateConfig::default());
    let clean = run(&ev, &SynthRun::default()).metrics;
    let c7 = progress_of(&ev, 7);
    let cut = run(
        &ev,
        &SynthRun {
            shortcut: Some((c7 - 0.2, c7 + 0.2)),
            ..Default::default()
        },
    )
    .metrics;
    let stopped = run(
        &ev,
        &SynthRun {
            stop_at: 0.5,
            ..Default::default()
        },
    )
    .metrics;
    let runs = [&stopped, &cut, &clean, &clean];
    let r = rank(&runs, &RankRule::default());
    let order: Vec<usize> = r.iter().map(|x| x.index).collect();
    assert_eq!(order, vec![2, 3, 1, 0]);
    assert_eq!((r[0].rank, r[1].rank, r[2].rank, r[3].rank), (1, 1, 3, 4));
    assert!(r[0].tied && r[1].tied && !r[2].tied);
    assert_eq!(r[3].tier, 2);
    // A weighted rule never divides: a zero-time, zero-error run still gets a finite score.
    let w: RankRule = "weighted:skipped=1,error=0.5,time=0.1".parse().unwrap();
    let r = rank(&runs, &w);
    assert!(r.iter().all(|x| x.score.unwrap().is_finite()));
    assert_eq!(r[0].index, 2);
    assert!("weighted:speed=1".parse::<RankRule>().is_err());
    assert_eq!(w.to_string(), "weighted:skipped=1,error=0.5,time=0.1");
}
