//! The judge's numbers for one run, from its matched samples.
//!
//! Definitions (SI units; the metrics JSON converts to centimetres):
//! - deviation: distance of a sample to the nearest point of the line; statistics over the
//!   samples that are not glitches;
//! - on/off track: deviation at most the tolerance (with hysteresis and a minimum episode
//!   length, see `episodes`); time on and off track split each sample step by the states at
//!   its ends (half each when they differ);
//! - accumulated error: `∫ deviation dt` over the run, m·s. A time integral, because the
//!   path length of a localised trace is inflated by its jitter (by ~35% on the real e-Yantra
//!   traces) and a path integral would mostly measure noise;
//! - covered and skipped (see `coverage`): a sample covers the route point it is matched to
//!   while it lies within the following corridor; the covered length grows with the best
//!   progress reached in order, at most at `max_speed`. Skipped is what the best progress
//!   gains otherwise: coming back into the corridor farther along than it left (the
//!   crossings interpolated to the corridor's edge), faster than `max_speed` (a gap, a jump
//!   of the match), or ending outside the corridor farther along;
//! - start zone and finish zone: the robot stands on the start bar with its marker up to
//!   `start_zone` along the route, and stops with it up to `finish_zone` before the finish
//!   node; both zones count as covered for a run that starts in the zone and finishes;
//! - completion: covered / route length; finished: best progress within `finish_zone` of the
//!   end; time: from the start line (progress = `start_zone`) to the finish line (progress =
//!   length - `finish_zone`), crossed by the farthest progress of any matched sample, on or
//!   off the line; to the last sample for a run that did not finish.

use nalgebra::Point2;
use serde::Serialize;

use crate::config::EvaluateConfig;
use crate::coverage::{CoverInput, Skip, SkipKind, cover};
use crate::episodes::{Episode, EpisodeInput, collect, states};
use crate::matching::Matched;
use crate::trace::Gap;

/// Metrics of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Samples in the trace.
    pub samples: usize,
    /// Samples left out as localisation glitches.
    pub glitches: usize,
    /// Samples farther than the match radius from every branch.
    pub lost_samples: usize,
    /// On-track tolerance used, metres.
    pub tolerance_m: f64,
    /// Mean deviation, metres.
    pub mean_deviation_m: f64,
    /// Root mean square deviation, metres.
    pub rms_deviation_m: f64,
    /// 95th percentile of the deviation, metres.
    pub p95_deviation_m: f64,
    /// Largest deviation, metres.
    pub max_deviation_m: f64,
    /// Time on the line, seconds.
    pub on_track_s: f64,
    /// Time off the line, seconds.
    pub off_track_s: f64,
    /// Off-track episodes.
    pub episodes: usize,
    /// Excursions shorter than the minimum episode length (counted as on track).
    pub brief_excursions: usize,
    /// `∫ deviation dt`, m·s.
    pub accumulated_error_m_s: f64,
    /// Sum of the episodes' areas, m².
    pub off_track_area_m2: f64,
    /// Half-width of the following corridor used for coverage, metres.
    pub corridor_m: f64,
    /// Route length skipped, metres: the robot got past it without covering it.
    pub skipped_m: f64,
    /// Of which gained too fast to be driven (gaps, jumps of the match), metres.
    pub skipped_in_jumps_m: f64,
    /// Length of the required route, metres.
    pub route_length_m: f64,
    /// Route length covered on the line, metres.
    pub covered_m: f64,
    /// covered / route length, 0..1.
    pub completion: f64,
    /// Best progress reached / route length, 0..1.
    pub max_progress: f64,
    /// The run reached the finish zone.
    pub finished: bool,
    /// The run began on the line, within the start zone.
    pub start_valid: bool,
    /// Why the start is not valid.
    pub start_note: Option<String>,
    /// Route progress of the first sample on the line, metres.
    pub start_progress_m: Option<f64>,
    /// When the run crossed the start line, seconds (trace clock).
    pub start_time_s: f64,
    /// When it crossed the finish line, seconds.
    pub finish_time_s: Option<f64>,
    /// Start line to finish line (or to the last sample when not finished), seconds.
    pub time_s: f64,
    /// First to last sample, seconds.
    pub trace_duration_s: f64,
    /// Gaps (steps longer than the gap threshold).
    pub gaps: usize,
    /// Time in gaps, seconds.
    pub gap_time_s: f64,
    /// Frames missing from the trace (all steps, not only gaps).
    pub missing_frames: i64,
    /// The trace's own localisation noise (robust, one coordinate), metres.
    pub jitter_m: Option<f64>,
}

