//! The track as a graph: nodes (junctions and ends) and branches (polylines with their arc
//! length), with the shortest distance along the track between every pair of nodes.
//!
//! Built from the project's [`Track`] (a layout's track, or an imported ideal file). A
//! branch's ends are joined to its nodes: each node sits at the mean of the branch ends that
//! name it, and a branch that stops short of its node is extended to it (the e-Yantra file's
//! branches end up to a sample step, ~0.7 cm, from their nodes).

use std::cmp::Ordering;
use std::collections::{BTreeMap, BinaryHeap};

use nalgebra::{Point2, Vector2};
use tagtrail_markers::layout::Track;

use crate::EvaluateError;

/// A junction or an end of the track.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The node's id in the source file.
    pub id: u32,
    /// Position, metres (world frame).
    pub position: Point2<f64>,
    /// Indices of the branches that start or end here.
    pub branches: Vec<usize>,
}

/// A branch: a polyline from one node to another.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// The branch's id in the source file (1-based position when the file has none).
    pub label: u32,
    /// Index of the node at `points[0]`.
    pub from: usize,
    /// Index of the node at the last point.
    pub to: usize,
    /// Vertices, metres; consecutive vertices are distinct.
    pub points: Vec<Point2<f64>>,
    /// Arc length at each vertex, metres (`cum[0] = 0`).
    pub cum: Vec<f64>,
}

/// How branch ends are joined to nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraphOptions {
    /// A branch end farther than this from its node's other ends is an error (metres).
    /// Default 0.05 m.
    pub join_m: f64,
    /// A branch end farther than this from its node is joined with a warning. Default 0.02 m.
    pub warn_gap_m: f64,
    /// Arcs are sampled this finely, metres. Default 0.005 m (chord error < 0.02 mm on the
    /// tightest built-in curve).
    pub arc_step_m: f64,
}

impl Default for GraphOptions {
    fn default() -> Self {
        GraphOptions {
            join_m: 0.05,
            warn_gap_m: 0.02,
            arc_step_m: 0.005,
        }
    }
}

/// The track graph.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackGraph {
    nodes: Vec<Node>,
    branches: Vec<Branch>,
    width: f64,
    start: usize,
    finish: usize,
    /// `dist[a * n + b]`: shortest distance along the track between nodes a and b.
    dist: Vec<f64>,
    warnings: Vec<String>,
}

impl Branch {
    /// Arc length, metres.
    pub fn length(&self) -> f64 {
        *self.cum.last().unwrap_or(&0.0)
    }

    /// Segment index and fraction at arc length `s` (clamped to the branch).
    pub fn locate(&self, s: f64) -> (usize, f64) {
        let n = self.points.len();
        if n < 2 {
            return (0, 0.0);
        }
        let s = s.clamp(0.0, self.length());
        let i = match self.cum.binary_search_by(|c| c.total_cmp(&s)) {
            Ok(i) => i.min(n - 2),
            Err(i) => i.saturating_sub(1).min(n - 2),
        };
        let len = self.cum[i + 1] - self.cum[i];
        let t = if len > 0.0 {
            (s - self.cum[i]) / len
        } else {
            0.0
        };
        (i, t.clamp(0.0, 1.0))
    }

    /// The point at arc length `s`.
    pub fn point_at(&self, s: f64) -> Point2<f64> {
        if self.points.len() < 2 {
            return self.points.first().copied().unwrap_or_else(Point2::origin);
        }
        let (i, t) = self.locate(s);
        self.points[i] + (self.points[i + 1] - self.points[i]) * t
    }

    /// The part of the branch from arc length `a` to `b` (reversed when `b < a`), with
    /// both ends interpolated.
    pub fn slice(&self, a: f64, b: f64) -> Vec<Point2<f64>> {
        let (lo, hi) = (a.min(b), a.max(b));
        let mut out = vec![self.point_at(lo)];
        for (p, c) in self.points.iter().zip(&self.cum) {
            if *c > lo && *c < hi {
                out.push(*p);
            }
        }
        out.push(self.point_at(hi));
        if b < a {
            out.reverse();
        }
        out
    }

