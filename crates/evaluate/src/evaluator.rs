//! The evaluation of one run, as steps: check the trace, find its glitches and gaps,
//! estimate (and, if asked, apply) the registration, match it to the track, account.

use nalgebra::Point2;
use serde::Serialize;

use crate::EvaluateError;
use crate::config::EvaluateConfig;
use crate::coverage::Skip;
use crate::episodes::Episode;
use crate::graph::TrackGraph;
use crate::index::SegmentIndex;
use crate::matching::{Matched, match_positions};
use crate::metrics::{RunInput, RunMetrics, account};
use crate::register::{RegistrationFit, fit_similarity};
use crate::route::Route;
use crate::trace::{Gap, Trace};

/// Everything known about one sample after the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SampleResult {
    /// Time, seconds.
    pub t: f64,
    /// Position evaluated (registered when registration was applied), metres.
    pub p: [f64; 2],
    /// Distance to the nearest point of the line, metres.
    pub deviation: f64,
    /// On the line.
    pub on_track: bool,
    /// Left out as a localisation glitch.
    pub glitch: bool,
    /// Route progress of the matched point, metres.
    pub progress: Option<f64>,
    /// Branch index of the matched point.
    pub branch: Option<usize>,
}

/// The evaluation of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunResult {
    /// The numbers.
    pub metrics: RunMetrics,
    /// Off-track episodes, in order.
    pub episodes: Vec<Episode>,
    /// Skipped stretches of the route, in order.
    pub skips: Vec<Skip>,
    /// Gaps in the trace.
    pub gaps: Vec<Gap>,
    /// The registration estimate (when estimated).
    pub registration: Option<RegistrationFit>,
    /// Whether the registration was applied to the trace before matching.
    pub registered: bool,
    /// Per-sample results, in trace order.
    pub samples: Vec<SampleResult>,
    /// Things the judge should know about this run (the registration is reported by its
    /// own `warn` flag).
    pub warnings: Vec<String>,
}

/// Evaluates runs on one track; build once, evaluate many (it is `Sync`).
#[derive(Debug, Clone)]
pub struct Evaluator {
    graph: TrackGraph,
    index: SegmentIndex,
    route: Route,
    cfg: EvaluateConfig,
    /// `cfg` as the accounting applies it (the start zone follows the reference point).
    acc_cfg: EvaluateConfig,
    tolerance: f64,
    corridor: f64,
}

impl Evaluator {
    /// Prepares the track for `cfg` (validated here).
    pub fn new(graph: TrackGraph, cfg: EvaluateConfig) -> Result<Self, EvaluateError> {
        cfg.validate()?;
        let tolerance = cfg.tolerance(graph.width());
        if tolerance >= cfg.matching.radius_m {
            return Err(EvaluateError::InvalidConfig {
                name: "matching.radius_m",
                expected: format!("larger than the on-track tolerance ({tolerance} m)"),
                value: cfg.matching.radius_m.to_string(),
            });
        }
        let corridor = cfg.corridor(graph.width());
        if corridor >= cfg.matching.radius_m {
            return Err(EvaluateError::InvalidConfig {
                name: "corridor_m",
                expected: format!(
                    "smaller than the match radius ({} m)",
                    cfg.matching.radius_m
                ),
                value: corridor.to_string(),
            });
        }
        let index = SegmentIndex::new(&graph, cfg.matching.radius_m);
        let route = Route::new(&graph);
        // The start zone is where the marker stands at the start; a reference point ahead of
        // the marker stands that much farther along.
        let mut acc_cfg = cfg.clone();
        acc_cfg.course.start_zone_m += cfg.trace.reference_offset_m[0].max(0.0);
        Ok(Evaluator {
            graph,
            index,
            route,
            cfg,
            acc_cfg,
            tolerance,
            corridor,
        })
    }

    /// The track graph.
    pub fn graph(&self) -> &TrackGraph {
        &self.graph
    }

    /// The route.
    pub fn route(&self) -> &Route {
        &self.route
    }

    /// The configuration.
    pub fn config(&self) -> &EvaluateConfig {
        &self.cfg
    }

    /// The on-track tolerance, metres.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// Half-width of the following corridor, metres.
    pub fn corridor(&self) -> f64 {
        self.corridor
    }

    /// The nearest-point index.
    pub fn index(&self) -> &SegmentIndex {
        &self.index
    }

