//! Step 5: the skeleton as a graph of pixel chains, cleaned: short spurs (thinning artefacts
//! at corners and blobs) are pruned, branches that are not line (their pixels far thicker
//! than the line: start/finish bars) are removed, ends inside such blobs are trimmed, and
//! nodes left with two branches are merged away.

use super::skeleton::neighbours;

/// A node: a cluster of skeleton pixels with other than two neighbours.
#[derive(Debug, Clone)]
pub(crate) struct PNode {
    /// Position, working pixels (x, y).
    pub pos: (f64, f64),
    /// Largest half-width among its pixels, working pixels.
    pub edt: f64,
    pub alive: bool,
    /// The end was trimmed out of a thick blob (a bar).
    pub in_blob: bool,
}

/// A branch: the chain of pixels between two nodes (node pixels excluded).
#[derive(Debug, Clone)]
pub(crate) struct PEdge {
    pub a: usize,
    pub b: usize,
    pub pixels: Vec<usize>,
    pub alive: bool,
}

#[derive(Debug, Clone, Default)]
pub(crate) struct PixGraph {
    pub nodes: Vec<PNode>,
    pub edges: Vec<PEdge>,
    pub w: usize,
}

/// What the cleaning removed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Cleaning {
    pub spurs: usize,
    pub thick: usize,
    pub trimmed_ends: usize,
}

fn xy(i: usize, w: usize) -> (f64, f64) {
    ((i % w) as f64, (i / w) as f64)
}

impl PixGraph {
    /// Traces the skeleton into nodes and chains.
    pub(crate) fn trace(skel: &[bool], w: usize, h: usize, edt: &[f32]) -> Self {
        let deg = |i: usize| neighbours(skel, w, h, i).len();
        let is_node: Vec<bool> = (0..skel.len()).map(|i| skel[i] && deg(i) != 2).collect();
        let mut node_of = vec![usize::MAX; skel.len()];
        let mut g = PixGraph {
            w,
            ..Default::default()
        };
        for s in 0..skel.len() {
            if !is_node[s] || node_of[s] != usize::MAX {
                continue;
            }
            let id = g.nodes.len();
            let (mut sx, mut sy, mut n, mut e) = (0.0, 0.0, 0.0, 0.0f64);
            let mut stack = vec![s];
            node_of[s] = id;
            while let Some(i) = stack.pop() {
                let (x, y) = xy(i, w);
                sx += x;
                sy += y;
                n += 1.0;
                e = e.max(edt[i] as f64);
                for j in neighbours(skel, w, h, i) {
                    if is_node[j] && node_of[j] == usize::MAX {
                        node_of[j] = id;
                        stack.push(j);
                    }
                }
            }
            g.nodes.push(PNode {
                pos: (sx / n, sy / n),
                edt: e,
                alive: true,
                in_blob: false,
            });
        }
        let mut visited = vec![false; skel.len()];
        let mut direct = std::collections::HashSet::new();
        for s in 0..skel.len() {
            if !is_node[s] {
                continue;
            }
            let a = node_of[s];
            for q in neighbours(skel, w, h, s) {
                if is_node[q] {
                    let b = node_of[q];
                    if b != a && direct.insert((a.min(b), a.max(b))) {
                        g.edges.push(PEdge {
                            a,
                            b,
                            pixels: vec![],
                            alive: true,
                        });
                    }
                    continue;
                }
                if visited[q] {
                    continue;
                }
                let (mut prev, mut cur) = (s, q);
                let mut chain = vec![q];
                visited[q] = true;
                let end = loop {
                    let nb = neighbours(skel, w, h, cur);
                    // A node pixel ends the chain; pixels of the start node only once
                    // the chain has left it (its first pixel may touch two of them).
                    if let Some(&n) = nb.iter().find(|&&n| {
                        n != prev && is_node[n] && (node_of[n] != a || chain.len() >= 3)
                    }) {
                        break Some(node_of[n]);
                    }
                    match nb
                        .iter()
                        .find(|&&n| n != prev && !visited[n] && !is_node[n])
                    {
                        Some(&n) => {
                            visited[n] = true;
                            chain.push(n);
                            prev = cur;
                            cur = n;
                        }
                        None => break nb.iter().find(|&&n| is_node[n]).map(|&n| node_of[n]),
                    }
                };
                if let Some(b) = end
                    && !(b == a && chain.len() < 3)
                {
                    g.edges.push(PEdge {
                        a,
                        b,
                        pixels: chain,
                        alive: true,
                    });
                }
            }
        }
        // Closed loops without any node.
        for s in 0..skel.len() {
            if !skel[s] || is_node[s] || visited[s] {
                continue;
            }
            let id = g.nodes.len();
            g.nodes.push(PNode {
                pos: xy(s, w),
                edt: edt[s] as f64,
                alive: true,
                in_blob: false,
            });
            visited[s] = true;
            let (mut prev, mut cur) = (s, s);
            let mut chain = vec![];
            loop {
                let next = neighbours(skel, w, h, cur)
                    .into_iter()
                    .find(|&n| n != prev && !visited[n]);
                match next {
                    Some(n) => {
                        visited[n] = true;
                        chain.push(n);
                        prev = cur;
                        cur = n;
                    }
                    None => break,
                }
            }
            if chain.len() >= 3 {
                g.edges.push(PEdge {
                    a: id,
                    b: id,
                    pixels: chain,
                    alive: true,
                });
            }
        }
        g
    }