    /// Unit direction of travel at arc length `s`.
    pub fn tangent_at(&self, s: f64) -> Vector2<f64> {
        if self.points.len() < 2 {
            return Vector2::x();
        }
        let (i, _) = self.locate(s);
        (self.points[i + 1] - self.points[i]).normalize()
    }
}

impl TrackGraph {
    /// Builds the graph of a track. `labels` are the branches' ids in the source file (one
    /// per path); without them branches are numbered from 1. Errors name the node or branch.
    pub fn from_track(
        track: &Track,
        labels: Option<&[u32]>,
        opts: GraphOptions,
    ) -> Result<Self, EvaluateError> {
        if !(track.width.is_finite() && track.width > 0.0) {
            return Err(EvaluateError::config(
                "track width",
                "finite and > 0",
                track.width,
            ));
        }
        if track.paths.is_empty() {
            return Err(EvaluateError::broken("the track has no branch"));
        }
        if let Some(l) = labels
            && l.len() != track.paths.len()
        {
            return Err(EvaluateError::broken(format!(
                "{} branch labels for {} branches",
                l.len(),
                track.paths.len()
            )));
        }
        let mut warnings = Vec::new();
        // 1. Polylines, dropping repeated vertices.
        let mut polys: Vec<(u32, u32, u32, Vec<Point2<f64>>)> = Vec::new();
        for (k, p) in track.paths.iter().enumerate() {
            let label = labels.map_or(k as u32 + 1, |l| l[k]);
            let pts = p.polyline(opts.arc_step_m);
            if pts.iter().any(|q| !(q.x.is_finite() && q.y.is_finite())) {
                return Err(EvaluateError::broken(format!(
                    "branch {label} ({} -> {}) has a point that is not finite",
                    p.from, p.to
                )));
            }
            let mut clean: Vec<Point2<f64>> = Vec::with_capacity(pts.len());
            for q in pts {
                if clean.last().is_none_or(|l| (l - q).norm() > 1e-9) {
                    clean.push(q);
                }
            }
            if clean.len() < 2 {
                warnings.push(format!(
                    "branch {label} ({} -> {}) has fewer than 2 distinct points: left out",
                    p.from, p.to
                ));
                continue;
            }
            polys.push((label, p.from, p.to, clean));
        }
        if polys.is_empty() {
            return Err(EvaluateError::broken("no branch has 2 or more points"));
        }
        // 2. Nodes at the mean of the branch ends that name them.
        let mut ends: BTreeMap<u32, Vec<(u32, Point2<f64>)>> = BTreeMap::new();
        for (label, from, to, pts) in &polys {
            ends.entry(*from).or_default().push((*label, pts[0]));
            ends.entry(*to)
                .or_default()
                .push((*label, *pts.last().expect("2+ points")));
        }
        let mut index_of: BTreeMap<u32, usize> = BTreeMap::new();
        let mut nodes = Vec::new();
        for (&id, list) in &ends {
            let mean = list
                .iter()
                .fold(Vector2::zeros(), |acc, (_, p)| acc + p.coords)
                / list.len() as f64;
            let position = Point2::from(mean);
            for (label, p) in list {
                let gap = (p - position).norm();
                if gap > opts.join_m {
                    let others: Vec<String> = list
                        .iter()
                        .filter(|(l, _)| l != label)
                        .map(|(l, q)| {
                            format!("branch {l} at ({:.1}, {:.1}) cm", q.x * 100.0, q.y * 100.0)
                        })
                        .collect();
                    return Err(EvaluateError::broken(format!(
                        "node {id}: branch {label} ends at ({:.1}, {:.1}) cm, {:.1} cm from the node's other ends ({}); a wrong node id?",
                        p.x * 100.0,
                        p.y * 100.0,
                        gap * 100.0,
                        others.join(", ")
                    )));
                }
                if gap > opts.warn_gap_m {
                    warnings.push(format!(
                        "node {id}: branch {label} ends {:.1} cm from the node; joined",
                        gap * 100.0
                    ));
                }
            }
            index_of.insert(id, nodes.len());
            nodes.push(Node {
                id,
                position,
                branches: vec![],
            });
        }
        // 3. Branches joined to their nodes.
        let mut branches = Vec::with_capacity(polys.len());
        for (label, from, to, mut pts) in polys {
            let (a, b) = (index_of[&from], index_of[&to]);
            snap_end(&mut pts, nodes[a].position, true);
            snap_end(&mut pts, nodes[b].position, false);
            let cum = cumulative(&pts);
            let k = branches.len();
            nodes[a].branches.push(k);
            if b != a {
                nodes[b].branches.push(k);
            }
            branches.push(Branch {
                label,
                from: a,
                to: b,
                points: pts,
                cum,
            });
        }
        let pick = |id: Option<u32>, what: &str, default: u32| -> Result<usize, EvaluateError> {
            let id = id.unwrap_or(default);
            index_of.get(&id).copied().ok_or_else(|| {
                EvaluateError::broken(format!("the {what} node {id} is not a node of the track"))
            })
        };
        let first = track.paths.first().map_or(0, |p| p.from);
        let last = track.paths.last().map_or(0, |p| p.to);
        let start = pick(track.start, "start", first)?;
        let finish = pick(track.finish, "finish", last)?;
        let dist = all_pairs(&nodes, &branches);
        let mut g = TrackGraph {
            nodes,
            branches,
            width: track.width,
            start,
            finish,
            dist,
            warnings,
        };
        g.check_course()?;
        g.check_dangling(opts);
        Ok(g)
    }

