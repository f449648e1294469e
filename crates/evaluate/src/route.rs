//! The required route and progress along it.
//!
//! The route runs from the start node to the finish node. Where the track offers ways of
//! different length (the two halves of a circle, a grid), any shortest way is the route:
//! the progress of a point is the route's length minus the point's shortest distance along
//! the track to the finish. Progress therefore grows by exactly the distance driven along
//! the line on any shortest way, and a longer detour costs time but not completion.

use crate::graph::TrackGraph;

/// Progress along the route from `graph`'s start to its finish.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Shortest distance from each node to the finish, metres.
    to_finish: Vec<f64>,
    length: f64,
}

impl Route {
    /// The route of the graph's start and finish.
    pub fn new(graph: &TrackGraph) -> Self {
        let to_finish: Vec<f64> = (0..graph.nodes().len())
            .map(|n| graph.node_distance(n, graph.finish()))
            .collect();
        Route {
            length: to_finish[graph.start()],
            to_finish,
        }
    }

    /// Length of the route, metres.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Progress at arc length `s` of branch `b`, metres in `[0, length]`; `None` on a part
    /// of the track from which the finish cannot be reached.
    pub fn progress(&self, graph: &TrackGraph, b: usize, s: f64) -> Option<f64> {
        let br = &graph.branches()[b];
        let go = (s + self.to_finish[br.from]).min(br.length() - s + self.to_finish[br.to]);
        go.is_finite()
            .then(|| (self.length - go).clamp(0.0, self.length))
    }

    /// The nodes and branches of one shortest way from start to finish, as
    /// `(branch, forward)` pairs in driving order.
    pub fn shortest_way(&self, graph: &TrackGraph) -> Vec<(usize, bool)> {
        let mut out = Vec::new();
        let mut at = graph.start();
        let mut guard = 0;
        while at != graph.finish() && guard <= graph.branches().len() {
            guard += 1;
            // The branch that brings us closest to the finish by its own length.
            let next = graph.nodes()[at]
                .branches
                .iter()
                .filter_map(|&b| {
                    let br = &graph.branches()[b];
                    let (other, fwd) = if br.from == at {
                        (br.to, true)
                    } else {
                        (br.from, false)
                    };
                    let slack = self.to_finish[at] - (br.length() + self.to_finish[other]);
                    (slack.abs() < 1e-9).then_some((b, fwd, other))
                })
                .next();
            match next {
                Some((b, fwd, other)) => {
                    out.push((b, fwd));
                    at = other;
                }
                None => break,
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::GraphOptions;
    use crate::graph::tests::square;

    #[test]
    fn progress_is_length_minus_distance_to_go() {
        let g = TrackGraph::from_track(&square(), None, GraphOptions::default()).unwrap();
        let r = Route::new(&g);
        assert!((r.length() - 1.5).abs() < 1e-12);
        // On branch 4->1 (index 3, from (0,1) to (0,0)), s = 0.25 is 0.25 from node 4.
        assert!((r.progress(&g, 3, 0.25).unwrap() - 0.75).abs() < 1e-12);
        // On branch 1->2, 0.3 from node 1: the finish is 0.3 + 1.5 away, progress clamps to 0.
        assert_eq!(r.progress(&g, 0, 0.3), Some(0.0));
        let way = r.shortest_way(&g);
        assert_eq!(way, vec![(3, false), (4, true)]);
    }
}
