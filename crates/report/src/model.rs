//! What a report is made of: the track, how it was judged, and the runs in rank order.

use tagtrail_evaluate::{Ranked, RunResult, TrackGraph};

/// How the runs were judged.
#[derive(Debug, Clone)]
pub struct Summary<'a> {
    /// Page title.
    pub title: String,
    /// The ideal path's file (or layout) name.
    pub ideal: String,
    /// The track.
    pub graph: &'a TrackGraph,
    /// Length of the required route, metres.
    pub route_length_m: f64,
    /// On-track tolerance, metres.
    pub tolerance_m: f64,
    /// Half-width of the following corridor (covered and skipped track), metres.
    pub corridor_m: f64,
    /// The ranking rule, as written on the command line.
    pub rule: String,
    /// Whether traces were registered onto the line before judging.
    pub registration_applied: bool,
    /// The program and version that made the report.
    pub generator: String,
    /// Warnings about the track graph.
    pub graph_warnings: Vec<String>,
}

/// One run: its file, its evaluation (or why there is none), its place.
#[derive(Debug, Clone)]
pub struct RunEntry<'a> {
    /// The trace file as given.
    pub file: String,
    /// The evaluation, or the error that prevented it.
    pub outcome: Result<&'a RunResult, String>,
    /// Its rank (none for a run that could not be evaluated).
    pub ranked: Option<Ranked>,
    /// What the trace reader cleaned (dropped rows, sorting), naming lines.
    pub notes: Vec<String>,
}

impl RunEntry<'_> {
    /// All warnings of the run: the reader's, then the evaluation's.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = self.notes.clone();
        if let Ok(r) = self.outcome {
            w.extend(r.warnings.iter().cloned());
        }
        w
    }
}
