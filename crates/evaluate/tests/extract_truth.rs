//! Ideal from image, on a drawing whose truth is known: the built-in arena's track drawn at
//! 25 px/cm (2 cm line, flat ends, joints rounded), with a start bar, a solid square on a
//! crossing and distractors. The graph must come out with the right junctions and branches,
//! and every centre-line point within 0.1 cm of the true centre-line.

use nalgebra::Point2;
use tagtrail_evaluate::compare::compare;
use tagtrail_evaluate::extract::{ExtractConfig, centre_offsets, extract_track};
use tagtrail_evaluate::{GraphOptions, Similarity, TrackGraph};
use tagtrail_image::GrayImage;

const SIZE: f64 = 1.8288;
const PX_PER_M: f64 = 2500.0;

struct Canvas {
    n: usize,
    cover: Vec<f32>,
}

impl Canvas {
    fn px(&self, i: usize) -> Point2<f64> {
        // Pixel centre convention: (qx + 0.5) / scale, y up.
        let (qx, qy) = ((i % self.n) as f64, (i / self.n) as f64);
        Point2::new((qx + 0.5) / PX_PER_M, SIZE - (qy + 0.5) / PX_PER_M)
    }

    fn region(&self, lo: Point2<f64>, hi: Point2<f64>) -> impl Iterator<Item = usize> + '_ {
        let n = self.n as f64;
        let x0 = ((lo.x * PX_PER_M).floor().max(0.0)) as usize;
        let x1 = ((hi.x * PX_PER_M).ceil().min(n - 1.0)) as usize;
        let y0 = (((SIZE - hi.y) * PX_PER_M).floor().max(0.0)) as usize;
        let y1 = (((SIZE - lo.y) * PX_PER_M).ceil().min(n - 1.0)) as usize;
        (y0..=y1).flat_map(move |y| (x0..=x1).map(move |x| y * self.n + x))
    }

    /// A stroke of half-width `hw` along segment a-b; `cap_a`/`cap_b` false = flat end there.
    fn segment(&mut self, a: Point2<f64>, b: Point2<f64>, hw: f64, round_a: bool, round_b: bool) {
        let lo = a.inf(&b) - nalgebra::Vector2::repeat(hw + 0.002);
        let hi = a.sup(&b) + nalgebra::Vector2::repeat(hw + 0.002);
        let d = b - a;
        let l2 = d.norm_squared();
        let idx: Vec<usize> = self.region(lo, hi).collect();
        for i in idx {
            let p = self.px(i);
            let t = (p - a).dot(&d) / l2;
            let dist = if (0.0..=1.0).contains(&t) {
                (a + d * t - p).norm()
            } else if (t < 0.0 && round_a) || (t > 1.0 && round_b) {
                (a + d * t.clamp(0.0, 1.0) - p).norm()
            } else {
                // Flat end: the ink stops at the end's perpendicular, antialiased along it.
                let beyond = if t < 0.0 { -t } else { t - 1.0 } * l2.sqrt();
                let side = (a + d * t - p).norm();
                if side > hw {
                    f64::INFINITY
                } else {
                    hw + beyond
                }
            };
            let c = (0.5 + (hw - dist) * PX_PER_M).clamp(0.0, 1.0) as f32;
            self.cover[i] = self.cover[i].max(c);
        }
    }

    /// An axis-aligned filled rectangle, exact area coverage.
    fn rect(&mut self, lo: Point2<f64>, hi: Point2<f64>) {
        let idx: Vec<usize> = self.region(lo, hi).collect();
        let h = 0.5 / PX_PER_M;
        for i in idx {
            let p = self.px(i);
            let ox = ((p.x + h).min(hi.x) - (p.x - h).max(lo.x)).max(0.0) * PX_PER_M;
            let oy = ((p.y + h).min(hi.y) - (p.y - h).max(lo.y)).max(0.0) * PX_PER_M;
            self.cover[i] = self.cover[i].max((ox * oy) as f32);
        }
    }

    fn image(&self) -> GrayImage {
        let data = self
            .cover
            .iter()
            .map(|c| (250.0 - 220.0 * c).round() as u8)
            .collect();
        GrayImage::from_vec(self.n, self.n, data).unwrap()
    }
}

fn truth() -> TrackGraph {
    let track = tagtrail_markers::builtin::builtin_arena().track.unwrap();
    TrackGraph::from_track(&track, None, GraphOptions::default()).unwrap()
}

