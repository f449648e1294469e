//! Judging line-follower runs: the track as a graph, the trace map-matched onto it, the
//! metrics a judge needs, a ranking of many runs, the registration of a trace onto an ideal
//! file drawn in another frame, and the ideal line extracted from an image of the arena.
//! Pure functions on slices and structs: no files, no printing (see `tagtrail-io` and
//! `tagtrail-report` for those). Metres, seconds and radians throughout.
//!
//! ```
//! use tagtrail_evaluate::{EvaluateConfig, Evaluator, TrackGraph, GraphOptions, synth};
//! let track = tagtrail_markers::builtin::builtin_arena().track.unwrap();
//! let graph = TrackGraph::from_track(&track, None, GraphOptions::default()).unwrap();
//! let ev = Evaluator::new(graph, EvaluateConfig::default()).unwrap();
//! let trace = synth::synth_trace(ev.graph(), ev.route(), &synth::SynthRun::default()).unwrap();
//! let run = ev.evaluate(&trace).unwrap();
//! assert!(run.metrics.finished && run.metrics.completion > 0.999);
//! ```
#![deny(missing_docs)]

/// Graph-to-graph comparison: node and branch correspondence, centre-line distances.
pub mod compare;
/// Settings and their defaults.
pub mod config;
/// Covered and skipped track.
pub mod coverage;
/// Off-track state and episodes.
pub mod episodes;
/// The crate's error type.
pub mod error;
/// One run's evaluation as steps.
pub mod evaluator;
/// The ideal line from an image of the arena.
pub mod extract;
/// The track graph.
pub mod graph;
/// Nearest points on the track.
pub mod index;
/// Map matching (HMM/Viterbi).
pub mod matching;
/// The metrics of one run.
pub mod metrics;
/// Ranking of many runs.
pub mod rank;
/// Registration of a trace onto the line.
pub mod register;
/// Route progress.
pub mod route;
/// Synthetic runs with known answers.
pub mod synth;
/// Traces, gaps and glitches.
pub mod trace;

pub use config::EvaluateConfig;
pub use coverage::{Skip, SkipKind};
pub use error::EvaluateError;
pub use evaluator::{Evaluator, RunResult, SampleResult};
pub use graph::{GraphOptions, TrackGraph};
pub use metrics::RunMetrics;
pub use rank::{RankKey, RankRule, Ranked, rank};
pub use register::{RegistrationFit, Similarity};
pub use trace::{Sample, Trace};
