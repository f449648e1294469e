//! A run's trace (time-stamped positions in the world frame, metres) and its cleaning:
//! gaps where frames are missing, single-frame localisation glitches, and a check that the
//! trace is in the track's units at all.

use nalgebra::Point2;
use serde::Serialize;

use crate::EvaluateError;
use crate::config::TraceConfig;
use crate::index::SegmentIndex;

/// One localised position of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Video frame number.
    pub frame: i64,
    /// Time, seconds.
    pub t: f64,
    /// Position of the robot reference point, metres.
    pub p: Point2<f64>,
    /// Heading, radians counter-clockwise from +x.
    pub heading: f64,
}

/// A run's samples, finite and strictly increasing in frame and time.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    samples: Vec<Sample>,
}

/// Frames missing from the trace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gap {
    /// Index of the sample before the gap.
    pub after: usize,
    /// Time of that sample, seconds.
    pub start_s: f64,
    /// Time of the sample after the gap, seconds.
    pub end_s: f64,
    /// Frames missing (0 when the frame numbers are consecutive but the time step is long).
    pub missing_frames: i64,
}

impl Trace {
    /// Checks and wraps samples. Readers sort and de-duplicate frames (naming the lines);
    /// here NaN, infinities and disorder are errors.
    pub fn new(samples: Vec<Sample>) -> Result<Self, EvaluateError> {
        for (i, s) in samples.iter().enumerate() {
            let bad = |what| EvaluateError::NotFinite {
                index: i,
                frame: s.frame,
                what,
            };
            if !s.t.is_finite() {
                return Err(bad("time"));
            }
            if !(s.p.x.is_finite() && s.p.y.is_finite()) {
                return Err(bad("position"));
            }
            if !s.heading.is_finite() {
                return Err(bad("heading"));
            }
        }
        for (i, w) in samples.windows(2).enumerate() {
            if w[1].frame <= w[0].frame || w[1].t <= w[0].t {
                return Err(EvaluateError::NotIncreasing {
                    index: i,
                    next: i + 1,
                    frame: w[0].frame,
                    next_frame: w[1].frame,
                    time_s: w[0].t,
                    next_time_s: w[1].t,
                });
            }
        }
        if samples.len() < 2 {
            return Err(EvaluateError::TooFewSamples {
                count: samples.len(),
                min: 2,
            });
        }
        Ok(Trace { samples })
    }

    /// The samples.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Always false: a trace has at least 2 samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The trace with every position mapped by `f`.
    pub fn map_positions(&self, f: impl Fn(Point2<f64>) -> Point2<f64>) -> Trace {
        Trace {
            samples: self
                .samples
                .iter()
                .map(|s| Sample { p: f(s.p), ..*s })
                .collect(),
        }
    }

    /// The trace's own localisation noise: a robust standard deviation of one coordinate,
    /// from the second differences `p[k] - (p[k-1] + p[k+1]) / 2` of consecutive frames (for
    /// white noise of deviation σ per coordinate they have deviation σ·√1.5; the motion of a
    /// robot at 25 fps adds almost nothing). Metres; `None` with fewer than 3 consecutive
    /// frames.
    pub fn jitter(&self) -> Option<f64> {
        let mut e: Vec<f64> = self
            .samples
            .windows(3)
            .filter(|w| w[1].frame == w[0].frame + 1 && w[2].frame == w[1].frame + 1)
            .flat_map(|w| {
                let d = w[1].p.coords - (w[0].p.coords + w[2].p.coords) / 2.0;
                [d.x.abs(), d.y.abs()]
            })
            .collect();
        if e.is_empty() {
            return None;
        }
        // Median absolute value of a normal variable = 0.6745 σ (selected, not sorted).
        let mid = e.len() / 2;
        let median = *e.select_nth_unstable_by(mid, f64::total_cmp).1;
        Some(median / 0.6745 / 1.5f64.sqrt())
    }

    /// The headings with their half-turn flips undone: a square marker's orientation is
    /// sometimes read 180° off for a frame, and a point placed by the heading would jump
    /// twice its offset. A heading more than 90° from the previous (repaired) one within
    /// `max_dt` seconds is turned by 180°; where most headings had to be turned, the first
    /// one was the flipped one, and all are turned back. Returns the count repaired.
    pub fn with_heading_flips_repaired(&self, max_dt: f64) -> (Trace, usize) {
        use std::f64::consts::{PI, TAU};
        let wrap = |a: f64| (a + PI).rem_euclid(TAU) - PI;
        let mut out = self.samples.clone();
        let mut flipped = vec![false; out.len()];
        for k in 1..out.len() {
            let prev = out[k - 1];
            if out[k].t - prev.t <= max_dt && wrap(out[k].heading - prev.heading).abs() > PI / 2.0 {
                out[k].heading = wrap(out[k].heading + PI);
                flipped[k] = true;
            }
        }
        let mut n = flipped.iter().filter(|f| **f).count();
        if 2 * n > out.len() {
            for (s, f) in out.iter_mut().zip(&mut flipped) {
                s.heading = wrap(s.heading + PI);
                *f = !*f;
            }
            n = out.len() - n;
        }
        (Trace { samples: out }, n)
    }

