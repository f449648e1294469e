//! Synthetic runs with known answers: a robot driving the route at constant speed, with
//! localisation noise, lateral excursions of known shape, a shortcut, or a stop part-way.
//! Deterministic (seeded); used by the tests, the benchmark and anyone checking a judge.

use nalgebra::{Point2, Vector2};
use tagtrail_geometry::Rng;

use crate::EvaluateError;
use crate::graph::{TrackGraph, cumulative};
use crate::route::Route;
use crate::trace::{Sample, Trace};

/// A lateral excursion `height · sin²(π (u - start) / length)` to the left of the route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bump {
    /// Route progress where it begins, metres.
    pub start_m: f64,
    /// Length along the route, metres.
    pub length_m: f64,
    /// Largest offset, metres (negative = to the right).
    pub height_m: f64,
}

/// A stretch ridden parallel to the route at a constant lateral offset (left positive),
/// eased in and out over `ramp_m` by a half cosine (`offset · (1 - cos)/2`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ride {
    /// Route progress where the ramp in begins, metres.
    pub start_m: f64,
    /// Length along the route, ramps included, metres.
    pub length_m: f64,
    /// Lateral offset on the plateau, metres (negative = to the right).
    pub offset_m: f64,
    /// Length of each ramp, metres.
    pub ramp_m: f64,
}

impl Ride {
    fn offset(&self, u: f64) -> f64 {
        let (a, b) = (self.start_m, self.start_m + self.length_m);
        if u <= a || u >= b {
            return 0.0;
        }
        let r = self.ramp_m.max(1e-9);
        let x = ((u - a).min(b - u) / r).min(1.0);
        self.offset_m * 0.5 * (1.0 - (std::f64::consts::PI * x).cos())
    }
}

/// How the synthetic robot drives.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthRun {
    /// Speed along its path, m/s.
    pub speed_m_s: f64,
    /// Frames per second.
    pub fps: f64,
    /// Standard deviation of the localisation noise on each coordinate, metres.
    pub noise_m: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// It stops at this fraction of the route (1 = the finish node).
    pub stop_at: f64,
    /// Lateral excursions.
    pub bumps: Vec<Bump>,
    /// Stretches ridden parallel to the route.
    pub rides: Vec<Ride>,
    /// A straight cut from one route progress to another, metres.
    pub shortcut: Option<(f64, f64)>,
    /// It starts this far along the route, metres.
    pub start_m: f64,
}

impl Default for SynthRun {
    fn default() -> Self {
        SynthRun {
            speed_m_s: 0.12,
            fps: 25.0,
            noise_m: 0.0,
            seed: 1,
            stop_at: 1.0,
            bumps: vec![],
            rides: vec![],
            shortcut: None,
            start_m: 0.0,
        }
    }
}