    pub(crate) fn degree(&self, n: usize) -> usize {
        self.edges
            .iter()
            .filter(|e| e.alive)
            .map(|e| (e.a == n) as usize + (e.b == n) as usize)
            .sum()
    }

    /// Length of an edge, working pixels (node to node through its pixels).
    pub(crate) fn length(&self, e: &PEdge) -> f64 {
        let pts = self.points(e);
        pts.windows(2)
            .map(|p| ((p[1].0 - p[0].0).powi(2) + (p[1].1 - p[0].1).powi(2)).sqrt())
            .sum()
    }

    /// The edge's points from node `a` to node `b`, working pixels.
    pub(crate) fn points(&self, e: &PEdge) -> Vec<(f64, f64)> {
        let mut v = Vec::with_capacity(e.pixels.len() + 2);
        v.push(self.nodes[e.a].pos);
        v.extend(e.pixels.iter().map(|&i| xy(i, self.w)));
        v.push(self.nodes[e.b].pos);
        v
    }

    /// Whether an edge has the line's width along most of it: at least half its pixels with
    /// a half-width between 0.75 and 1.3 times `h0`. A real stub does; a thinning spur into
    /// the corner of a blob narrows steadily to nothing.
    fn line_like(&self, e: &PEdge, edt: &[f32], h0: f64) -> bool {
        if e.pixels.is_empty() {
            return false;
        }
        let ok = e
            .pixels
            .iter()
            .filter(|&&i| {
                let v = edt[i] as f64 - 0.5;
                v >= 0.75 * h0 && v <= 1.3 * h0
            })
            .count();
        2 * ok >= e.pixels.len()
    }

    /// Prunes spurs: an edge from an end node to a junction shorter than the junction's
    /// half-width plus `h0`, and not of the line's width, lies inside a blob (a thinning
    /// artefact at a corner, a bar or a solid square).
    fn prune(&mut self, edt: &[f32], h0: f64) -> usize {
        let mut removed = 0;
        loop {
            let mut any = false;
            for k in 0..self.edges.len() {
                if !self.edges[k].alive {
                    continue;
                }
                let (a, b) = (self.edges[k].a, self.edges[k].b);
                let (da, db) = (self.degree(a), self.degree(b));
                let (end, junction) = match (da, db) {
                    (1, d) if d >= 3 => (a, b),
                    (d, 1) if d >= 3 => (b, a),
                    _ => continue,
                };
                let short = self.length(&self.edges[k]) < self.nodes[junction].edt + h0;
                if short && !self.line_like(&self.edges[k], edt, h0) {
                    self.edges[k].alive = false;
                    self.nodes[end].alive = false;
                    removed += 1;
                    any = true;
                }
            }
            self.merge();
            if !any {
                return removed;
            }
        }
    }

    /// Merges away nodes with exactly two edge ends (not a loop on itself).
    fn merge(&mut self) {
        for n in 0..self.nodes.len() {
            if !self.nodes[n].alive || self.degree(n) != 2 {
                continue;
            }
            let ks: Vec<usize> = (0..self.edges.len())
                .filter(|&k| self.edges[k].alive && (self.edges[k].a == n || self.edges[k].b == n))
                .collect();
            if ks.len() != 2 {
                continue; // a loop through this node only
            }
            let (e1, e2) = (self.edges[ks[0]].clone(), self.edges[ks[1]].clone());
            // Orient e1 to end at n and e2 to start at n.
            let (a, mut p1) = if e1.b == n {
                (e1.a, e1.pixels.clone())
            } else {
                (e1.b, rev(&e1.pixels))
            };
            let (b, p2) = if e2.a == n {
                (e2.b, e2.pixels.clone())
            } else {
                (e2.a, rev(&e2.pixels))
            };
            // The node's own position stays as a vertex (nearest pixel).
            let (x, y) = self.nodes[n].pos;
            p1.push(y.round() as usize * self.w + x.round() as usize);
            p1.extend(p2);
            self.edges[ks[0]].alive = false;
            self.edges[ks[1]].alive = false;
            self.nodes[n].alive = false;
            self.edges.push(PEdge {
                a,
                b,
                pixels: p1,
                alive: true,
            });
        }
    }

