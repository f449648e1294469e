//! An artwork as a list of vector shapes in the layout frame (metres, y up), drawn in order.
//! SVG and PDF both write this list, so the two formats cannot disagree; tests read it to
//! check the printed cells against the dictionary.

use std::f64::consts::FRAC_PI_2;

use tagtrail_geometry::nalgebra::{Point2, Vector2};
use tagtrail_markers::layout::{PlacedMarker, TrackElement};
use tagtrail_markers::marker_cells;

use crate::PrintError;
use crate::artwork::{Anchor, Annotation, Artwork, DASH};
use crate::cells::black_outlines;

/// What a shape is part of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The white squares under the markers, hiding the track beneath them.
    MarkerBacking,
    /// A marker: its outer square with its white cells cut out.
    Marker(usize),
    /// The black squares of the ChArUco chessboard.
    Chessboard,
    /// One branch of the track.
    Track,
    /// Cut marks, alignment lines, check bars.
    Mark,
    /// Caption text.
    Caption,
}

/// A closed area.
#[derive(Debug, Clone, PartialEq)]
pub struct Fill {
    /// What the area belongs to.
    pub part: Part,
    /// 0 black, 1 white.
    pub gray: f64,
    /// Even-odd fill rule (holes are subpaths inside others); otherwise nonzero.
    pub even_odd: bool,
    /// Closed polygons, metres.
    pub subpaths: Vec<Vec<Point2<f64>>>,
}

/// One step of a stroked path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Seg {
    /// Start a new subpath.
    Move(Point2<f64>),
    /// Straight line to the point.
    Line(Point2<f64>),
    /// Circular arc from the current point, which is on it at angle `start`; at most a
    /// quarter turn, so every format can draw it exactly or closely.
    Arc {
        /// Centre, metres.
        center: Point2<f64>,
        /// Radius, metres.
        radius: f64,
        /// Start angle, radians from +x, counter-clockwise.
        start: f64,
        /// Signed sweep, radians, |sweep| ≤ π/2.
        sweep: f64,
    },
}

impl Seg {
    /// Where the step ends.
    pub fn end(&self) -> Point2<f64> {
        match *self {
            Seg::Move(p) | Seg::Line(p) => p,
            Seg::Arc {
                center,
                radius,
                start,
                sweep,
            } => on_circle(center, radius, start + sweep),
        }
    }
}

/// A stroked path.
#[derive(Debug, Clone, PartialEq)]
pub struct Stroke {
    /// What the line belongs to.
    pub part: Part,
    /// Line width, metres.
    pub width: f64,
    /// Round caps and joins (the track, whose exact artwork is every point within half the
    /// width of its centre line); otherwise butt caps and miter joins.
    pub round: bool,
    /// Dash and gap length, metres, for dashed lines.
    pub dash: Option<f64>,
    /// The steps.
    pub segs: Vec<Seg>,
}

/// A line of text.
#[derive(Debug, Clone, PartialEq)]
pub struct Text {
    /// Baseline anchor, metres.
    pub at: Point2<f64>,
    /// Font size, metres.
    pub height: f64,
    /// Placement on `at`.
    pub anchor: Anchor,
    /// The text.
    pub text: String,
}

/// One shape.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A filled area.
    Fill(Fill),
    /// A stroked line (black).
    Stroke(Stroke),
    /// Text (black).
    Text(Text),
}

/// The shapes of an artwork, back to front.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Page size `[width, height]`, metres.
    pub size: [f64; 2],
    /// Title (the layout's name).
    pub title: String,
    /// The shapes, in drawing order.
    pub items: Vec<Item>,
}

fn on_circle(c: Point2<f64>, r: f64, a: f64) -> Point2<f64> {
    c + Vector2::new(a.cos(), a.sin()) * r
}

impl Scene {
    /// The shapes of an artwork: track, chessboard, markers, then annotations.
    pub fn new(art: &Artwork) -> Result<Self, PrintError> {
        let layout = art.layout();
        let mut items = Vec::new();
        if let Some(track) = &layout.track {
            for path in &track.paths {
                items.push(Item::Stroke(Stroke {
                    part: Part::Track,
                    width: track.width,
                    round: true,
                    dash: None,
                    segs: track_segs(&path.elements),
                }));
            }
        }
        if let Some(c) = &layout.charuco {
            let subpaths = c
                .black_squares()
                .iter()
                .map(|s| rect(s.min, s.min + Vector2::repeat(s.side)))
                .collect();
            items.push(Item::Fill(Fill {
                part: Part::Chessboard,
                gray: 0.0,
                even_odd: false,
                subpaths,
            }));
        }
        let placed = layout.placed_markers();
        if layout.track.is_some() && !placed.is_empty() {
            // Markers are printed over the line, as in the exact artwork (`LayoutPaint`).
            items.push(Item::Fill(Fill {
                part: Part::MarkerBacking,
                gray: 1.0,
                even_odd: false,
                subpaths: placed.iter().map(|m| corners(m).to_vec()).collect(),
            }));
        }
        for m in &placed {
            items.push(Item::Fill(marker_fill(art, m)?));
        }
        for a in art.annotations() {
            items.push(annotation_item(a));
        }
        Ok(Scene {
            size: layout.size,
            title: layout.name.clone(),
            items,
        })
    }
}