    /// The same graph with another start and finish (node ids).
    pub fn with_course(mut self, start_id: u32, finish_id: u32) -> Result<Self, EvaluateError> {
        let find = |g: &Self, id: u32, what: &str| {
            g.node_index(id).ok_or_else(|| {
                EvaluateError::broken(format!("the {what} node {id} is not a node of the track"))
            })
        };
        self.start = find(&self, start_id, "start")?;
        self.finish = find(&self, finish_id, "finish")?;
        self.check_course()?;
        Ok(self)
    }

    fn check_course(&self) -> Result<(), EvaluateError> {
        if !self.node_distance(self.start, self.finish).is_finite() {
            let n = self.nodes.len();
            let side = |from: usize| -> Vec<usize> {
                (0..n)
                    .filter(|&m| self.node_distance(from, m).is_finite())
                    .collect()
            };
            let (a, b) = (side(self.start), side(self.finish));
            let ids = |v: &[usize]| v.iter().map(|&m| self.nodes[m].id).collect::<Vec<_>>();
            // The likely culprit: an end of one part lying where a node of the other is.
            let mut hint = String::new();
            let ends = a.iter().chain(&b).filter(|&&m| {
                self.nodes[m].branches.len() == 1 && m != self.start && m != self.finish
            });
            let mut best: Option<(f64, usize, usize)> = None;
            for &e in ends {
                let other = if a.contains(&e) { &b } else { &a };
                for &o in other {
                    let d = (self.nodes[e].position - self.nodes[o].position).norm();
                    if best.is_none_or(|x| d < x.0) {
                        best = Some((d, e, o));
                    }
                }
            }
            if let Some((d, e, o)) = best {
                hint = format!(
                    "; node {} (an end) lies {:.1} cm from node {}: the same place under another id?",
                    self.nodes[e].id,
                    d * 100.0,
                    self.nodes[o].id
                );
            }
            return Err(EvaluateError::broken(format!(
                "the finish node {} cannot be reached from the start node {}: the start's part holds nodes {:?}, the finish's {:?}{hint}",
                self.nodes[self.finish].id,
                self.nodes[self.start].id,
                ids(&a),
                ids(&b)
            )));
        }
        Ok(())
    }