/// The route (one shortest way from start to finish) as one polyline.
pub fn route_polyline(graph: &TrackGraph, route: &Route) -> Vec<Point2<f64>> {
    let mut out: Vec<Point2<f64>> = Vec::new();
    for (b, fwd) in route.shortest_way(graph) {
        let pts = &graph.branches()[b].points;
        let iter: Box<dyn Iterator<Item = &Point2<f64>>> = if fwd {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for p in iter {
            if out.last().is_none_or(|q| (q - p).norm() > 1e-12) {
                out.push(*p);
            }
        }
    }
    out
}

/// A polyline with arc lengths, for sampling.
struct Path {
    pts: Vec<Point2<f64>>,
    cum: Vec<f64>,
}

impl Path {
    fn new(pts: Vec<Point2<f64>>) -> Self {
        let cum = cumulative(&pts);
        Path { pts, cum }
    }
    fn len(&self) -> f64 {
        *self.cum.last().unwrap_or(&0.0)
    }
    fn at(&self, s: f64) -> (Point2<f64>, Vector2<f64>) {
        let s = s.clamp(0.0, self.len());
        let i = match self.cum.binary_search_by(|c| c.total_cmp(&s)) {
            Ok(i) => i.min(self.pts.len() - 2),
            Err(i) => i.saturating_sub(1).min(self.pts.len() - 2),
        };
        let d = self.pts[i + 1] - self.pts[i];
        let l = d.norm();
        let t = if l > 0.0 { (s - self.cum[i]) / l } else { 0.0 };
        (
            self.pts[i] + d * t,
            if l > 0.0 { d / l } else { Vector2::x() },
        )
    }
}

/// The synthetic trace of `run` on `graph`'s route.
pub fn synth_trace(
    graph: &TrackGraph,
    route: &Route,
    run: &SynthRun,
) -> Result<Trace, EvaluateError> {
    let line = Path::new(route_polyline(graph, route));
    let end = line.len() * run.stop_at.clamp(0.0, 1.0);
    // 1. The driven path, densely: the route's own vertices (so corners are driven exactly)
    // with points every 2 mm between them, offset by the bumps; the shortcut as a chord.
    let step = 0.002;
    let mut driven: Vec<Point2<f64>> = Vec::new();
    let mut push = |p: Point2<f64>| {
        if driven.last().is_none_or(|q| (q - p).norm() > 1e-12) {
            driven.push(p);
        }
    };
    let offset = |u: f64| -> f64 {
        run.bumps
            .iter()
            .filter(|bp| u > bp.start_m && u < bp.start_m + bp.length_m)
            .map(|bp| {
                bp.height_m
                    * (std::f64::consts::PI * (u - bp.start_m) / bp.length_m)
                        .sin()
                        .powi(2)
            })
            .sum::<f64>()
            + run.rides.iter().map(|r| r.offset(u)).sum::<f64>()
    };
    let in_cut = |u: f64| run.shortcut.is_some_and(|(a, b)| u > a && u < b);
    let mut cut_done = false;
    for i in 0..line.pts.len().saturating_sub(1) {
        let (u0, u1) = (line.cum[i], line.cum[i + 1]);
        if u1 <= run.start_m || u0 >= end {
            continue;
        }
        let (a, b) = (line.pts[i], line.pts[i + 1]);
        let tan = (b - a) / (u1 - u0);
        let normal = Vector2::new(-tan.y, tan.x);
        let (lo, hi) = (u0.max(run.start_m), u1.min(end));
        let n = ((hi - lo) / step).ceil().max(1.0) as usize;
        for j in 0..=n {
            let u = lo + (hi - lo) * j as f64 / n as f64;
            if in_cut(u) {
                if !cut_done {
                    let (ca, cb) = run.shortcut.expect("in a cut");
                    let (pa, _) = line.at(ca);
                    let (pb, _) = line.at(cb.min(end));
                    let m = ((pb - pa).norm() / step).ceil().max(1.0) as usize;
                    for k in 0..=m {
                        push(pa + (pb - pa) * (k as f64 / m as f64));
                    }
                    cut_done = true;
                }
                continue;
            }
            push(a + tan * (u - u0) + normal * offset(u));
        }
    }
    if driven.len() < 2 {
        return Err(EvaluateError::TooFewSamples {
            count: driven.len(),
            min: 2,
        });
    }
    let path = Path::new(driven);
    // 2. Samples at constant speed, with noise.
    let mut rng = Rng::new(run.seed);
    let ds = run.speed_m_s / run.fps;
    let n = (path.len() / ds).floor() as usize + 1;
    let samples = (0..n)
        .map(|k| {
            let (p, tan) = path.at(k as f64 * ds);
            let noise = Vector2::new(rng.normal(), rng.normal()) * run.noise_m;
            Sample {
                frame: k as i64,
                t: k as f64 / run.fps,
                p: p + noise,
                heading: tan.y.atan2(tan.x),
            }
        })
        .collect();
    Trace::new(samples)
}