/// What the metrics are computed from.
pub(crate) struct RunInput<'a> {
    pub t: &'a [f64],
    pub p: &'a [Point2<f64>],
    pub frames: &'a [i64],
    pub ignore: &'a [bool],
    pub matched: &'a [Option<Matched>],
    pub dev: &'a [f64],
    pub gaps: &'a [Gap],
    /// Where the start node is.
    pub start_point: Point2<f64>,
    /// The trace's jitter.
    pub jitter_m: Option<f64>,
}

/// Per-sample results of the accounting.
pub(crate) struct RunAccount {
    pub metrics: RunMetrics,
    pub episodes: Vec<Episode>,
    pub skips: Vec<Skip>,
    pub on: Vec<bool>,
}

pub(crate) fn account(
    inp: &RunInput,
    tol: f64,
    corridor: f64,
    cfg: &EvaluateConfig,
    route_len: f64,
) -> RunAccount {
    let n = inp.t.len();
    let valid: Vec<usize> = (0..n).filter(|&k| !inp.ignore[k]).collect();
    let (on, brief) = states(
        &valid,
        inp.dev,
        inp.t,
        tol,
        cfg.hysteresis_m.min(tol),
        cfg.min_episode_s,
    );
    let prog = |k: usize| inp.matched[k].and_then(|m| m.progress);
    let c = &cfg.course;
    let rejoin_tol = tol - cfg.hysteresis_m.min(tol);

    // Deviation statistics.
    let mut devs: Vec<f64> = valid.iter().map(|&k| inp.dev[k]).collect();
    let nv = devs.len().max(1) as f64;
    let mean = devs.iter().sum::<f64>() / nv;
    let rms = (devs.iter().map(|d| d * d).sum::<f64>() / nv).sqrt();
    devs.sort_unstable_by(f64::total_cmp);
    let pct = |q: f64| {
        if devs.is_empty() {
            0.0
        } else {
            devs[((devs.len() - 1) as f64 * q).round() as usize]
        }
    };

    // Start: the first sample must be on the line, within the start zone.
    let first_on = valid.iter().copied().find(|&k| on[k]);
    let start_progress = first_on.and_then(prog);
    let mut start_note = None;
    let mut best: Option<f64> = None;
    let mut covered = 0.0;
    match (first_on, start_progress) {
        (Some(k), Some(p0)) => {
            // Before its first sample on the line the robot may only wait near the start
            // (the e-Yantra start bar is wider than the line).
            let near_start = |j: usize| (inp.p[j] - inp.start_point).norm() <= c.start_zone_m + tol;
            if let Some(&j) = valid
                .iter()
                .take_while(|&&j| j < k)
                .find(|&&j| !near_start(j))
            {
                start_note = Some(format!(
                    "the run begins off the line, away from the start (sample at {:.2} s is {:.1} cm from the start node)",
                    inp.t[j],
                    (inp.p[j] - inp.start_point).norm() * 100.0
                ));
            } else if p0 > c.start_zone_m {
                start_note = Some(format!(
                    "the run begins {:.1} cm along the route, beyond the {:.1} cm start zone",
                    p0 * 100.0,
                    c.start_zone_m * 100.0
                ));
            }
            if start_note.is_none() {
                covered = p0;
            }
            best = Some(p0);
        }
        _ => start_note = Some("the run never is on the line".into()),
    }
    let start_valid = start_note.is_none();

    // Off-track episodes (the tolerance) and coverage (the corridor) are separate walks:
    // a robot may be off the line without skipping any of it.
    let progress: Vec<Option<f64>> = (0..n).map(prog).collect();
    let mut episodes = collect(&EpisodeInput {
        valid: &valid,
        on: &on,
        t: inp.t,
        p: inp.p,
        dev: inp.dev,
        progress: &progress,
        tol,
        rejoin: rejoin_tol,
    });
    let distance: Vec<f64> = (0..n)
        .map(|k| inp.matched[k].map_or(f64::INFINITY, |m| m.distance))
        .collect();
    let mut skips = Vec::new();
    if let (Some(k0), Some(p0)) = (first_on, best) {
        let first = valid
            .iter()
            .position(|&k| k == k0)
            .expect("first_on is valid");
        let cov = cover(
            &CoverInput {
                valid: &valid,
                t: inp.t,
                progress: &progress,
                distance: &distance,
                corridor,
                max_speed: c.max_speed_m_s,
            },
            first,
            p0,
        );
        covered += cov.covered;
        best = cov.best;
        skips = cov.skips;
    }
    // Each skip belongs to the episode it happened in (the one that overlaps it most).
    for sk in skips.iter().filter(|s| s.kind != SkipKind::Jump) {
        let overlap = |e: &Episode| sk.rejoin_s.min(e.end_s) - sk.leave_s.max(e.start_s);
        if let Some(e) = episodes
            .iter_mut()
            .filter(|e| overlap(e) >= 0.0)
            .max_by(|a, b| overlap(a).total_cmp(&overlap(b)))
        {
            e.skipped_m += sk.length_m();
        }
    }
    let jump_skip: f64 = skips
        .iter()
        .filter(|s| s.kind == SkipKind::Jump)
        .map(Skip::length_m)
        .fold(0.0, |a, b| a + b);

    // Time on and off the line, the accumulated error, and the clock.
    let (mut on_s, mut off_s, mut acc) = (0.0, 0.0, 0.0);
    let mut t_start: Option<f64> = None;
    let mut reach: Option<f64> = start_progress;
    let mut t_finish: Option<f64> = None;
    let start_line = c.start_zone_m.min(route_len);
    let finish_line = (route_len - c.finish_zone_m).max(0.0);
    if !start_valid {
        t_start = Some(inp.t[valid[0]]);
    } else if reach.is_some_and(|b| b >= start_line) {
        t_start = first_on.map(|k| inp.t[k]);
    }
    if let (Some(b), Some(k)) = (reach, first_on)
        && b >= finish_line
    {
        t_finish = Some(inp.t[k]);
    }
    for w in valid.windows(2) {
        let (i, k) = (w[0], w[1]);
        let dt = inp.t[k] - inp.t[i];
        acc += 0.5 * (inp.dev[i] + inp.dev[k]) * dt;
        match (on[i], on[k]) {
            (true, true) => on_s += dt,
            (false, false) => off_s += dt,
            _ => {
                on_s += dt / 2.0;
                off_s += dt / 2.0;
            }
        }
        // The clock follows the farthest progress of any matched sample, on or off the line
        // (a robot that reaches the finish beside the line has reached it).
        let r0 = reach;
        if let Some(p) = prog(k) {
            reach = Some(reach.map_or(p, |r: f64| r.max(p)));
        }
        if let (Some(b0), Some(b1)) = (r0.or(reach), reach) {
            if t_start.is_none() && b1 >= start_line {
                t_start = Some(crossing(b0, b1, inp.t[i], inp.t[k], start_line));
            }
            if t_finish.is_none() && b1 >= finish_line {
                t_finish = Some(crossing(b0, b1, inp.t[i], inp.t[k], finish_line));
            }
        }
    }
    let best_final = best.unwrap_or(0.0);
    let finished = best.is_some() && best_final >= finish_line;
    if finished && start_valid {
        // The finish zone, which the robot's body covers.
        covered += (route_len - best_final).max(0.0);
    }
    let t_first = inp.t[valid[0]];
    let t_last = inp.t[*valid.last().expect("2+ samples")];
    let t0 = t_start.unwrap_or(t_first);
    let time_s = match (finished, t_finish) {
        (true, Some(tf)) => tf - t0,
        _ => t_last - t0,
    };
    let skipped_all = skips.iter().map(Skip::length_m).fold(0.0, |a, b| a + b);
    let missing_frames = inp
        .frames
        .windows(2)
        .map(|w| (w[1] - w[0] - 1).max(0))
        .sum();
    let metrics = RunMetrics {
        samples: n,
        glitches: n - valid.len(),
        lost_samples: valid.iter().filter(|&&k| inp.matched[k].is_none()).count(),
        tolerance_m: tol,
        mean_deviation_m: mean,
        rms_deviation_m: rms,
        p95_deviation_m: pct(0.95),
        max_deviation_m: pct(1.0),
        on_track_s: on_s,
        off_track_s: off_s,
        episodes: episodes.len(),
        brief_excursions: brief,
        accumulated_error_m_s: acc,
        off_track_area_m2: episodes.iter().map(|e| e.area_m2).sum(),
        corridor_m: corridor,
        skipped_m: skipped_all,
        skipped_in_jumps_m: jump_skip,
        route_length_m: route_len,
        covered_m: covered.min(route_len),
        completion: if route_len > 0.0 {
            (covered / route_len).min(1.0)
        } else {
            0.0
        },
        max_progress: if route_len > 0.0 {
            best_final / route_len
        } else {
            0.0
        },
        finished,
        start_valid,
        start_note,
        start_progress_m: start_progress,
        start_time_s: t0,
        finish_time_s: if finished { t_finish } else { None },
        time_s,
        trace_duration_s: t_last - t_first,
        gaps: inp.gaps.len(),
        gap_time_s: inp.gaps.iter().map(|g| g.end_s - g.start_s).sum(),
        missing_frames,
        jitter_m: inp.jitter_m,
    };
    RunAccount {
        metrics,
        episodes,
        skips,
        on,
    }
}

/// Time at which the best progress, going from `b0` at `t0` to `b1` at `t1`, passes `line`.
fn crossing(b0: f64, b1: f64, t0: f64, t1: f64, line: f64) -> f64 {
    let f = if b1 > b0 {
        ((line - b0) / (b1 - b0)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    t0 + f * (t1 - t0)
}