    /// Warns about ends that touch another node or branch under a different id (the usual
    /// typo in hand-made ideal files) and about parts not connected to the start.
    fn check_dangling(&mut self, opts: GraphOptions) {
        let n = self.nodes.len();
        for a in 0..n {
            if self.nodes[a].branches.len() != 1 || a == self.start || a == self.finish {
                continue;
            }
            let p = self.nodes[a].position;
            let own = self.nodes[a].branches[0];
            let other_end = if self.branches[own].from == a {
                self.branches[own].to
            } else {
                self.branches[own].from
            };
            let mut best: Option<(f64, usize)> = None;
            for (k, b) in self.branches.iter().enumerate() {
                // Branches that meet this one at its other end are joined to it already
                // (a short stub's end lies close to them by construction).
                if k == own || b.from == other_end || b.to == other_end {
                    continue;
                }
                let d = polyline_distance(&b.points, p);
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, k));
                }
            }
            if let Some((d, k)) = best
                && d < opts.join_m.min(self.width)
            {
                let b = &self.branches[k];
                self.warnings.push(format!(
                    "node {} (end of branch {}) lies {:.1} cm from branch {} ({} -> {}) but is not joined to it: a dangling node id?",
                    self.nodes[a].id,
                    self.branches[own].label,
                    d * 100.0,
                    b.label,
                    self.nodes[b.from].id,
                    self.nodes[b.to].id
                ));
            }
        }
        let cut: Vec<u32> = (0..n)
            .filter(|&b| !self.node_distance(self.start, b).is_finite())
            .map(|b| self.nodes[b].id)
            .collect();
        if !cut.is_empty() {
            self.warnings.push(format!(
                "nodes {cut:?} are not connected to the start node {}",
                self.nodes[self.start].id
            ));
        }
    }

    /// Nodes.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Branches.
    pub fn branches(&self) -> &[Branch] {
        &self.branches
    }

    /// Line width, metres.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Index of the start node.
    pub fn start(&self) -> usize {
        self.start
    }

    /// Index of the finish node.
    pub fn finish(&self) -> usize {
        self.finish
    }

    /// Index of the node with this id.
    pub fn node_index(&self, id: u32) -> Option<usize> {
        self.nodes.iter().position(|n| n.id == id)
    }

    /// Shortest distance along the track between two nodes (indices), metres; infinite when
    /// they are not connected.
    pub fn node_distance(&self, a: usize, b: usize) -> f64 {
        self.dist[a * self.nodes.len() + b]
    }

    /// Things a judge should know about the graph (joined gaps, dangling ids, unconnected
    /// parts).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Total length of all branches, metres.
    pub fn total_length(&self) -> f64 {
        self.branches.iter().map(Branch::length).sum()
    }

    /// Bounding box `(min, max)` of all vertices.
    pub fn bounds(&self) -> (Point2<f64>, Point2<f64>) {
        let mut lo = Point2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for b in &self.branches {
            for p in &b.points {
                lo = lo.inf(p);
                hi = hi.sup(p);
            }
        }
        (lo, hi)
    }

    /// One shortest way along the track from point `s1` of branch `b1` to point `s2` of
    /// branch `b2`, as a polyline (empty when they are not connected).
    pub fn path_between(&self, b1: usize, s1: f64, b2: usize, s2: f64) -> Vec<Point2<f64>> {
        let (x, y) = (&self.branches[b1], &self.branches[b2]);
        let mut best = (f64::INFINITY, None);
        if b1 == b2 {
            best = ((s2 - s1).abs(), None);
        }
        for (n1, a1) in [(x.from, s1), (x.to, x.length() - s1)] {
            for (n2, a2) in [(y.from, s2), (y.to, y.length() - s2)] {
                let d = a1 + self.node_distance(n1, n2) + a2;
                if d < best.0 {
                    best = (d, Some((n1, n2)));
                }
            }
        }
        match best {
            (d, _) if !d.is_finite() => Vec::new(),
            (_, None) => x.slice(s1, s2),
            (_, Some((n1, n2))) => {
                let end = |b: &Branch, n: usize| if n == b.from { 0.0 } else { b.length() };
                let mut out = x.slice(s1, end(x, n1));
                out.extend(self.node_path(n1, n2));
                out.extend(y.slice(end(y, n2), s2));
                out.dedup_by(|a, b| (*a - *b).norm() < 1e-12);
                out
            }
        }
    }

    /// The vertices of one shortest way between two nodes.
    fn node_path(&self, a: usize, b: usize) -> Vec<Point2<f64>> {
        let mut out = vec![self.nodes[a].position];
        let mut at = a;
        for _ in 0..self.branches.len() {
            if at == b {
                break;
            }
            let togo = self.node_distance(at, b);
            let next = self.nodes[at].branches.iter().find_map(|&k| {
                let br = &self.branches[k];
                let other = if br.from == at { br.to } else { br.from };
                let d = br.length() + self.node_distance(other, b);
                (d <= togo + 1e-9 * (1.0 + togo) && other != at).then_some((k, other))
            });
            let Some((k, other)) = next else { break };
            let br = &self.branches[k];
            if br.from == at {
                out.extend(br.points.iter().copied());
            } else {
                out.extend(br.points.iter().rev().copied());
            }
            at = other;
        }
        out
    }

    /// Shortest distance along the track between point `s1` of branch `b1` and point `s2`
    /// of branch `b2`, metres.
    pub fn distance_between(&self, b1: usize, s1: f64, b2: usize, s2: f64) -> f64 {
        let (x, y) = (&self.branches[b1], &self.branches[b2]);
        let mut best = f64::INFINITY;
        if b1 == b2 {
            best = (s2 - s1).abs();
        }
        let ends1 = [(x.from, s1), (x.to, x.length() - s1)];
        let ends2 = [(y.from, s2), (y.to, y.length() - s2)];
        for (n1, a1) in ends1 {
            for (n2, a2) in ends2 {
                best = best.min(a1 + self.node_distance(n1, n2) + a2);
            }
        }
        best
    }
}

