//! On and off the line: per-sample state with hysteresis, and the off-track episodes.

use nalgebra::Point2;
use serde::Serialize;

/// A stretch of the run off the line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Episode {
    /// Index of the first off-track sample.
    pub first: usize,
    /// Index of the last off-track sample.
    pub last: usize,
    /// Start, seconds: halfway between the last sample on the line and the first off it.
    pub start_s: f64,
    /// End, seconds: halfway between the last sample off the line and the first back on it
    /// (the last sample's time when the run ends off the line).
    pub end_s: f64,
    /// Largest distance from the line, metres.
    pub max_deviation_m: f64,
    /// Area between the robot's path and the line, `∫ deviation ds` along the path, m².
    pub area_m2: f64,
    /// Route progress where the robot left the line, metres.
    pub leave_progress_m: Option<f64>,
    /// Route progress where it came back, metres (`None` if it never did).
    pub rejoin_progress_m: Option<f64>,
    /// Route length skipped during the episode (the skips of `coverage` that fall in
    /// it), metres; zero when the robot stayed within the following corridor.
    pub skipped_m: f64,
    /// Where it left the line (the last on-track sample, or the first sample).
    pub leave_point: Point2<f64>,
    /// Where it came back (the first sample back on the line, or the last sample).
    pub rejoin_point: Point2<f64>,
}

impl Episode {
    /// Duration, seconds.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

/// On-track state of the samples `valid` (indices into the arrays), with hysteresis: a
/// sample leaves the line above `tol` and comes back at or below `tol - hyst`. Runs off the
/// line shorter than `min_s` are turned back on; returns the state (per sample; samples not in
/// `valid` are `true`) and the number of such brief excursions.
pub(crate) fn states(
    valid: &[usize],
    dev: &[f64],
    t: &[f64],
    tol: f64,
    hyst: f64,
    min_s: f64,
) -> (Vec<bool>, usize) {
    let mut on = vec![true; dev.len()];
    let mut state = true;
    for &k in valid {
        state = if state {
            dev[k] <= tol
        } else {
            dev[k] <= tol - hyst
        };
        on[k] = state;
    }
    let mut brief = 0;
    let mut i = 0;
    while i < valid.len() {
        if on[valid[i]] {
            i += 1;
            continue;
        }
        let mut j = i;
        while j + 1 < valid.len() && !on[valid[j + 1]] {
            j += 1;
        }
        let (start, end) = bounds(valid, t, i, j);
        // A run that ends the trace off the line is kept whatever its length: it matters.
        if end - start < min_s && j + 1 < valid.len() {
            for &k in &valid[i..=j] {
                on[k] = true;
            }
            brief += 1;
        }
        i = j + 1;
    }
    (on, brief)
}

/// What the episodes are made of (indexed like the trace).
pub(crate) struct EpisodeInput<'a> {
    pub valid: &'a [usize],
    pub on: &'a [bool],
    pub t: &'a [f64],
    pub p: &'a [Point2<f64>],
    pub dev: &'a [f64],
    pub progress: &'a [Option<f64>],
    /// Leaving above this, back at or below `rejoin`.
    pub tol: f64,
    pub rejoin: f64,
}

/// The off-track episodes: maximal runs of off-track samples, with their crossings of the
/// tolerance interpolated for the progress, the area `∫ deviation ds` over the steps that
/// touch them, and no skip yet (see `coverage`).
pub(crate) fn collect(inp: &EpisodeInput) -> Vec<Episode> {
    let v = inp.valid;
    let mut out: Vec<Episode> = Vec::new();
    let mut i = 0;
    while i < v.len() {
        if inp.on[v[i]] {
            i += 1;
            continue;
        }
        let mut j = i;
        while j + 1 < v.len() && !inp.on[v[j + 1]] {
            j += 1;
        }
        let (a, b) = (v[i], v[j]);
        let (start_s, end_s) = bounds(v, inp.t, i, j);
        let before = (i > 0).then(|| v[i - 1]);
        let after = (j + 1 < v.len()).then(|| v[j + 1]);
        let leave_progress_m = match before {
            Some(h) => {
                let f = crate::coverage::crossing(inp.dev[h], inp.dev[a], inp.tol);
                crate::coverage::lerp(inp.progress[h], inp.progress[a], f)
            }
            None => None,
        };
        let rejoin_progress_m = after.and_then(|k| {
            let f = crate::coverage::crossing(inp.dev[b], inp.dev[k], inp.rejoin);
            crate::coverage::lerp(inp.progress[b], inp.progress[k], f)
        });
        let lo = if i > 0 { i - 1 } else { i };
        let hi = if j + 1 < v.len() { j + 1 } else { j };
        let area_m2 = v[lo..=hi]
            .windows(2)
            .map(|w| 0.5 * (inp.dev[w[0]] + inp.dev[w[1]]) * (inp.p[w[1]] - inp.p[w[0]]).norm())
            .sum();
        out.push(Episode {
            first: a,
            last: b,
            start_s,
            end_s,
            max_deviation_m: v[i..=j].iter().map(|&k| inp.dev[k]).fold(0.0, f64::max),
            area_m2,
            leave_progress_m,
            rejoin_progress_m,
            skipped_m: 0.0,
            leave_point: inp.p[before.unwrap_or(a)],
            rejoin_point: inp.p[after.unwrap_or(b)],
        });
        i = j + 1;
    }
    out
}

/// Start and end time of the off run `valid[i..=j]` (midpoints to the neighbours).
pub(crate) fn bounds(valid: &[usize], t: &[f64], i: usize, j: usize) -> (f64, f64) {
    let start = if i > 0 {
        0.5 * (t[valid[i - 1]] + t[valid[i]])
    } else {
        t[valid[i]]
    };
    let end = if j + 1 < valid.len() {
        0.5 * (t[valid[j]] + t[valid[j + 1]])
    } else {
        t[valid[j]]
    };
    (start, end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hysteresis_and_brief_excursions() {
        let dev = [0.0, 0.03, 0.019, 0.03, 0.01, 0.0, 0.03, 0.0];
        let t: Vec<f64> = (0..dev.len()).map(|i| i as f64 * 0.1).collect();
        let valid: Vec<usize> = (0..dev.len()).collect();
        // tol 0.02, hysteresis 0.005: 0.019 is not low enough to come back.
        let (on, brief) = states(&valid, &dev, &t, 0.02, 0.005, 0.15);
        assert_eq!(on, vec![true, false, false, false, true, true, true, true]);
        assert_eq!(
            brief, 1,
            "the single-sample excursion at 6 (0.1 s) is brief"
        );
    }
}
