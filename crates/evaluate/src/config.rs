//! What a judge can tune, with the defaults in one place (`Default`). Metres, seconds.
//! Validated once, by [`EvaluateConfig::validate`], before any run is evaluated.

use serde::{Deserialize, Serialize};

use crate::EvaluateError;

/// Settings of the whole evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluateConfig {
    /// On-track tolerance: a sample is on the line while its distance to the line is at most
    /// this. `None` (default) = half the line width + `localization_m`.
    pub tolerance_m: Option<f64>,
    /// Localisation uncertainty added to the half-width for the default tolerance. Default
    /// 0.01 m: the seed's measured accuracy of phone-video localisation on a 6 ft arena.
    pub localization_m: f64,
    /// A run goes back on track only below `tolerance - hysteresis`, so noise around the
    /// tolerance does not split one excursion into many. Default 0.003 m.
    pub hysteresis_m: f64,
    /// Half-width of the following corridor: a sample covers the route point it projects
    /// onto when it is at most this far from it, and track is skipped only where the run
    /// leaves the corridor and comes back farther along. `None` (default) = the larger of
    /// two line widths (a corridor four line widths wide: a robot whose marker rides 2-3 cm
    /// inside a curve still follows the line) and the tolerance.
    pub corridor_m: Option<f64>,
    /// Excursions shorter than this are not episodes (their samples count as on track).
    /// Default 0.2 s (5 frames at 25 fps).
    pub min_episode_s: f64,
    /// Matching settings.
    pub matching: MatchConfig,
    /// Start and finish rules.
    pub course: CourseConfig,
    /// Trace cleaning.
    pub trace: TraceConfig,
    /// Registration of the trace onto the ideal path.
    pub registration: RegistrationConfig,
}

/// Map matching (HMM over candidate points on the branches, decoded by Viterbi).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MatchConfig {
    /// Candidates are looked for within this distance of a sample; a sample farther from
    /// every branch is "lost" and breaks the chain. Default 0.08 m.
    pub radius_m: f64,
    /// Spread of a sample around its true point on the line (emission). Default 0.015 m.
    pub sigma_m: f64,
    /// Scale of the mismatch between distance along the graph and distance travelled
    /// (transition). Default 0.01 m.
    pub beta_m: f64,
    /// Weight of going backwards along the route, relative to the transition cost; keeps the
    /// match moving forward where two branches are equally near. Default 0.3.
    pub backward_weight: f64,
    /// At most this many candidates per sample (nearest first). Default 8.
    pub max_candidates: usize,
}

/// Where a run starts and ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CourseConfig {
    /// A run must begin within this distance along the route from the start node; its clock
    /// starts when it passes this point (the start line). Default 0.10 m: the robot marker
    /// sits ~6 cm past the e-Yantra start node when the robot is on the start bar.
    pub start_zone_m: f64,
    /// A run is finished when it comes this close (along the route) to the finish node; its
    /// clock stops there (the finish line). Default 0.10 m, for the same reason.
    pub finish_zone_m: f64,
    /// Fastest plausible speed along the line. Progress gained faster than this (across a
    /// gap in the trace, or a jump of the match) counts as skipped. Default 1.0 m/s.
    pub max_speed_m_s: f64,
}

/// Cleaning of the trace before matching.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TraceConfig {
    /// A time step longer than this, and than 1.5 times the trace's median step, is a gap
    /// (frames missing). Default 0.2 s.
    pub gap_s: f64,
    /// A sample (or up to `spike_len` consecutive ones) that jumps farther than this from
    /// both its neighbours, and more than twice as far as they are apart, is a localisation
    /// glitch and is ignored. Default 0.05 m.
    pub spike_m: f64,
    /// Longest glitch, samples. Default 3.
    pub spike_len: usize,
    /// The point judged, relative to the localised marker in the robot frame
    /// `[forward, left]`, metres (e.g. the line sensor ahead of the marker), placed with
    /// each sample's heading; the start zone grows by the forward part. Default 0.
    pub reference_offset_m: [f64; 2],
}

/// Similarity fit of the trace onto the line (scale, rotation, shift).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegistrationConfig {
    /// Estimate the fit for every run (cheap). Default true.
    pub estimate: bool,
    /// Evaluate the corrected trace instead of the raw one. Default false: a judge decides.
    pub apply: bool,
    /// Samples farther than this from the line are left out of the fit. Default 0.05 m.
    pub fit_radius_m: f64,
    /// Robust (Tukey) scale of the residuals. Default 0.02 m.
    pub robust_m: f64,
    /// At most this many samples, evenly spread, enter the fit. Default 300 (the fit of a
    /// real e-Yantra run changes by < 0.01 cm from 300 to all samples).
    pub max_samples: usize,
    /// Gauss-Newton iterations. Default 8.
    pub iterations: usize,
    /// Warn when the fit moves some point of the track's extent by more than this.
    /// Default 0.005 m.
    pub warn_m: f64,
}