    /// The trace of a point fixed on the robot, `offset` = (forward, left) metres from the
    /// localised point, turned by each sample's heading.
    pub fn with_reference_offset(&self, offset: [f64; 2]) -> Trace {
        Trace {
            samples: self
                .samples
                .iter()
                .map(|s| {
                    let (sn, cs) = s.heading.sin_cos();
                    let d = nalgebra::Vector2::new(
                        cs * offset[0] - sn * offset[1],
                        sn * offset[0] + cs * offset[1],
                    );
                    Sample { p: s.p + d, ..*s }
                })
                .collect(),
        }
    }

    /// Steps longer than `cfg.gap_s` and than 1.5 times the trace's median step: at a low
    /// frame rate (a 4 fps video) an ordinary step is not a gap, a missing frame is.
    pub fn gaps(&self, cfg: &TraceConfig) -> Vec<Gap> {
        let mut steps: Vec<f64> = self.samples.windows(2).map(|w| w[1].t - w[0].t).collect();
        let median = if steps.is_empty() {
            0.0
        } else {
            let mid = steps.len() / 2;
            *steps.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let limit = cfg.gap_s.max(1.5 * median);
        self.samples
            .windows(2)
            .enumerate()
            .filter(|(_, w)| w[1].t - w[0].t > limit)
            .map(|(i, w)| Gap {
                after: i,
                start_s: w[0].t,
                end_s: w[1].t,
                missing_frames: (w[1].frame - w[0].frame - 1).max(0),
            })
            .collect()
    }

    /// Glitches: up to `spike_len` consecutive samples that jump more than `spike_m` away
    /// from the samples on both sides, and more than twice as far as those two are apart.
    pub fn spikes(&self, cfg: &TraceConfig) -> Vec<bool> {
        let n = self.samples.len();
        let mut out = vec![false; n];
        let p = |i: usize| self.samples[i].p;
        let mut i = 1;
        while i + 1 < n {
            let mut found = 0;
            for len in 1..=cfg.spike_len {
                let after = i + len;
                if after >= n {
                    break;
                }
                let before = p(i - 1);
                let span = (p(after) - before).norm();
                // Away by more than spike_m, and by more than twice the neighbours' own
                // separation (so a fast but real move is not a glitch).
                let away = (i..after).all(|k| {
                    let d = (p(k) - before).norm().min((p(k) - p(after)).norm());
                    d > cfg.spike_m && d > 2.0 * span
                });
                if away {
                    found = len;
                    break;
                }
            }
            if found > 0 {
                out[i..i + found].iter_mut().for_each(|o| *o = true);
                i += found;
            } else {
                i += 1;
            }
        }
        out
    }

    /// Checks that the trace is in the track's units and frame: the median distance of its
    /// samples to the track must be within `max_median_m`. When it is not but the trace
    /// read in other units would be, the error says which.
    pub fn check_frame(
        &self,
        index: &SegmentIndex,
        track_extent_m: f64,
        max_median_m: f64,
    ) -> Result<(), EvaluateError> {
        let median = |scale: f64| {
            let step = (self.samples.len() / 200).max(1);
            let mut d: Vec<f64> = self
                .samples
                .iter()
                .step_by(step)
                .map(|s| index.nearest(Point2::from(s.p.coords * scale)).distance)
                .collect();
            let mid = d.len() / 2;
            *d.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let m = median(1.0);
        if m <= max_median_m {
            return Ok(());
        }
        let extent = |scale: f64| {
            let (mut lo, mut hi) = (self.samples[0].p, self.samples[0].p);
            for s in &self.samples {
                lo = lo.inf(&s.p);
                hi = hi.sup(&s.p);
            }
            (hi - lo).amax() * scale
        };
        // Read as centimetres, a trace in metres is 100x too small, one in millimetres 10x
        // too large.
        for (scale, hint) in [
            (100.0, "the trace looks like metres, not centimetres"),
            (0.1, "the trace looks like millimetres, not centimetres"),
            (
                0.01,
                "the trace looks 100x too large (centimetres read as metres?)",
            ),
            (
                10.0,
                "the trace looks 10x too small (millimetres read as centimetres?)",
            ),
        ] {
            if median(scale) <= max_median_m {
                let e = extent(1.0);
                return Err(EvaluateError::UnitsMismatch {
                    trace_extent_m: e,
                    track_extent_m,
                    ratio: e / track_extent_m,
                    hint: hint.into(),
                });
            }
        }
        Err(EvaluateError::FarFromTrack {
            median_m: m,
            tolerance_m: max_median_m,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(frame: i64, x: f64) -> Sample {
        Sample {
            frame,
            t: frame as f64 * 0.04,
            p: Point2::new(x, 0.0),
            heading: 0.0,
        }
    }

    #[test]
    fn half_turn_heading_flips_are_undone() {
        use std::f64::consts::PI;
        let mut v: Vec<Sample> = (0..20).map(|k| s(k, k as f64 * 0.005)).collect();
        for x in &mut v {
            x.heading = 0.1;
        }
        v[5].heading = 0.1 + PI;
        v[6].heading = 0.1 - PI + 0.05;
        let (r, n) = Trace::new(v.clone())
            .unwrap()
            .with_heading_flips_repaired(0.5);
        assert_eq!(n, 2);
        assert!(
            r.samples().iter().all(|x| (x.heading - 0.1).abs() < 0.06),
            "{r:?}"
        );
        // The first heading is the flipped one: everything else is turned onto it, then all
        // back (the majority wins).
        v[5].heading = 0.1;
        v[6].heading = 0.1;
        v[0].heading = 0.1 + PI;
        let (r, n) = Trace::new(v).unwrap().with_heading_flips_repaired(0.5);
        assert_eq!(n, 1);
        assert!(r.samples().iter().all(|x| (x.heading - 0.1).abs() < 1e-9));
    }

    #[test]
    fn jitter_of_white_noise() {
        let mut rng = tagtrail_geometry::Rng::new(3);
        let v: Vec<Sample> = (0..4000)
            .map(|i| {
                let mut a = s(i, i as f64 * 0.005);
                a.p.x += 0.01 * rng.normal();
                a.p.y += 0.01 * rng.normal();
                a
            })
            .collect();
        let j = Trace::new(v).unwrap().jitter().unwrap();
        assert!((j - 0.01).abs() < 0.0007, "{j}");
    }

    #[test]
    fn bad_samples_are_errors() {
        let mut v = vec![s(0, 0.0), s(1, 0.01), s(2, 0.02)];
        assert!(Trace::new(v.clone()).is_ok());
        v[1].p.x = f64::NAN;
        let e = Trace::new(v.clone()).unwrap_err().to_string();
        assert!(e.contains("frame 1") && e.contains("position"), "{e}");
        let v = vec![s(0, 0.0), s(2, 0.01), s(1, 0.02)];
        assert!(matches!(
            Trace::new(v),
            Err(EvaluateError::NotIncreasing { index: 1, .. })
        ));
        assert!(matches!(
            Trace::new(vec![s(0, 0.0)]),
            Err(EvaluateError::TooFewSamples { count: 1, .. })
        ));
    }

    #[test]
    fn gaps_and_spikes() {
        let mut v: Vec<Sample> = (0..20).map(|i| s(i, i as f64 * 0.01)).collect();
        v[7].p.y = 0.1; // one glitch
        v[12].p.y = 0.1; // two in a row
        v[13].p.y = 0.12;
        v.remove(16); // a missing frame: 0.08 s, not a gap
        v.drain(3..5); // 3 frames missing: 0.12 s
        let t = Trace::new(v).unwrap();
        let r = t.with_reference_offset([0.1, 0.0]);
        assert!(
            (r.samples()[0].p.x - 0.1).abs() < 1e-12,
            "heading 0: forward is +x"
        );
        let cfg = TraceConfig {
            gap_s: 0.1,
            ..Default::default()
        };
        let g = t.gaps(&cfg);
        assert_eq!(g.len(), 1);
        assert_eq!(g[0].missing_frames, 2);
        let sp = t.spikes(&cfg);
        let idx: Vec<usize> = (0..sp.len()).filter(|&i| sp[i]).collect();
        let frames: Vec<i64> = idx.iter().map(|&i| t.samples()[i].frame).collect();
        assert_eq!(frames, vec![7, 12, 13]);
    }

    #[test]
    fn gaps_follow_the_frame_rate() {
        // 4 fps: steps of 0.25 s are the frame rate, not gaps; one missing frame is a gap.
        let mut v: Vec<Sample> = (0..20).map(|i| s(i, i as f64 * 0.01)).collect();
        for x in &mut v {
            x.t = x.frame as f64 * 0.25;
        }
        let cfg = TraceConfig::default();
        assert!(Trace::new(v.clone()).unwrap().gaps(&cfg).is_empty());
        v.remove(10);
        let g = Trace::new(v).unwrap().gaps(&cfg);
        assert_eq!(g.len(), 1);
        assert_eq!(g[0].missing_frames, 1);
        assert!((g[0].start_s - 2.25).abs() < 1e-12 && (g[0].end_s - 2.75).abs() < 1e-12);
    }
}
