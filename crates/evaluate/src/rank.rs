//! Ranking of many runs.
//!
//! Runs are grouped in tiers: finished with a valid start, finished with an invalid start,
//! then unfinished runs (by completion, then by best progress). Inside a tier the rule
//! decides:
//! - lexicographic (default `skipped,error,time`): compare the first key, then the next;
//! - weighted: the smallest `Σ weight · value` wins, values in the report's units (cm,
//!   cm·s, s), so a weight reads "one centimetre skipped costs as much as `w` seconds".
//!
//! There is no division anywhere, so no run can make a score infinite. Keys are compared at
//! the report's resolution (0.1 cm, 0.1 cm·s, 0.01 s, ...): runs equal at that resolution
//! share a rank and are marked tied.

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

use crate::EvaluateError;
use crate::metrics::RunMetrics;

/// What runs are compared by (smaller is better, except completion).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RankKey {
    /// Route length skipped, cm.
    Skipped,
    /// Accumulated error `∫ deviation dt`, cm·s.
    Error,
    /// Start line to finish line, s.
    Time,
    /// Mean deviation, cm.
    MeanDeviation,
    /// Time off the line, s.
    OffTrack,
    /// Completion, percent (larger is better).
    Completion,
}

/// How runs are ordered inside a tier.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RankRule {
    /// Key by key.
    Lexicographic(Vec<RankKey>),
    /// By the weighted sum.
    Weighted(Vec<(RankKey, f64)>),
}

/// A run's place.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ranked {
    /// Index of the run in the input.
    pub index: usize,
    /// 1-based rank; tied runs share one (competition ranking: 1, 2, 2, 4).
    pub rank: usize,
    /// Equal to another run at the report's resolution.
    pub tied: bool,
    /// 0: finished, valid start; 1: finished, start not valid; 2: not finished.
    pub tier: u8,
    /// The weighted score (weighted rule only).
    pub score: Option<f64>,
}

impl RankKey {
    const ALL: [(RankKey, &'static str); 6] = [
        (RankKey::Skipped, "skipped"),
        (RankKey::Error, "error"),
        (RankKey::Time, "time"),
        (RankKey::MeanDeviation, "mean_deviation"),
        (RankKey::OffTrack, "off_track"),
        (RankKey::Completion, "completion"),
    ];

    /// The key's name in rules.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(k, _)| *k == self)
            .map_or("?", |(_, n)| n)
    }

    /// Value in report units, oriented so that smaller is better.
    pub fn value(self, m: &RunMetrics) -> f64 {
        match self {
            RankKey::Skipped => m.skipped_m * 100.0,
            RankKey::Error => m.accumulated_error_m_s * 100.0,
            RankKey::Time => m.time_s,
            RankKey::MeanDeviation => m.mean_deviation_m * 100.0,
            RankKey::OffTrack => m.off_track_s,
            RankKey::Completion => -m.completion * 100.0,
        }
    }

    /// The report's resolution of the key.
    pub fn resolution(self) -> f64 {
        match self {
            RankKey::Skipped | RankKey::Error | RankKey::Completion => 0.1,
            RankKey::Time | RankKey::OffTrack | RankKey::MeanDeviation => 0.01,
        }
    }

    fn quantized(self, m: &RunMetrics) -> i64 {
        (self.value(m) / self.resolution()).round() as i64
    }
}

impl FromStr for RankKey {
    type Err = EvaluateError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let s = s.trim();
        Self::ALL
            .iter()
            .find(|(_, n)| n.eq_ignore_ascii_case(s))
            .map(|(k, _)| *k)
            .ok_or_else(|| EvaluateError::InvalidConfig {
                name: "rank key",
                expected: format!("one of {}", Self::ALL.map(|(_, n)| n).join(", ")),
                value: s.to_string(),
            })
    }
}

impl Default for RankRule {
    fn default() -> Self {
        RankRule::Lexicographic(vec![RankKey::Skipped, RankKey::Error, RankKey::Time])
    }
}

