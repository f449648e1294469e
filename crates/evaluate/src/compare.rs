//! Comparing two track graphs (an extracted line against a reference ideal file): which
//! nodes and branches correspond, which have no counterpart, and how far the centre-lines
//! are from each other.

use nalgebra::Point2;
use serde::Serialize;

use crate::graph::{TrackGraph, polyline_distance};
use crate::register::Similarity;

/// Distances from one centre-line to the other, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DistanceStats {
    /// Points compared (those within the search radius of the other line).
    pub points: usize,
    /// Points farther than the search radius (no counterpart).
    pub unmatched: usize,
    /// Mean distance.
    pub mean: f64,
    /// Median distance.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest distance.
    pub max: f64,
}

/// The comparison of graph `a` with graph `b` (after `b` is mapped by a transform).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// Node and branch counts of `a` and `b`.
    pub counts: [[usize; 2]; 2],
    /// Pairs `(id in a, id in b, distance m)` of nodes within the radius of each other.
    pub nodes: Vec<(u32, u32, f64)>,
    /// Nodes of `a` without a counterpart, with their position (m).
    pub only_a: Vec<(u32, [f64; 2])>,
    /// Nodes of `b` without a counterpart.
    pub only_b: Vec<(u32, [f64; 2])>,
    /// Pairs of branch labels `(a, b)` that join corresponding nodes.
    pub branches: Vec<(u32, u32)>,
    /// Branches of `a` without a counterpart: label, from and to node ids, length m.
    pub branches_only_a: Vec<(u32, u32, u32, f64)>,
    /// Branches of `b` without a counterpart.
    pub branches_only_b: Vec<(u32, u32, u32, f64)>,
    /// Vertices of `a` to the line of `b`.
    pub a_to_b: DistanceStats,
    /// Vertices of `b` to the line of `a`.
    pub b_to_a: DistanceStats,
}