impl Default for EvaluateConfig {
    fn default() -> Self {
        EvaluateConfig {
            tolerance_m: None,
            localization_m: 0.01,
            hysteresis_m: 0.003,
            corridor_m: None,
            min_episode_s: 0.2,
            matching: MatchConfig::default(),
            course: CourseConfig::default(),
            trace: TraceConfig::default(),
            registration: RegistrationConfig::default(),
        }
    }
}

impl Default for MatchConfig {
    fn default() -> Self {
        MatchConfig {
            radius_m: 0.08,
            sigma_m: 0.015,
            beta_m: 0.01,
            backward_weight: 0.3,
            max_candidates: 8,
        }
    }
}

impl Default for CourseConfig {
    fn default() -> Self {
        CourseConfig {
            start_zone_m: 0.10,
            finish_zone_m: 0.10,
            max_speed_m_s: 1.0,
        }
    }
}

impl Default for TraceConfig {
    fn default() -> Self {
        TraceConfig {
            gap_s: 0.2,
            spike_m: 0.05,
            spike_len: 3,
            reference_offset_m: [0.0, 0.0],
        }
    }
}

impl Default for RegistrationConfig {
    fn default() -> Self {
        RegistrationConfig {
            estimate: true,
            apply: false,
            fit_radius_m: 0.05,
            robust_m: 0.02,
            max_samples: 300,
            iterations: 8,
            warn_m: 0.005,
        }
    }
}

impl EvaluateConfig {
    /// The on-track tolerance for a line of width `line_width_m`.
    pub fn tolerance(&self, line_width_m: f64) -> f64 {
        self.tolerance_m
            .unwrap_or(line_width_m / 2.0 + self.localization_m)
    }

    /// The half-width of the following corridor for a line of width `line_width_m`.
    pub fn corridor(&self, line_width_m: f64) -> f64 {
        self.corridor_m
            .unwrap_or_else(|| (2.0 * line_width_m).max(self.tolerance(line_width_m)))
    }

    /// Checks every field; the message names the field, its range and the value.
    pub fn validate(&self) -> Result<(), EvaluateError> {
        let pos = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(EvaluateError::config(name, "finite and > 0", v))
            }
        };
        let nonneg = |name: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(EvaluateError::config(name, "finite and >= 0", v))
            }
        };
        if let Some(t) = self.tolerance_m {
            pos("tolerance_m", t)?;
        }
        if let Some(c) = self.corridor_m {
            pos("corridor_m", c)?;
        }
        nonneg("localization_m", self.localization_m)?;
        nonneg("hysteresis_m", self.hysteresis_m)?;
        nonneg("min_episode_s", self.min_episode_s)?;
        let m = &self.matching;
        pos("matching.radius_m", m.radius_m)?;
        pos("matching.sigma_m", m.sigma_m)?;
        pos("matching.beta_m", m.beta_m)?;
        nonneg("matching.backward_weight", m.backward_weight)?;
        if m.max_candidates == 0 {
            return Err(EvaluateError::config(
                "matching.max_candidates",
                "at least 1",
                0.0,
            ));
        }
        nonneg("course.start_zone_m", self.course.start_zone_m)?;
        nonneg("course.finish_zone_m", self.course.finish_zone_m)?;
        pos("course.max_speed_m_s", self.course.max_speed_m_s)?;
        pos("trace.gap_s", self.trace.gap_s)?;
        pos("trace.spike_m", self.trace.spike_m)?;
        for v in self.trace.reference_offset_m {
            if !v.is_finite() {
                return Err(EvaluateError::config(
                    "trace.reference_offset_m",
                    "finite",
                    v,
                ));
            }
        }
        let r = &self.registration;
        pos("registration.fit_radius_m", r.fit_radius_m)?;
        pos("registration.robust_m", r.robust_m)?;
        pos("registration.warn_m", r.warn_m)?;
        if r.max_samples < 10 {
            return Err(EvaluateError::config(
                "registration.max_samples",
                "at least 10",
                r.max_samples as f64,
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_name_the_field() {
        EvaluateConfig::default().validate().unwrap();
        let c = EvaluateConfig {
            tolerance_m: Some(-1.0),
            ..Default::default()
        };
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("tolerance_m") && e.contains("-1"), "{e}");
        let mut c = EvaluateConfig::default();
        c.matching.radius_m = f64::NAN;
        assert!(c.validate().unwrap_err().to_string().contains("radius_m"));
        assert!((EvaluateConfig::default().tolerance(0.02) - 0.02).abs() < 1e-12);
    }
}