impl FromStr for RankRule {
    type Err = EvaluateError;
    /// `skipped,error,time` (lexicographic) or `weighted:skipped=1,error=0.05,time=0.5`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let s = s.trim();
        if let Some(rest) = s.strip_prefix("weighted:") {
            let mut terms = Vec::new();
            for part in rest.split(',').filter(|p| !p.trim().is_empty()) {
                let (k, w) = part
                    .split_once('=')
                    .ok_or_else(|| EvaluateError::InvalidConfig {
                        name: "weighted rank rule",
                        expected: "KEY=WEIGHT terms, e.g. weighted:skipped=1,time=0.5".into(),
                        value: part.to_string(),
                    })?;
                let w: f64 = w.trim().parse().map_err(|_| EvaluateError::InvalidConfig {
                    name: "rank weight",
                    expected: "a number".into(),
                    value: w.to_string(),
                })?;
                if !(w.is_finite() && w >= 0.0) {
                    return Err(EvaluateError::config("rank weight", "finite and >= 0", w));
                }
                terms.push((k.parse()?, w));
            }
            if terms.is_empty() {
                return Err(EvaluateError::InvalidConfig {
                    name: "weighted rank rule",
                    expected: "at least one KEY=WEIGHT".into(),
                    value: s.to_string(),
                });
            }
            return Ok(RankRule::Weighted(terms));
        }
        let rest = s.strip_prefix("lex:").unwrap_or(s);
        let keys: Vec<RankKey> = rest
            .split(',')
            .filter(|p| !p.trim().is_empty())
            .map(str::parse)
            .collect::<Result<_, _>>()?;
        if keys.is_empty() {
            return Err(EvaluateError::InvalidConfig {
                name: "rank rule",
                expected: "keys such as skipped,error,time".into(),
                value: s.to_string(),
            });
        }
        Ok(RankRule::Lexicographic(keys))
    }
}

impl fmt::Display for RankRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RankRule::Lexicographic(k) => {
                let names: Vec<&str> = k.iter().map(|k| k.name()).collect();
                write!(f, "{}", names.join(","))
            }
            RankRule::Weighted(t) => {
                let terms: Vec<String> =
                    t.iter().map(|(k, w)| format!("{}={w}", k.name())).collect();
                write!(f, "weighted:{}", terms.join(","))
            }
        }
    }
}

fn tier(m: &RunMetrics) -> u8 {
    match (m.finished, m.start_valid) {
        (true, true) => 0,
        (true, false) => 1,
        (false, _) => 2,
    }
}

/// Ranks runs; the result is in rank order.
pub fn rank(runs: &[&RunMetrics], rule: &RankRule) -> Vec<Ranked> {
    let score = |m: &RunMetrics| match rule {
        RankRule::Weighted(t) => Some(t.iter().map(|(k, w)| w * k.value(m)).sum::<f64>()),
        RankRule::Lexicographic(_) => None,
    };
    // The comparison key of a run: tier, then (unfinished) completion and progress, then
    // the rule, all quantized to the report's resolution.
    let key = |m: &RunMetrics| -> Vec<i64> {
        let mut k = vec![tier(m) as i64];
        if !m.finished {
            k.push(RankKey::Completion.quantized(m));
            k.push((-m.max_progress * 1000.0).round() as i64);
        }
        match rule {
            RankRule::Lexicographic(keys) => k.extend(keys.iter().map(|key| key.quantized(m))),
            RankRule::Weighted(_) => k.push((score(m).unwrap_or(0.0) * 1000.0).round() as i64),
        }
        k
    };
    let keys: Vec<Vec<i64>> = runs.iter().map(|m| key(m)).collect();
    let mut order: Vec<usize> = (0..runs.len()).collect();
    order.sort_by(|&a, &b| keys[a].cmp(&keys[b]).then(a.cmp(&b)));
    let mut out: Vec<Ranked> = Vec::with_capacity(runs.len());
    for (pos, &i) in order.iter().enumerate() {
        let rank = match out.last() {
            Some(prev) if keys[prev.index] == keys[i] => prev.rank,
            _ => pos + 1,
        };
        out.push(Ranked {
            index: i,
            rank,
            tied: false,
            tier: tier(runs[i]),
            score: score(runs[i]),
        });
    }
    for j in 0..out.len() {
        let same = |o: &Ranked| o.rank == out[j].rank;
        let n = out.iter().filter(|o| same(o)).count();
        out[j].tied = n > 1;
    }
    out
}
