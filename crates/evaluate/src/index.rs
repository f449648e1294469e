//! Nearest points on the track, fast: a uniform grid whose cells list every segment that
//! comes within the search radius of the cell. A query looks at one cell, so its cost does
//! not grow with the size of the track; points farther than the radius fall back to a scan.

use nalgebra::{Point2, Vector2};

use crate::graph::TrackGraph;

/// Cell side, metres. 2 cm keeps the lists short (~30 segments near a line for an 8 cm
/// radius) while the grid of a 6 ft arena stays ~10k cells.
const CELL: f64 = 0.02;

/// A point on a branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Branch index.
    pub branch: usize,
    /// Arc length along the branch, metres.
    pub s: f64,
    /// Distance from the query point, metres.
    pub distance: f64,
    /// The point on the branch.
    pub point: Point2<f64>,
}

#[derive(Debug, Clone, Copy)]
struct Seg {
    a: Point2<f64>,
    d: Vector2<f64>,
    inv_len2: f64,
    s0: f64,
    len: f64,
    branch: u32,
    index: u32,
}

/// The search structure of one track graph; shared by all runs.
#[derive(Debug, Clone)]
pub struct SegmentIndex {
    segs: Vec<Seg>,
    origin: Point2<f64>,
    nx: usize,
    ny: usize,
    /// CSR: cell `c` lists `items[offsets[c]..offsets[c + 1]]`, sorted by segment number,
    /// so the segments of one branch come in order along it.
    offsets: Vec<u32>,
    items: Vec<u32>,
    radius: f64,
}

impl SegmentIndex {
    /// Indexes every segment of `graph` for queries within `radius` metres.
    pub fn new(graph: &TrackGraph, radius: f64) -> Self {
        let mut segs = Vec::new();
        for (bi, b) in graph.branches().iter().enumerate() {
            for (i, w) in b.points.windows(2).enumerate() {
                let d = w[1] - w[0];
                let l2 = d.norm_squared();
                segs.push(Seg {
                    a: w[0],
                    d,
                    inv_len2: if l2 > 0.0 { 1.0 / l2 } else { 0.0 },
                    s0: b.cum[i],
                    len: l2.sqrt(),
                    branch: bi as u32,
                    index: i as u32,
                });
            }
        }
        let (lo, hi) = graph.bounds();
        let margin = radius + CELL;
        let origin = lo - Vector2::repeat(margin);
        let nx = (((hi.x - lo.x) + 2.0 * margin) / CELL).ceil() as usize + 1;
        let ny = (((hi.y - lo.y) + 2.0 * margin) / CELL).ceil() as usize + 1;
        // A segment belongs to a cell if it comes within radius of some point of the cell;
        // tested conservatively against the cell's circumscribed circle.
        let reach = radius + CELL * std::f64::consts::FRAC_1_SQRT_2;
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for (k, s) in segs.iter().enumerate() {
            let b = s.a + s.d;
            let x0 = ((s.a.x.min(b.x) - reach - origin.x) / CELL)
                .floor()
                .max(0.0) as usize;
            let x1 = (((s.a.x.max(b.x) + reach - origin.x) / CELL).floor() as usize).min(nx - 1);
            let y0 = ((s.a.y.min(b.y) - reach - origin.y) / CELL)
                .floor()
                .max(0.0) as usize;
            let y1 = (((s.a.y.max(b.y) + reach - origin.y) / CELL).floor() as usize).min(ny - 1);
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    let c = Point2::new(
                        origin.x + (cx as f64 + 0.5) * CELL,
                        origin.y + (cy as f64 + 0.5) * CELL,
                    );
                    if seg_dist2(s, c).0 <= reach * reach {
                        lists[cy * nx + cx].push(k as u32);
                    }
                }
            }
        }
        let mut offsets = Vec::with_capacity(nx * ny + 1);
        let mut items = Vec::new();
        offsets.push(0);
        for l in lists {
            items.extend(l);
            offsets.push(items.len() as u32);
        }
        SegmentIndex {
            segs,
            origin,
            nx,
            ny,
            offsets,
            items,
            radius,
        }
    }

    /// The search radius, metres.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    fn cell_items(&self, p: Point2<f64>) -> &[u32] {
        let fx = (p.x - self.origin.x) / CELL;
        let fy = (p.y - self.origin.y) / CELL;
        if !(fx >= 0.0 && fy >= 0.0) {
            return &[];
        }
        let (cx, cy) = (fx as usize, fy as usize);
        if cx >= self.nx || cy >= self.ny {
            return &[];
        }
        let c = cy * self.nx + cx;
        &self.items[self.offsets[c] as usize..self.offsets[c + 1] as usize]
    }

    /// Candidates for `p` into `out` (cleared first): on each branch within the radius, every
    /// local minimum of the distance along the branch, nearest first, at most `max`.
    pub fn candidates(&self, p: Point2<f64>, max: usize, out: &mut Vec<Candidate>) {
        out.clear();
        let r2 = self.radius * self.radius;
        let items = self.cell_items(p);
        // Walk the cell's segments in order; a run of consecutive segments of one branch is
        // one stretch of line near p, and its local minima are the candidates.
        let mut prev: Option<(u32, u32, f64)> = None; // (branch, index, d2) of the last one kept
        let mut pending: Option<(Candidate, f64)> = None; // a minimum waiting for its successor
        for &k in items {
            let s = &self.segs[k as usize];
            let (d2, t) = seg_dist2(s, p);
            if d2 > r2 {
                continue;
            }
            let follows = prev.is_some_and(|(b, i, _)| b == s.branch && i + 1 == s.index);
            let prev_d2 = if follows {
                prev.map_or(f64::INFINITY, |x| x.2)
            } else {
                f64::INFINITY
            };
            if let Some((c, d2p)) = pending.take() {
                // The pending one is a minimum unless this, its successor, is nearer.
                if !(follows && d2 < d2p) {
                    out.push(c);
                }
            }
            if d2 < prev_d2 {
                let point = s.a + s.d * t;
                pending = Some((
                    Candidate {
                        branch: s.branch as usize,
                        s: s.s0 + t * s.len,
                        distance: d2.sqrt(),
                        point,
                    },
                    d2,
                ));
            }
            prev = Some((s.branch, s.index, d2));
        }
        if let Some((c, _)) = pending {
            out.push(c);
        }
        // Ties (a junction: the same point on two branches) in branch order, as the cell
        // lists them; the unstable sort is several times cheaper on these few items.
        out.sort_unstable_by(|a, b| {
            a.distance
                .total_cmp(&b.distance)
                .then(a.branch.cmp(&b.branch))
                .then(a.s.total_cmp(&b.s))
        });
        out.truncate(max);
    }

    /// The nearest point among the segments listed in `p`'s cell: (squared distance,
    /// fraction, segment).
    fn nearest_in_cell(&self, p: Point2<f64>) -> Option<(f64, f64, &Seg)> {
        let mut best: Option<(f64, f64, &Seg)> = None;
        for &k in self.cell_items(p) {
            let s = &self.segs[k as usize];
            let (d2, t) = seg_dist2(s, p);
            if best.is_none_or(|b| d2 < b.0) {
                best = Some((d2, t, s));
            }
        }
        best
    }

    /// The nearest point within the radius, if any: `candidates(p, 1, ..)`'s first, without
    /// collecting every branch's minima (what the registration's iterations need).
    pub fn nearest_within(&self, p: Point2<f64>) -> Option<Candidate> {
        let (d2, t, s) = self
            .nearest_in_cell(p)
            .filter(|b| b.0 <= self.radius * self.radius)?;
        Some(candidate(s, d2, t))
    }

    /// The nearest point of the whole track (exact; scans every segment when nothing lies
    /// within the radius).
    pub fn nearest(&self, p: Point2<f64>) -> Candidate {
        let mut best = self.nearest_in_cell(p);
        if best.is_none_or(|b| b.0 > self.radius * self.radius) {
            for s in &self.segs {
                let (d2, t) = seg_dist2(s, p);
                if best.is_none_or(|b| d2 < b.0) {
                    best = Some((d2, t, s));
                }
            }
        }
        let (d2, t, s) = best.expect("a graph has at least one segment");
        candidate(s, d2, t)
    }

    /// Unit normal of the segment under a candidate, and whether the candidate is at an end
    /// of its segment (a corner, where a point-to-line residual would be wrong).
    pub(crate) fn normal_at(&self, graph: &TrackGraph, c: &Candidate) -> (Vector2<f64>, bool) {
        let b = &graph.branches()[c.branch];
        let (i, t) = b.locate(c.s);
        let d = b.points[i + 1] - b.points[i];
        let n = Vector2::new(-d.y, d.x).normalize();
        (n, t <= 1e-9 || t >= 1.0 - 1e-9)
    }
}

