//! What a tiled PDF page shows: its clipped part of the artwork, then in the margins the trim
//! marks, the dashed alignment lines, the page label and a 100 mm check bar; and which tiles
//! are blank.

use std::fmt::Write;

use tagtrail_geometry::nalgebra::{Point2, Vector2};

use crate::artwork::{Anchor, MARK_WIDTH};
use crate::font::text_width;
use crate::pdf_content::Ops;
use crate::scene::{Item, Scene, Seg, Text};
use crate::tiling::{Tile, Tiling, row_label};
use crate::units::{MM_PER_M, num};

/// Bounding boxes `[x0, y0, x1, y1]` of a scene's items, metres, for finding blank tiles.
pub(crate) fn item_boxes(scene: &Scene) -> Vec<[f64; 4]> {
    let grow = |pts: &mut dyn Iterator<Item = Point2<f64>>, pad: f64| {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for p in pts {
            b = [
                b[0].min(p.x - pad),
                b[1].min(p.y - pad),
                b[2].max(p.x + pad),
                b[3].max(p.y + pad),
            ];
        }
        b
    };
    scene
        .items
        .iter()
        .filter_map(|item| match item {
            Item::Fill(f) if f.gray < 1.0 => {
                Some(grow(&mut f.subpaths.iter().flatten().copied(), 0.0))
            }
            Item::Stroke(s) => {
                // Arcs are boxed by their whole circle: conservative is enough here.
                let mut pts = s.segs.iter().flat_map(|seg| match *seg {
                    Seg::Arc { center, radius, .. } => vec![
                        center - Vector2::repeat(radius),
                        center + Vector2::repeat(radius),
                    ],
                    other => vec![other.end()],
                });
                Some(grow(&mut pts, s.width / 2.0))
            }
            Item::Text(t) => Some([
                t.at.x - text_width(&t.text, t.height),
                t.at.y - t.height,
                t.at.x + text_width(&t.text, t.height),
                t.at.y + t.height,
            ]),
            Item::Fill(_) => None,
        })
        .collect()
}

/// Content of one tiled page: the clipped part of artwork `i`, then the marks and labels.
pub(crate) fn tile_content(i: usize, scene: &Scene, tiling: &Tiling, t: &Tile) -> String {
    let mm = |v: f64| v / MM_PER_M;
    let (pw, ph) = (tiling.paper.width, tiling.paper.height);
    let m = tiling.margin;
    let p = t.printed;
    let (w, h) = (p[2] - p[0], p[3] - p[1]);
    // The printed part's top-left corner sits at the top-left corner of the margins.
    let (left, top) = (m, ph - m);
    let (right, bottom) = (left + w, top - h);
    let mut ops = Ops::default();
    ops.op("q")
        .n(left)
        .n(bottom)
        .n(w)
        .n(h)
        .op("re W n")
        .op("1 0 0 1")
        .n(left - p[0])
        .n(top - p[3])
        .op("cm");
    let _ = writeln!(ops.0, "/A{i} Do\nQ");

    // Alignment lines where the neighbours' own parts begin.
    let to_page = |x: f64, y: f64| Point2::new(left + x - p[0], top + y - p[3]);
    if t.has_right(tiling) {
        let x = t.own[2];
        ops.line(to_page(x, p[1]), to_page(x, p[3]), MARK_WIDTH, true);
    }
    if t.has_below(tiling) {
        let y = t.own[1];
        ops.line(to_page(p[0], y), to_page(p[2], y), MARK_WIDTH, true);
    }
    // Trim marks: the left and top edges continued into the margins.
    let len = (m - mm(2.0)).min(mm(5.0));
    let gap = mm(1.0);
    if t.col > 0 {
        ops.line(
            Point2::new(left, top + gap),
            Point2::new(left, top + gap + len),
            MARK_WIDTH,
            false,
        );
        ops.line(
            Point2::new(left, bottom - gap),
            Point2::new(left, bottom - gap - len),
            MARK_WIDTH,
            false,
        );
    }
    if t.row > 0 {
        ops.line(
            Point2::new(left - gap, top),
            Point2::new(left - gap - len, top),
            MARK_WIDTH,
            false,
        );
        ops.line(
            Point2::new(right + gap, top),
            Point2::new(right + gap + len, top),
            MARK_WIDTH,
            false,
        );
    }

    // Labels, centred in the top and bottom margins; a text too long for the page is set
    // smaller so that it ends inside the margin.
    let font = if m >= mm(8.0) { mm(2.5) } else { mm(2.0) };
    let fit = |text: &str, room: f64| font.min(room / text_width(text, 1.0).max(1e-9));
    let fmt = |v: f64| num(v * MM_PER_M, 1);
    let label = format!(
        "{}   row {} of A-{}, column {} of 1-{}   x {}-{} mm, y {}-{} mm   {}",
        t.label,
        row_label(t.row),
        row_label(tiling.rows - 1),
        t.col + 1,
        tiling.cols,
        fmt(p[0]),
        fmt(p[2]),
        fmt(p[1]),
        fmt(p[3]),
        scene.title,
    );
    let x0 = left + mm(3.0);
    let line_room = pw - m - x0;
    let size = fit(&label, line_room);
    ops.text(&Text {
        at: Point2::new(x0, ph - m / 2.0 - 0.35 * size),
        height: size,
        anchor: Anchor::Start,
        text: label,
    });
    // A 100 mm check bar with 10 mm ticks, then how to assemble.
    let bar_y = m / 2.0;
    let bar = mm(100.0);
    ops.line(
        Point2::new(x0, bar_y),
        Point2::new(x0 + bar, bar_y),
        mm(0.2),
        false,
    );
    for k in 0..=10 {
        let x = x0 + bar * k as f64 / 10.0;
        let tick = if k % 5 == 0 { mm(1.2) } else { mm(0.6) };
        ops.line(
            Point2::new(x, bar_y - tick),
            Point2::new(x, bar_y + tick),
            mm(0.2),
            false,
        );
    }
    let neighbour = |row: usize, col: usize| format!("{}{}", row_label(row), col + 1);
    let mut how = vec!["100 mm".to_string()];
    if t.col > 0 {
        how.push(format!(
            "trim left edge onto {}",
            neighbour(t.row, t.col - 1)
        ));
    }
    if t.row > 0 {
        how.push(format!(
            "trim top edge onto {}",
            neighbour(t.row - 1, t.col)
        ));
    }
    if how.len() > 1 {
        how.push("align with its dashed line".into());
    }
    let how = how.join(", ");
    let hx = x0 + bar + mm(3.0);
    let size = fit(&how, pw - m - hx);
    ops.text(&Text {
        at: Point2::new(hx, bar_y - 0.35 * size),
        height: size,
        anchor: Anchor::Start,
        text: how,
    });
    ops.0
}
