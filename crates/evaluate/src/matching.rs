//! Map matching: which point of the track each sample belongs to.
//!
//! A hidden Markov model over candidate points (every local minimum of the distance on each
//! branch within the search radius), decoded by Viterbi (Newson & Krumm, 2009):
//! - emission cost `(d / sigma)^2 / 2` for a candidate at distance `d` from the sample;
//! - transition cost `|g - delta| / beta`, where `g` is the distance along the track between
//!   the two candidates and `delta` the distance between the two samples, so the match moves
//!   along the graph as the robot moves, and jumps to a parallel line or across a junction
//!   cost what they should; plus `backward_weight * max(0, progress lost) / beta`, so where
//!   two branches are equally near the match keeps going forward along the route.
//!
//! A sample with no candidate (farther than the radius from every branch) is lost: it breaks
//! the chain, and the next chain starts with a prior that prefers progress not below the
//! progress where the last one ended.

use nalgebra::Point2;

use crate::config::MatchConfig;
use crate::graph::TrackGraph;
use crate::index::{Candidate, SegmentIndex};
use crate::route::Route;

/// The point of the track a sample is matched to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Matched {
    /// Branch index.
    pub branch: usize,
    /// Arc length along the branch, metres.
    pub s: f64,
    /// The point, metres.
    pub point: Point2<f64>,
    /// Distance from the sample, metres.
    pub distance: f64,
    /// Progress along the route, metres (`None` where the finish cannot be reached).
    pub progress: Option<f64>,
}

/// The matches, and per sample the distance to its nearest candidate (infinite for ignored
/// and lost samples), which is the distance to the nearest point of the whole track.
pub type Matches = (Vec<Option<Matched>>, Vec<f64>);

/// Matches `positions` to the track; samples with `ignore[i]` (glitches) are left out and
/// get `None`, as do lost samples.
pub fn match_positions(
    graph: &TrackGraph,
    index: &SegmentIndex,
    route: &Route,
    positions: &[Point2<f64>],
    ignore: &[bool],
    cfg: &MatchConfig,
) -> Matches {
    let n = positions.len();
    let mut nearest = vec![f64::INFINITY; n];
    let mut cands: Vec<Candidate> = Vec::with_capacity(n * 2);
    let mut prog: Vec<f64> = Vec::with_capacity(n * 2);
    let mut offs: Vec<usize> = Vec::with_capacity(n + 1);
    let mut cost: Vec<f64> = Vec::with_capacity(n * 2);
    let mut back: Vec<u16> = Vec::with_capacity(n * 2);
    // Previous sample of the chain, per sample.
    let mut link: Vec<Option<usize>> = vec![None; n];
    let mut chain_ends: Vec<usize> = Vec::new();
    let mut buf = Vec::new();
    let mut last: Option<usize> = None; // last sample with candidates in the current chain
    let mut resume_progress: Option<f64> = None;
    let inv_beta = 1.0 / cfg.beta_m;
    let inv_sigma2 = 0.5 / (cfg.sigma_m * cfg.sigma_m);
    offs.push(0);
    for k in 0..n {
        if ignore.get(k).copied().unwrap_or(false) {
            offs.push(cands.len());
            continue;
        }
        index.candidates(positions[k], cfg.max_candidates, &mut buf);
        if buf.is_empty() {
            // Lost: the chain ends at the last sample that had candidates.
            if let Some(l) = last.take() {
                chain_ends.push(l);
                resume_progress = best_progress(&prog, &cost, offs[l], offs[l + 1]);
            }
            offs.push(cands.len());
            continue;
        }
        nearest[k] = buf[0].distance;
        let base = cands.len();
        for c in &buf {
            cands.push(*c);
            prog.push(
                route
                    .progress(graph, c.branch, c.s)
                    .unwrap_or(f64::NEG_INFINITY),
            );
        }
        offs.push(cands.len());
        match last {
            None => {
                for j in base..cands.len() {
                    let mut c = cands[j].distance.powi(2) * inv_sigma2;
                    if let Some(r) = resume_progress
                        && prog[j].is_finite()
                    {
                        // Restarting after a lost stretch: prefer not to have gone back.
                        c += cfg.backward_weight * (r - prog[j]).max(0.0) * inv_beta;
                    }
                    cost.push(c);
                    back.push(u16::MAX);
                }
            }
            Some(l) => {
                link[k] = Some(l);
                let delta = (positions[k] - positions[l]).norm();
                for j in base..cands.len() {
                    let cj = &cands[j];
                    let mut best = f64::INFINITY;
                    let mut arg = 0u16;
                    for i in offs[l]..offs[l + 1] {
                        let ci = &cands[i];
                        let g = graph.distance_between(ci.branch, ci.s, cj.branch, cj.s);
                        let mut t = (g - delta).abs() * inv_beta;
                        if prog[i].is_finite() && prog[j].is_finite() {
                            t += cfg.backward_weight * (prog[i] - prog[j]).max(0.0) * inv_beta;
                        }
                        let c = cost[i] + t;
                        if c < best {
                            best = c;
                            arg = (i - offs[l]) as u16;
                        }
                    }
                    cost.push(best + cj.distance.powi(2) * inv_sigma2);
                    back.push(arg);
                }
            }
        }
        last = Some(k);
    }
    if let Some(l) = last {
        chain_ends.push(l);
    }
    let mut out: Vec<Option<Matched>> = vec![None; n];
    for end in chain_ends {
        let (a, b) = (offs[end], offs[end + 1]);
        let mut j = (a..b)
            .min_by(|&x, &y| cost[x].total_cmp(&cost[y]))
            .expect("a chain end has candidates");
        let mut k = end;
        loop {
            let c = &cands[j];
            out[k] = Some(Matched {
                branch: c.branch,
                s: c.s,
                point: c.point,
                distance: c.distance,
                progress: prog[j].is_finite().then_some(prog[j]),
            });
            match (link[k], back[j]) {
                (Some(prev), bp) if bp != u16::MAX => {
                    j = offs[prev] + bp as usize;
                    k = prev;
                }
                _ => break,
            }
        }
    }
    (out, nearest)
}