fn drawing(g: &TrackGraph) -> GrayImage {
    let n = (SIZE * PX_PER_M).round() as usize;
    let mut c = Canvas {
        n,
        cover: vec![0.0; n * n],
    };
    let hw = g.width() / 2.0;
    let free = |node: usize| g.nodes()[node].branches.len() == 1;
    for b in g.branches() {
        let m = b.points.len() - 1;
        for (i, w) in b.points.windows(2).enumerate() {
            let round_a = !(i == 0 && free(b.from));
            let round_b = !(i + 1 == m && free(b.to));
            c.segment(w[0], w[1], hw, round_a, round_b);
        }
    }
    // The start bar: 5 x 15 cm behind the start node (the line leaves it at its edge).
    let s = g.nodes()[g.start()].position;
    c.rect(
        Point2::new(s.x - 0.05, s.y - 0.075),
        Point2::new(s.x, s.y + 0.075),
    );
    // A solid 3.2 cm square on the crossing at (0.6, 1.25).
    c.rect(Point2::new(0.584, 1.234), Point2::new(0.616, 1.266));
    // Distractors: a corner square and a small mark, not connected to the line.
    c.rect(Point2::new(1.65, 1.65), Point2::new(1.72, 1.72));
    c.rect(Point2::new(1.0, 0.8), Point2::new(1.01, 0.83));
    c.image()
}

#[test]
fn the_drawn_line_comes_back_as_its_graph() {
    let g = truth();
    let img = drawing(&g);
    let ex = extract_track(&img, [SIZE, SIZE], &ExtractConfig::default()).unwrap();
    let mut t = ex.track.clone();
    t.start = t.paths.first().map(|p| p.from);
    t.finish = t.start;
    let got = TrackGraph::from_track(&t, None, GraphOptions::default()).unwrap();
    // Nodes of degree other than 2 in the truth (corners and joints are not nodes in a
    // drawing): 2 ends, 8 junctions of 3, 1 crossing.
    assert_eq!(
        got.nodes().len(),
        11,
        "{:?}",
        got.nodes().iter().map(|n| n.position).collect::<Vec<_>>()
    );
    assert_eq!(got.branches().len(), 15);
    assert_eq!(ex.dropped_components, 2, "the two distractors");
    assert!(ex.blob_end_nodes.len() == 1, "{:?}", ex.blob_end_nodes);
    close("line width", ex.line_width_m, 0.02, 0.0003);
    let c = compare(&got, &g, &Similarity::identity(), 0.01, 0.02, 0.0);
    assert_eq!(c.nodes.len(), 11, "{:?} {:?}", c.only_a, c.only_b);
    let worst_node = c.nodes.iter().map(|n| n.2).fold(0.0, f64::max);
    eprintln!(
        "nodes: worst {:.3} mm; centre-line to truth: mean {:.3} p95 {:.3} max {:.3} mm ({} points)",
        worst_node * 1e3,
        c.a_to_b.mean * 1e3,
        c.a_to_b.p95 * 1e3,
        c.a_to_b.max * 1e3,
        c.a_to_b.points
    );
    assert!(worst_node < 0.002, "worst node {worst_node}");
    assert_eq!(c.a_to_b.unmatched, 0);
    assert!(
        c.a_to_b.max < 0.001,
        "centre-line max error {} m",
        c.a_to_b.max
    );
    assert!(
        c.b_to_a.max < 0.001 + 0.0,
        "truth to extracted max {} m",
        c.b_to_a.max
    );
    // The start end is where the line leaves the bar, the finish end where the ink stops.
    let at = |p: Point2<f64>| {
        got.nodes()
            .iter()
            .map(|n| (n.position - p).norm())
            .fold(f64::INFINITY, f64::min)
    };
    let near_start = got
        .nodes()
        .iter()
        .min_by(|a, b| {
            (a.position - g.nodes()[g.start()].position)
                .norm()
                .total_cmp(&(b.position - g.nodes()[g.start()].position).norm())
        })
        .unwrap()
        .position;
    assert!(
        at(g.nodes()[g.start()].position) < 0.002,
        "start end at {near_start}"
    );
    let fin = g.nodes()[g.finish()].position;
    let near_fin = got
        .nodes()
        .iter()
        .min_by(|a, b| {
            (a.position - fin)
                .norm()
                .total_cmp(&(b.position - fin).norm())
        })
        .unwrap()
        .position;
    assert!(at(fin) < 0.001, "finish end at {near_fin}, truth {fin}");
    // The re-measured centre offsets of the output are tiny too.
    let off = centre_offsets(&img, [SIZE, SIZE], &ex.track, 140.0, 0.03);
    let worst = off.iter().copied().fold(0.0, f64::max);
    assert!(!off.is_empty() && worst < 0.001, "{worst}");
}

#[test]
fn nothing_to_extract_is_an_error() {
    let img = GrayImage::filled(200, 200, 255);
    let e = extract_track(&img, [1.0, 1.0], &ExtractConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("contrast") || e.contains("no line"), "{e}");
    let e = extract_track(&img, [1.0, 0.5], &ExtractConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("aspect"), "{e}");
}

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} ± {tol}"
    );
}