fn rect(min: Point2<f64>, max: Point2<f64>) -> Vec<Point2<f64>> {
    vec![
        Point2::new(min.x, max.y),
        max,
        Point2::new(max.x, min.y),
        min,
    ]
}

fn corners(m: &PlacedMarker) -> [Point2<f64>; 4] {
    m.corners.map(|c| Point2::new(c.x, c.y))
}

/// The marker's outlines (its outer square, the white regions' edges, black islands inside
/// them) as one even-odd path: no edge runs inside a region of one colour, so no seams.
fn marker_fill(art: &Artwork, m: &PlacedMarker) -> Result<Fill, PrintError> {
    let border = art.layout().border_bits;
    let cells = marker_cells(art.dictionary(), m.id, border)?;
    let n = art.dictionary().marker_size() + 2 * border;
    let [tl, tr, _, bl] = corners(m);
    // Cell (row, col) corner → layout point, bilinear in the (possibly turned) square.
    let at = |row: usize, col: usize| {
        tl + (tr - tl) * (col as f64 / n as f64) + (bl - tl) * (row as f64 / n as f64)
    };
    let subpaths = black_outlines(&cells, n)
        .into_iter()
        .map(|l| l.into_iter().map(|(col, row)| at(row, col)).collect())
        .collect();
    Ok(Fill {
        part: Part::Marker(m.id),
        gray: 0.0,
        even_odd: true,
        subpaths,
    })
}

/// The steps of one track branch. Pieces are joined by a straight step when they do not meet,
/// as the exact artwork samples them into one polyline.
fn track_segs(elements: &[TrackElement]) -> Vec<Seg> {
    let mut segs: Vec<Seg> = Vec::new();
    let goto = |segs: &mut Vec<Seg>, p: Point2<f64>| match segs.last() {
        None => segs.push(Seg::Move(p)),
        Some(s) if (s.end() - p).norm() > 1e-12 => segs.push(Seg::Line(p)),
        Some(_) => {}
    };
    for e in elements {
        match e {
            TrackElement::Line(pts) => {
                for p in pts {
                    goto(&mut segs, Point2::new(p[0], p[1]));
                }
            }
            TrackElement::Arc {
                center,
                radius,
                start,
                sweep,
            } => {
                let c = Point2::new(center[0], center[1]);
                goto(&mut segs, on_circle(c, *radius, *start));
                let pieces = (sweep.abs() / FRAC_PI_2).ceil().max(1.0) as usize;
                let step = sweep / pieces as f64;
                for k in 0..pieces {
                    segs.push(Seg::Arc {
                        center: c,
                        radius: *radius,
                        start: start + step * k as f64,
                        sweep: step,
                    });
                }
            }
        }
    }
    segs
}