    /// Evaluates one run.
    pub fn evaluate(&self, trace: &Trace) -> Result<RunResult, EvaluateError> {
        let cfg = &self.cfg;
        let mut warnings = Vec::new();
        let jitter = trace.jitter();
        let offset = cfg.trace.reference_offset_m;
        let shifted;
        let trace = if offset != [0.0, 0.0] {
            let (repaired, flips) = trace.with_heading_flips_repaired(0.5);
            if flips > 0 {
                warnings.push(format!(
                    "{flips} heading(s) read about 180° off (the marker's orientation flipped) turned back before placing the reference point"
                ));
            }
            shifted = repaired.with_reference_offset(offset);
            &shifted
        } else {
            trace
        };
        // 1. Units and frame: the bulk of the trace must lie near the line.
        let (lo, hi) = self.graph.bounds();
        trace.check_frame(&self.index, (hi - lo).amax(), cfg.matching.radius_m)?;
        // 2. Glitches and gaps.
        let glitch = trace.spikes(&cfg.trace);
        let n_glitch = glitch.iter().filter(|g| **g).count();
        if n_glitch > 0 {
            warnings.push(format!(
                "{n_glitch} sample(s) jump more than {:.0} cm and straight back: left out as localisation glitches",
                cfg.trace.spike_m * 100.0
            ));
        }
        let gaps = trace.gaps(&cfg.trace);
        // 3. Registration.
        let raw: Vec<Point2<f64>> = trace.samples().iter().map(|s| s.p).collect();
        let registration = if cfg.registration.estimate || cfg.registration.apply {
            fit_similarity(&self.graph, &self.index, &raw, &glitch, &cfg.registration)
        } else {
            None
        };
        let mut registered = false;
        let positions: Vec<Point2<f64>> = match (&registration, cfg.registration.apply) {
            (Some(fit), true) => {
                registered = true;
                raw.iter().map(|p| fit.transform.apply(*p)).collect()
            }
            _ => raw,
        };
        if cfg.registration.apply && registration.is_none() {
            warnings
                .push("too few samples near the line to register the trace: not corrected".into());
        }
        // 4. Matching.
        let (matched, nearest): (Vec<Option<Matched>>, Vec<f64>) = match_positions(
            &self.graph,
            &self.index,
            &self.route,
            &positions,
            &glitch,
            &cfg.matching,
        );
        // The deviation is to the nearest point of the line (continuity may have matched
        // another branch); beyond the search radius it takes a full scan.
        let dev: Vec<f64> = positions
            .iter()
            .zip(&nearest)
            .map(|(p, d)| {
                if d.is_finite() {
                    *d
                } else {
                    self.index.nearest(*p).distance
                }
            })
            .collect();
        // 5. Accounting.
        let t: Vec<f64> = trace.samples().iter().map(|s| s.t).collect();
        let frames: Vec<i64> = trace.samples().iter().map(|s| s.frame).collect();
        let acc = account(
            &RunInput {
                t: &t,
                p: &positions,
                frames: &frames,
                ignore: &glitch,
                matched: &matched,
                dev: &dev,
                gaps: &gaps,
                start_point: self.graph.nodes()[self.graph.start()].position,
                jitter_m: jitter,
            },
            self.tolerance,
            self.corridor,
            &self.acc_cfg,
            self.route.length(),
        );
        if let Some(n) = &acc.metrics.start_note {
            warnings.push(format!("start not valid: {n}"));
        }
        if acc.metrics.lost_samples > 0 {
            warnings.push(format!(
                "{} sample(s) farther than {:.0} cm from every branch",
                acc.metrics.lost_samples,
                cfg.matching.radius_m * 100.0
            ));
        }
        let samples = (0..t.len())
            .map(|k| SampleResult {
                t: t[k],
                p: [positions[k].x, positions[k].y],
                deviation: dev[k],
                on_track: acc.on[k],
                glitch: glitch[k],
                progress: matched[k].and_then(|m| m.progress),
                branch: matched[k].map(|m| m.branch),
            })
            .collect();
        let mut skips = acc.skips;
        for sk in &mut skips {
            if let (Some(a), Some(b)) = (matched[sk.leave_sample], matched[sk.rejoin_sample]) {
                // From the last sample inside to the first back inside, trimmed to the
                // skipped progress (along the route, progress grows with arc length).
                let path = self.graph.path_between(a.branch, a.s, b.branch, b.s);
                let head = a.progress.map_or(0.0, |p| (sk.from_m - p).max(0.0));
                let tail = b.progress.map_or(0.0, |p| (p - sk.to_m).max(0.0));
                sk.track = trim(&path, head, tail).iter().map(|p| [p.x, p.y]).collect();
            }
        }
        Ok(RunResult {
            metrics: acc.metrics,
            episodes: acc.episodes,
            skips,
            gaps,
            registration,
            registered,
            samples,
            warnings,
        })
    }
}

/// The polyline without its first `head` and last `tail` metres (a single point when
/// nothing is left).
fn trim(pts: &[Point2<f64>], head: f64, tail: f64) -> Vec<Point2<f64>> {
    let cum = crate::graph::cumulative(pts);
    let Some(&len) = cum.last() else {
        return Vec::new();
    };
    let (a, b) = (head.min(len), (len - tail).max(head.min(len)));
    let at = |s: f64| {
        let i = cum.partition_point(|&c| c <= s).clamp(1, pts.len() - 1);
        let l = cum[i] - cum[i - 1];
        let f = if l > 0.0 { (s - cum[i - 1]) / l } else { 0.0 };
        pts[i - 1] + (pts[i] - pts[i - 1]) * f.clamp(0.0, 1.0)
    };
    let mut out = vec![at(a)];
    out.extend(
        pts.iter()
            .zip(&cum)
            .filter(|(_, c)| **c > a && **c < b)
            .map(|(p, _)| *p),
    );
    out.push(at(b));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trim_cuts_both_ends_by_arc_length() {
        let pts = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
        ];
        let t = trim(&pts, 0.5, 0.25);
        assert_eq!(t.len(), 3);
        assert!((t[0] - Point2::new(0.5, 0.0)).norm() < 1e-12);
        assert!((t[2] - Point2::new(1.0, 0.75)).norm() < 1e-12);
        let t = trim(&pts, 1.5, 1.5);
        assert!((t[0] - t[t.len() - 1]).norm() < 1e-12);
    }
}