/// Makes the polyline start (or end) exactly at `node`.
fn snap_end(pts: &mut Vec<Point2<f64>>, node: Point2<f64>, start: bool) {
    let i = if start { 0 } else { pts.len() - 1 };
    let gap = (pts[i] - node).norm();
    // Closer than 0.1 mm: move the vertex; otherwise add the node as a new vertex, so the
    // drawn shape is kept and the branch reaches its node.
    if gap < 1e-4 {
        pts[i] = node;
    } else if start {
        pts.insert(0, node);
    } else {
        pts.push(node);
    }
}

/// Arc length at each vertex.
pub(crate) fn cumulative(pts: &[Point2<f64>]) -> Vec<f64> {
    let mut cum = Vec::with_capacity(pts.len());
    let mut s = 0.0;
    cum.push(0.0);
    for w in pts.windows(2) {
        s += (w[1] - w[0]).norm();
        cum.push(s);
    }
    cum
}

/// Distance from `p` to a polyline.
pub(crate) fn polyline_distance(pts: &[Point2<f64>], p: Point2<f64>) -> f64 {
    pts.windows(2)
        .map(|w| segment_distance(w[0], w[1], p).0)
        .fold(f64::INFINITY, f64::min)
}

/// Distance from `p` to segment `a`-`b` and the fraction of the closest point.
pub(crate) fn segment_distance(a: Point2<f64>, b: Point2<f64>, p: Point2<f64>) -> (f64, f64) {
    tagtrail_geometry::segment::closest_on_segment(p, a, b)
}

#[derive(PartialEq)]
struct Item(f64, usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        // Reversed: BinaryHeap pops the largest, Dijkstra wants the nearest.
        o.0.total_cmp(&self.0)
    }
}