fn stats(mut d: Vec<f64>, unmatched: usize) -> DistanceStats {
    d.sort_by(f64::total_cmp);
    let q = |f: f64| {
        d.get(((d.len().max(1) - 1) as f64 * f).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    DistanceStats {
        points: d.len(),
        unmatched,
        mean: d.iter().sum::<f64>() / d.len().max(1) as f64,
        median: q(0.5),
        p95: q(0.95),
        max: q(1.0),
    }
}

/// Distances from the vertices of `from` to the nearest branch of `to` (points within
/// `clear` of a node of `from` are left out: there the two drawings may legitimately
/// differ in how a junction or an end is drawn).
fn distances(
    from: &[Vec<Point2<f64>>],
    from_nodes: &[Point2<f64>],
    to: &[Vec<Point2<f64>>],
    radius: f64,
    clear: f64,
) -> DistanceStats {
    let mut d = Vec::new();
    let mut unmatched = 0;
    for b in from {
        for p in b {
            if from_nodes.iter().any(|n| (n - p).norm() < clear) {
                continue;
            }
            let m = to
                .iter()
                .map(|t| polyline_distance(t, *p))
                .fold(f64::INFINITY, f64::min);
            if m <= radius {
                d.push(m);
            } else {
                unmatched += 1;
            }
        }
    }
    stats(d, unmatched)
}

/// Compares `a` with `b` mapped by `t_b` (e.g. an ideal file into the artwork's frame).
/// Nodes correspond when within `node_radius`; centre-line points count when within
/// `line_radius` of the other line; points within `clear` of a node are not compared.
pub fn compare(
    a: &TrackGraph,
    b: &TrackGraph,
    t_b: &Similarity,
    node_radius: f64,
    line_radius: f64,
    clear: f64,
) -> Comparison {
    let na: Vec<Point2<f64>> = a.nodes().iter().map(|n| n.position).collect();
    let nb: Vec<Point2<f64>> = b.nodes().iter().map(|n| t_b.apply(n.position)).collect();
    // Mutual nearest nodes within the radius.
    let nearest = |p: &Point2<f64>, set: &[Point2<f64>]| {
        set.iter()
            .enumerate()
            .map(|(i, q)| (i, (q - p).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
    };
    let mut map_b_to_a = vec![None; nb.len()];
    let mut nodes = Vec::new();
    for (j, q) in nb.iter().enumerate() {
        if let Some((i, d)) = nearest(q, &na)
            && d <= node_radius
            && nearest(&na[i], &nb).is_some_and(|(jj, _)| jj == j)
        {
            map_b_to_a[j] = Some(i);
            nodes.push((a.nodes()[i].id, b.nodes()[j].id, d));
        }
    }
    let matched_a: Vec<bool> = (0..na.len())
        .map(|i| map_b_to_a.contains(&Some(i)))
        .collect();
    let only_a = (0..na.len())
        .filter(|&i| !matched_a[i])
        .map(|i| (a.nodes()[i].id, [na[i].x, na[i].y]))
        .collect();
    let only_b = (0..nb.len())
        .filter(|&j| map_b_to_a[j].is_none())
        .map(|j| (b.nodes()[j].id, [nb[j].x, nb[j].y]))
        .collect();
    // Branches: same (unordered) end nodes and a length within 25 %.
    let mut used_a = vec![false; a.branches().len()];
    let mut branches = Vec::new();
    let mut branches_only_b = Vec::new();
    for bb in b.branches() {
        let ends = (map_b_to_a[bb.from], map_b_to_a[bb.to]);
        let hit = match ends {
            (Some(u), Some(v)) => a.branches().iter().enumerate().position(|(k, ba)| {
                !used_a[k]
                    && ((ba.from == u && ba.to == v) || (ba.from == v && ba.to == u))
                    && (ba.length() - bb.length() * t_b.scale).abs()
                        <= 0.25 * bb.length().max(ba.length())
            }),
            _ => None,
        };
        match hit {
            Some(k) => {
                used_a[k] = true;
                branches.push((a.branches()[k].label, bb.label));
            }
            None => branches_only_b.push((
                bb.label,
                b.nodes()[bb.from].id,
                b.nodes()[bb.to].id,
                bb.length(),
            )),
        }
    }
    let branches_only_a = a
        .branches()
        .iter()
        .enumerate()
        .filter(|(k, _)| !used_a[*k])
        .map(|(_, ba)| {
            (
                ba.label,
                a.nodes()[ba.from].id,
                a.nodes()[ba.to].id,
                ba.length(),
            )
        })
        .collect();
    let la: Vec<Vec<Point2<f64>>> = a.branches().iter().map(|x| x.points.clone()).collect();
    let lb: Vec<Vec<Point2<f64>>> = b
        .branches()
        .iter()
        .map(|x| x.points.iter().map(|p| t_b.apply(*p)).collect())
        .collect();
    Comparison {
        counts: [
            [na.len(), a.branches().len()],
            [nb.len(), b.branches().len()],
        ],
        nodes,
        only_a,
        only_b,
        branches,
        branches_only_a,
        branches_only_b,
        a_to_b: distances(&la, &na, &lb, line_radius, clear),
        b_to_a: distances(&lb, &nb, &la, line_radius, clear),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::GraphOptions;
    use crate::graph::tests::{line, square};

    #[test]
    fn a_graph_matches_itself_and_an_extra_branch_shows() {
        let g = TrackGraph::from_track(&square(), None, GraphOptions::default()).unwrap();
        let c = compare(&g, &g, &Similarity::identity(), 0.01, 0.03, 0.0);
        assert_eq!(c.nodes.len(), 5);
        assert_eq!(c.branches.len(), 5);
        assert!(c.only_a.is_empty() && c.branches_only_a.is_empty());
        assert!(c.a_to_b.max < 1e-12);
        let mut t = square();
        t.paths
            .push(line(2, 4, &[[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]]));
        let h = TrackGraph::from_track(&t, None, GraphOptions::default()).unwrap();
        let c = compare(&h, &g, &Similarity::identity(), 0.01, 0.03, 0.0);
        assert_eq!(c.branches_only_a.len(), 1);
        assert_eq!((c.branches_only_a[0].1, c.branches_only_a[0].2), (2, 4));
        assert!(c.a_to_b.unmatched > 0);
    }
}