/// Progress of the cheapest candidate among `a..b`.
fn best_progress(prog: &[f64], cost: &[f64], a: usize, b: usize) -> Option<f64> {
    (a..b)
        .min_by(|&x, &y| cost[x].total_cmp(&cost[y]))
        .map(|j| prog[j])
        .filter(|p| p.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::GraphOptions;
    use crate::graph::tests::line;
    use tagtrail_markers::layout::Track;

    /// Two parallel lines 3 cm apart joined at their right ends (a hairpin): a sample between
    /// them is equally near both, and only continuity tells which one the robot is on.
    #[test]
    fn continuity_resolves_a_hairpin() {
        let t = Track {
            width: 0.01,
            paths: vec![line(
                1,
                2,
                &[[0.0, 0.0], [1.0, 0.0], [1.0, 0.03], [0.0, 0.03]],
            )],
            start: Some(1),
            finish: Some(2),
        };
        let g = TrackGraph::from_track(&t, None, GraphOptions::default()).unwrap();
        let idx = SegmentIndex::new(&g, 0.08);
        let r = Route::new(&g);
        // Outbound along y = 0 with a noisy sample at y = 0.016 (nearer the return line).
        let mut pos: Vec<Point2<f64>> =
            (0..50).map(|i| Point2::new(i as f64 * 0.02, 0.0)).collect();
        pos[25].y = 0.016;
        let (m, _) = match_positions(
            &g,
            &idx,
            &r,
            &pos,
            &vec![false; pos.len()],
            &MatchConfig::default(),
        );
        let s = m[25].unwrap().s;
        assert!(
            (s - 0.5).abs() < 1e-9,
            "matched at s = {s}, the return line is at 1.53"
        );
        // Progress increases monotonically along the outbound line.
        for w in m.windows(2) {
            assert!(w[1].unwrap().progress.unwrap() >= w[0].unwrap().progress.unwrap());
        }
    }
}
