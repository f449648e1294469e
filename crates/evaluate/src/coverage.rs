//! Which part of the route the run drove, in order: covered and skipped track.
//!
//! A sample covers the point of the route it is matched to (its projection) when it lies
//! within the following corridor (a few line widths: a robot whose marker rides 2-3 cm
//! inside a curve, or beside the line, is still following it). The covered length grows
//! with the best route progress reached inside the corridor, at most as fast as the robot
//! can drive (plus, per step, the corridor's width, by which the projection of a point inside
//! it jumps where the line turns). Track is skipped only when the best progress jumps: the robot left the
//! corridor and came back in farther along (a shortcut, a cut corner, a branch left out;
//! measured by the route progress, i.e. along the graph by shortest path), or it gained
//! progress faster than `max_speed` (across a gap in the trace, a jump of the match), or it
//! ended outside the corridor beyond where it left it. Off-track time is a separate matter
//! (the tolerance, see `episodes`): a robot can be off the line without skipping any of it.

use serde::Serialize;

/// A stretch of the route the run did not cover although it got past it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Skip {
    /// Route progress where coverage stopped, metres.
    pub from_m: f64,
    /// Route progress where it resumed (or the farthest reached), metres.
    pub to_m: f64,
    /// Time it left the corridor (or of the step that jumped), seconds.
    pub leave_s: f64,
    /// Time it came back into the corridor, seconds.
    pub rejoin_s: f64,
    /// Last sample inside the corridor before the skip.
    pub leave_sample: usize,
    /// First sample back inside the corridor (or the farthest sample, for a run that ends
    /// outside it).
    pub rejoin_sample: usize,
    /// How: outside the corridor, faster than the robot can drive, or ending outside.
    pub kind: SkipKind,
    /// The skipped track as a polyline (along the graph, from the leave sample's matched
    /// point to the rejoin sample's), metres; filled in by the evaluator.
    pub track: Vec<[f64; 2]>,
}

/// How a stretch of route was skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SkipKind {
    /// Left the corridor and came back in farther along.
    Shortcut,
    /// Progress gained faster than the maximum speed (a gap in the trace, a jump).
    Jump,
    /// The run ended outside the corridor, farther along than where it left.
    EndedOutside,
}

impl Skip {
    /// Skipped length, metres.
    pub fn length_m(&self) -> f64 {
        self.to_m - self.from_m
    }
}

/// Result of the coverage walk.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Coverage {
    /// Route length covered in order after the first sample, metres.
    pub covered: f64,
    /// Best progress reached (covered or skipped), metres.
    pub best: Option<f64>,
    /// The skips, in order.
    pub skips: Vec<Skip>,
}

/// What the walk needs per sample (indexed like the trace).
pub(crate) struct CoverInput<'a> {
    /// Samples taking part (not glitches), in order.
    pub valid: &'a [usize],
    pub t: &'a [f64],
    /// Route progress of the matched point.
    pub progress: &'a [Option<f64>],
    /// Distance to the matched point (infinite when unmatched).
    pub distance: &'a [f64],
    /// Half-width of the corridor, metres.
    pub corridor: f64,
    /// Fastest plausible speed along the route, m/s.
    pub max_speed: f64,
}