/// Dijkstra from every node (the graphs are small: tens to hundreds of nodes).
fn all_pairs(nodes: &[Node], branches: &[Branch]) -> Vec<f64> {
    let n = nodes.len();
    let mut adj: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for b in branches {
        if b.from != b.to {
            adj[b.from].push((b.to, b.length()));
            adj[b.to].push((b.from, b.length()));
        }
    }
    let mut dist = vec![f64::INFINITY; n * n];
    for src in 0..n {
        let row = &mut dist[src * n..(src + 1) * n];
        row[src] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push(Item(0.0, src));
        while let Some(Item(d, u)) = heap.pop() {
            if d > row[u] {
                continue;
            }
            for &(v, w) in &adj[u] {
                let nd = d + w;
                if nd < row[v] {
                    row[v] = nd;
                    heap.push(Item(nd, v));
                }
            }
        }
    }
    dist
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use tagtrail_markers::layout::{TrackElement, TrackPath};

    pub(crate) fn line(from: u32, to: u32, pts: &[[f64; 2]]) -> TrackPath {
        TrackPath {
            from,
            to,
            elements: vec![TrackElement::Line(pts.to_vec())],
        }
    }

    /// A square loop 1-2-3-4 of 1 m sides plus a tail 4-5, start 1, finish 5.
    pub(crate) fn square() -> Track {
        Track {
            width: 0.02,
            paths: vec![
                line(1, 2, &[[0.0, 0.0], [1.0, 0.0]]),
                line(2, 3, &[[1.0, 0.0], [1.0, 1.0]]),
                line(3, 4, &[[1.0, 1.0], [0.0, 1.0]]),
                line(4, 1, &[[0.0, 1.0], [0.0, 0.0]]),
                line(4, 5, &[[0.0, 1.0], [-0.5, 1.0]]),
            ],
            start: Some(1),
            finish: Some(5),
        }
    }

    #[test]
    fn distances_follow_the_shortest_way() {
        let g = TrackGraph::from_track(&square(), None, GraphOptions::default()).unwrap();
        let n = |id| g.node_index(id).unwrap();
        assert!((g.node_distance(n(1), n(3)) - 2.0).abs() < 1e-12);
        // 1 -> 4 directly (1 m), then the tail.
        assert!((g.node_distance(n(1), n(5)) - 1.5).abs() < 1e-12);
        // Middle of branch 1->2 to middle of 3->4: one way 1.0+0.5+0.5 both ways round = 2.
        assert!((g.distance_between(0, 0.5, 2, 0.5) - 2.0).abs() < 1e-12);
        assert!((g.distance_between(0, 0.2, 0, 0.7) - 0.5).abs() < 1e-12);
        let b = &g.branches()[1];
        assert!((b.point_at(0.25) - Point2::new(1.0, 0.25)).norm() < 1e-12);
        assert!(g.warnings().is_empty(), "{:?}", g.warnings());
    }

    #[test]
    fn gaps_are_joined_and_broken_ids_are_reported() {
        let mut t = square();
        // Branch 2->3 stops 1 cm short of node 3: joined silently (warn above 2 cm).
        t.paths[1] = line(2, 3, &[[1.0, 0.0], [1.0, 0.99]]);
        let g = TrackGraph::from_track(&t, None, GraphOptions::default()).unwrap();
        assert_eq!(g.branches()[1].points.len(), 3);
        assert!(g.warnings().is_empty());
        // The tail names a node that does not exist elsewhere: finish unreachable.
        let mut t = square();
        t.paths[4] = line(9, 5, &[[0.0, 1.0], [-0.5, 1.0]]);
        let e = TrackGraph::from_track(&t, None, GraphOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cannot be reached")
                && e.contains("node 9 (an end) lies 0.0 cm from node 4"),
            "{e}"
        );
        // A stub whose end touches the loop under a different id: warning.
        let mut t = square();
        t.paths.push(line(6, 7, &[[0.5, 0.5], [0.5, 0.005]]));
        let e = TrackGraph::from_track(&t, None, GraphOptions::default()).unwrap();
        assert!(
            e.warnings()
                .iter()
                .any(|w| w.contains("node 7") && w.contains("not joined")),
            "{:?}",
            e.warnings()
        );
        // Two branches that name the same node 40 cm apart.
        let mut t = square();
        t.paths[4] = line(2, 5, &[[0.0, 1.4], [-0.5, 1.0]]);
        let e = TrackGraph::from_track(&t, None, GraphOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("node 2") && e.contains("wrong node id"), "{e}");
    }
}