    /// The whole cleaning, in order.
    pub(crate) fn clean(&mut self, edt: &[f32], h0: f64, thick: f64) -> Cleaning {
        let mut c = Cleaning {
            spurs: self.prune(edt, h0),
            ..Default::default()
        };
        // Branches that are not line: most of their pixels far thicker than the line.
        for k in 0..self.edges.len() {
            if !self.edges[k].alive || self.edges[k].pixels.is_empty() {
                continue;
            }
            let mut v: Vec<f32> = self.edges[k].pixels.iter().map(|&i| edt[i]).collect();
            v.sort_by(f32::total_cmp);
            if v[v.len() / 2] as f64 > thick * h0 {
                self.edges[k].alive = false;
                c.thick += 1;
            }
        }
        for n in 0..self.nodes.len() {
            if self.nodes[n].alive && self.degree(n) == 0 {
                self.nodes[n].alive = false;
            }
        }
        self.merge();
        // Ends left inside a blob: trim their thick pixels, so the line ends where the blob
        // begins.
        for k in 0..self.edges.len() {
            if !self.edges[k].alive {
                continue;
            }
            for from_a in [true, false] {
                let e = &self.edges[k];
                let end = if from_a { e.a } else { e.b };
                if self.degree(end) != 1 || self.nodes[end].edt <= 1.25 * h0 {
                    continue;
                }
                let mut px = if from_a {
                    e.pixels.clone()
                } else {
                    rev(&e.pixels)
                };
                let cut = px
                    .iter()
                    .position(|&i| edt[i] as f64 <= 1.25 * h0)
                    .unwrap_or(px.len());
                if cut + 2 >= px.len() {
                    continue;
                }
                let new_end = px[cut];
                px.drain(..=cut);
                self.nodes[end].pos = xy(new_end, self.w);
                self.nodes[end].edt = edt[new_end] as f64;
                self.nodes[end].in_blob = true;
                self.edges[k].pixels = if from_a { px } else { rev(&px) };
                c.trimmed_ends += 1;
            }
        }
        c.spurs += self.prune(edt, h0);
        c
    }
}

fn rev(v: &[usize]) -> Vec<usize> {
    v.iter().rev().copied().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::extract::distance::distance_transform;
    use crate::extract::skeleton::skeletonize;

    /// A plus sign with arms of unequal length and a thick square bar at one end.
    #[test]
    fn a_cross_and_a_bar_become_four_branches() {
        let (w, h) = (120, 120);
        let mut m = vec![false; w * h];
        let mut fill = |x0: usize, y0: usize, x1: usize, y1: usize| {
            for y in y0..y1 {
                for x in x0..x1 {
                    m[y * w + x] = true;
                }
            }
        };
        fill(10, 55, 110, 62); // horizontal line, 7 px wide
        fill(56, 10, 63, 110); // vertical line
        fill(100, 40, 116, 78); // a thick bar at the right end
        let edt = distance_transform(&m, w, h);
        skeletonize(&mut m, w, h);
        let mut g = PixGraph::trace(&m, w, h, &edt);
        let c = g.clean(&edt, 3.5, 1.6);
        let alive: Vec<&PEdge> = g.edges.iter().filter(|e| e.alive).collect();
        assert_eq!(alive.len(), 4, "{c:?}");
        let junctions: Vec<&PNode> = g
            .nodes
            .iter()
            .enumerate()
            .filter(|(i, n)| n.alive && g.degree(*i) == 4)
            .map(|(_, n)| n)
            .collect();
        assert_eq!(junctions.len(), 1);
        assert!((junctions[0].pos.0 - 59.0).abs() < 1.5 && (junctions[0].pos.1 - 58.0).abs() < 1.5);
        // The right arm ends near the bar's left edge, not inside it.
        let bar_end = g
            .nodes
            .iter()
            .find(|n| n.alive && n.in_blob)
            .expect("a trimmed end");
        assert!(
            bar_end.pos.0 > 93.0 && bar_end.pos.0 < 103.0,
            "{:?}",
            bar_end.pos
        );
    }
}