/// The candidate at fraction `t` of segment `s`, `d2` (squared) from the query.
fn candidate(s: &Seg, d2: f64, t: f64) -> Candidate {
    Candidate {
        branch: s.branch as usize,
        s: s.s0 + t * s.len,
        distance: d2.sqrt(),
        point: s.a + s.d * t,
    }
}

/// Squared distance from `p` to the segment and the fraction of the closest point.
#[inline]
fn seg_dist2(s: &Seg, p: Point2<f64>) -> (f64, f64) {
    let ap = p - s.a;
    let t = (ap.dot(&s.d) * s.inv_len2).clamp(0.0, 1.0);
    let q = ap - s.d * t;
    (q.norm_squared(), t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::GraphOptions;
    use crate::graph::tests::{line, square};

    #[test]
    fn candidates_are_local_minima_per_branch_and_nearest_is_exact() {
        let g = TrackGraph::from_track(&square(), None, GraphOptions::default()).unwrap();
        let idx = SegmentIndex::new(&g, 0.08);
        let mut c = Vec::new();
        idx.candidates(Point2::new(0.5, 0.03), 8, &mut c);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].branch, 0);
        assert!((c[0].s - 0.5).abs() < 1e-12 && (c[0].distance - 0.03).abs() < 1e-12);
        // Near the corner at node 2 both branches are candidates.
        idx.candidates(Point2::new(0.98, 0.03), 8, &mut c);
        assert_eq!(c.len(), 2, "{c:?}");
        // Far away: no candidate, but the nearest point is still found.
        idx.candidates(Point2::new(0.5, 0.5), 8, &mut c);
        assert!(c.is_empty());
        assert!((idx.nearest(Point2::new(0.5, 0.4)).distance - 0.4).abs() < 1e-12);
    }

    #[test]
    fn a_hairpin_on_one_branch_gives_two_candidates() {
        let t = tagtrail_markers::layout::Track {
            width: 0.02,
            paths: vec![line(
                1,
                2,
                &[[0.0, 0.0], [1.0, 0.0], [1.0, 0.05], [0.0, 0.05]],
            )],
            start: Some(1),
            finish: Some(2),
        };
        let g = TrackGraph::from_track(&t, None, GraphOptions::default()).unwrap();
        let idx = SegmentIndex::new(&g, 0.08);
        let mut c = Vec::new();
        idx.candidates(Point2::new(0.5, 0.02), 8, &mut c);
        assert_eq!(c.len(), 2, "{c:?}");
        assert!((c[0].s - 0.5).abs() < 1e-12);
        assert!((c[1].s - 1.55).abs() < 1e-12);
    }
}