fn annotation_item(a: &Annotation) -> Item {
    match a {
        Annotation::Text {
            at,
            height,
            text,
            anchor,
        } => Item::Text(Text {
            at: Point2::new(at[0], at[1]),
            height: *height,
            anchor: *anchor,
            text: text.clone(),
        }),
        Annotation::Line {
            from,
            to,
            width,
            dashed,
        } => Item::Stroke(Stroke {
            part: Part::Mark,
            width: *width,
            round: false,
            dash: dashed.then_some(DASH),
            segs: vec![
                Seg::Move(Point2::new(from[0], from[1])),
                Seg::Line(Point2::new(to[0], to[1])),
            ],
        }),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use tagtrail_markers::Dictionary;
    use tagtrail_markers::builtin;
    use tagtrail_markers::paint::Ink;

    /// Even-odd / nonzero point-in-polygon of a fill.
    pub(crate) fn fill_contains(f: &Fill, p: Point2<f64>) -> bool {
        let mut winding = 0i32;
        let mut crossings = 0u32;
        for poly in &f.subpaths {
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                if (a.y <= p.y) != (b.y <= p.y) {
                    let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                    if x > p.x {
                        crossings += 1;
                        winding += if b.y > a.y { 1 } else { -1 };
                    }
                }
            }
        }
        if f.even_odd {
            crossings % 2 == 1
        } else {
            winding != 0
        }
    }

    fn seg_distance(p: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> f64 {
        let ab = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-300)).clamp(0.0, 1.0);
        (p - (a + ab * t)).norm()
    }

    /// Distance from a point to a stroked path's centre line.
    pub(crate) fn stroke_distance(s: &Stroke, p: Point2<f64>) -> f64 {
        let mut best = f64::INFINITY;
        let mut cur = Point2::origin();
        for seg in &s.segs {
            match *seg {
                Seg::Move(q) => cur = q,
                Seg::Line(q) => {
                    best = best.min(seg_distance(p, cur, q));
                    cur = q;
                }
                Seg::Arc {
                    center,
                    radius,
                    start,
                    sweep,
                } => {
                    let v = p - center;
                    let a = v.y.atan2(v.x);
                    // Is the direction of p within the swept angles?
                    let (lo, hi) = if sweep >= 0.0 {
                        (start, start + sweep)
                    } else {
                        (start + sweep, start)
                    };
                    let k = ((a - lo) / std::f64::consts::TAU).floor();
                    let a = a - k * std::f64::consts::TAU;
                    if a <= hi {
                        best = best.min((v.norm() - radius).abs());
                    }
                    let end = seg.end();
                    best = best.min((p - on_circle(center, radius, start)).norm());
                    best = best.min((p - end).norm());
                    cur = end;
                }
            }
        }
        best
    }

    /// The colour of the scene at a point, painting items in order.
    pub(crate) fn scene_black_at(scene: &Scene, p: Point2<f64>) -> bool {
        let mut black = false;
        for item in &scene.items {
            match item {
                Item::Fill(f) if fill_contains(f, p) => black = f.gray < 0.5,
                Item::Stroke(s) if stroke_distance(s, p) <= s.width / 2.0 => black = true,
                _ => {}
            }
        }
        black
    }

    #[test]
    fn marker_paths_hold_exactly_the_cells() {
        for name in [
            "DICT_4X4_50",
            "DICT_6X6_250",
            "DICT_APRILTAG_36h11",
            "DICT_ARUCO_ORIGINAL",
        ] {
            let d = Dictionary::predefined(name).unwrap();
            for border in [1, 2] {
                let spec = crate::single::SingleMarker {
                    id: 7,
                    side: 0.05,
                    border_bits: border,
                    quiet: Some(0.0),
                    caption: false,
                };
                let art = crate::single::single_marker(&d, &spec).unwrap();
                let scene = Scene::new(&art).unwrap();
                let fill = match &scene.items[..] {
                    [Item::Fill(f)] => f,
                    other => panic!("one fill expected, got {other:?}"),
                };
                assert_eq!(fill.part, Part::Marker(7));
                let n = d.marker_size() + 2 * border;
                let cells = marker_cells(&d, 7, border).unwrap();
                let cell = 0.05 / n as f64;
                for row in 0..n {
                    for col in 0..n {
                        let p = Point2::new(
                            (col as f64 + 0.5) * cell,
                            0.05 - (row as f64 + 0.5) * cell,
                        );
                        assert_eq!(
                            !fill_contains(fill, p),
                            cells[row * n + col],
                            "{name} {row},{col}"
                        );
                    }
                }
                // Few shapes: far fewer subpaths than cells.
                assert!(
                    fill.subpaths.len() < n * n / 3,
                    "{name}: {}",
                    fill.subpaths.len()
                );
            }
        }
    }

    #[test]
    fn scene_agrees_with_the_exact_artwork_of_the_arena() {
        // The vector scene and `LayoutPaint` are two descriptions of the same print: sample
        // points on a lattice (offset so no point sits on a cell edge) and compare.
        let layout = builtin::builtin_arena();
        let d = Dictionary::predefined(&layout.dictionary).unwrap();
        let art = Artwork::new(layout, d).unwrap();
        let scene = Scene::new(&art).unwrap();
        let paint = art.paint().unwrap();
        let mut disagree = 0;
        let mut black = 0;
        let step = 0.00737;
        let n = (art.size()[0] / step) as usize;
        for i in 0..n {
            for j in 0..n {
                let p = Point2::new(0.0011 + i as f64 * step, 0.0013 + j as f64 * step);
                let want = paint.ink_at(p) == Ink::Black;
                black += want as usize;
                // The exact artwork samples arcs every 2 mm (chord error ≈ 3 µm): allow
                // disagreement only within 10 µm of a track edge.
                if scene_black_at(&scene, p) != want {
                    let near_edge = scene.items.iter().any(|it| match it {
                        Item::Stroke(s) => (stroke_distance(s, p) - s.width / 2.0).abs() < 1e-5,
                        _ => false,
                    });
                    if !near_edge {
                        disagree += 1;
                    }
                }
            }
        }
        assert!(
            black > 500,
            "the lattice hits the track and markers ({black})"
        );
        assert_eq!(disagree, 0);
    }
}