/// Walks the samples from `valid[first]`, whose progress `p0` is the starting frontier.
pub(crate) fn cover(inp: &CoverInput, first: usize, p0: f64) -> Coverage {
    let inside = |k: usize| inp.progress[k].is_some() && inp.distance[k] <= inp.corridor;
    let prog = |k: usize| inp.progress[k];
    let mut best = p0;
    let mut covered = 0.0;
    let mut skips: Vec<Skip> = Vec::new();
    // While outside: the last sample inside, and the farthest progress seen since.
    let mut out_since: Option<(usize, f64)> = None;
    let mut out_reach: Option<(usize, f64)> = None;
    let mut gain =
        |to: f64, limit: f64, best: &mut f64, i: usize, k: usize, skips: &mut Vec<Skip>| {
            if to > *best {
                let g = to - *best;
                covered += g.min(limit);
                if g > limit {
                    let from = *best + limit;
                    match skips.last_mut() {
                        Some(s) if s.kind == SkipKind::Jump && s.rejoin_sample == i => {
                            s.to_m = to;
                            s.rejoin_sample = k;
                            s.rejoin_s = inp.t[k];
                        }
                        _ => skips.push(Skip {
                            from_m: from,
                            to_m: to,
                            leave_s: inp.t[i],
                            rejoin_s: inp.t[k],
                            leave_sample: i,
                            rejoin_sample: k,
                            kind: SkipKind::Jump,
                            track: Vec::new(),
                        }),
                    }
                }
                *best = to;
            }
        };
    for w in inp.valid[first..].windows(2) {
        let (i, k) = (w[0], w[1]);
        let dt = inp.t[k] - inp.t[i];
        // The projection of a point inside the corridor jumps by up to the corridor's width
        // where the line turns (inside a corner, beside a junction): allowed once per step.
        let allowed = inp.max_speed * dt + 2.0 * inp.corridor;
        match (inside(i), inside(k)) {
            (true, true) => {
                if let Some(p) = prog(k) {
                    gain(p, allowed, &mut best, i, k, &mut skips);
                }
            }
            (true, false) => {
                // Covered up to where the step crosses the corridor's edge.
                let f = crossing(inp.distance[i], inp.distance[k], inp.corridor);
                if let Some(p) = lerp(prog(i), prog(k), f) {
                    gain(p, allowed, &mut best, i, k, &mut skips);
                }
                out_since = Some((i, inp.t[i] + f * dt));
                out_reach = prog(k).map(|p| (k, p));
            }
            (false, false) => {
                if let (Some(p), Some(_)) = (prog(k), out_since)
                    && out_reach.is_none_or(|(_, r)| p > r)
                {
                    out_reach = Some((k, p));
                }
            }
            (false, true) => {
                let f = crossing(inp.distance[i], inp.distance[k], inp.corridor);
                let join = lerp(prog(i), prog(k), f);
                let t_join = inp.t[i] + f * dt;
                if let Some(j) = join {
                    if j > best {
                        let (leave_sample, leave_s) = out_since.unwrap_or((i, inp.t[i]));
                        skips.push(Skip {
                            from_m: best,
                            to_m: j,
                            leave_s,
                            rejoin_s: t_join,
                            leave_sample,
                            rejoin_sample: k,
                            kind: SkipKind::Shortcut,
                            track: Vec::new(),
                        });
                        best = j;
                    }
                    if let Some(p) = prog(k) {
                        gain(
                            p,
                            inp.max_speed * dt * (1.0 - f) + 2.0 * inp.corridor,
                            &mut best,
                            i,
                            k,
                            &mut skips,
                        );
                    }
                }
                out_since = None;
                out_reach = None;
            }
        }
    }
    if let (Some((leave_sample, leave_s)), Some((far, r))) = (out_since, out_reach)
        && r > best
    {
        skips.push(Skip {
            from_m: best,
            to_m: r,
            leave_s,
            rejoin_s: inp.t[far],
            leave_sample,
            rejoin_sample: far,
            kind: SkipKind::EndedOutside,
            track: Vec::new(),
        });
        best = r;
    }
    Coverage {
        covered,
        best: Some(best),
        skips,
    }
}

/// Fraction along a step from distance `a` to `b` where it crosses `level` (clamped); an
/// unmatched end (infinite distance) puts the crossing at the other end.
pub(crate) fn crossing(a: f64, b: f64, level: f64) -> f64 {
    if !a.is_finite() {
        1.0
    } else if !b.is_finite() {
        0.0
    } else if (b - a).abs() < 1e-15 {
        0.5
    } else {
        ((level - a) / (b - a)).clamp(0.0, 1.0)
    }
}

pub(crate) fn lerp(a: Option<f64>, b: Option<f64>, f: f64) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a + (b - a) * f),
        (Some(a), None) => Some(a),
        (None, b) => b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk(prog: &[f64], dist: &[f64]) -> Coverage {
        let n = prog.len();
        let valid: Vec<usize> = (0..n).collect();
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.1).collect();
        let progress: Vec<Option<f64>> = prog.iter().map(|p| Some(*p)).collect();
        cover(
            &CoverInput {
                valid: &valid,
                t: &t,
                progress: &progress,
                distance: dist,
                corridor: 0.04,
                max_speed: 1.0,
            },
            0,
            prog[0],
        )
    }

    #[test]
    fn parallel_riding_covers_and_a_jump_outside_skips() {
        // Inside the corridor though 3 cm off: all covered.
        let c = walk(&[0.0, 0.05, 0.1, 0.15], &[0.0, 0.03, 0.03, 0.0]);
        assert!((c.covered - 0.15).abs() < 1e-12 && c.skips.is_empty());
        // Leaves at 0.05 (crossing 0.04 halfway to 0.06), comes back at 0.25 (halfway in).
        let c = walk(&[0.0, 0.05, 0.15, 0.25, 0.3], &[0.0, 0.02, 0.06, 0.02, 0.0]);
        let s = &c.skips[0];
        assert_eq!(s.kind, SkipKind::Shortcut);
        assert!(
            (s.from_m - 0.1).abs() < 1e-12 && (s.to_m - 0.2).abs() < 1e-12,
            "{s:?}"
        );
        assert!((c.covered - 0.2).abs() < 1e-12);
        // 50 cm in 0.1 s is faster than 1 m/s (+ 8 cm of corridor): 32 cm of it skipped.
        let c = walk(&[0.0, 0.5, 0.55], &[0.0, 0.0, 0.0]);
        assert_eq!(c.skips[0].kind, SkipKind::Jump);
        assert!(
            (c.skips[0].length_m() - 0.32).abs() < 1e-12,
            "{:?}",
            c.skips
        );
        assert!((c.covered + c.skips[0].length_m() - 0.55).abs() < 1e-12);
    }
}
