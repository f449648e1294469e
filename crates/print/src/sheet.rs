//! Sheets of markers: consecutive ids in a grid on paper, each marker in a cut box (marker,
//! quiet zone, optional caption), with cut marks that stay out of every quiet zone: along
//! the page's margins for every cut line (for a guillotine or a long ruler), and, when the
//! gutter is wide enough, short ticks at each box's corners.

use tagtrail_markers::layout::{Layout, MarkerPlacement};
use tagtrail_markers::{Dictionary, MarkersError};

use crate::PrintError;
use crate::artwork::{Annotation, Artwork, MARK_WIDTH};
use crate::caption::{CAPTION_BAND, caption_below};
use crate::single::{checked_quiet, marker_caption};
use crate::units::{MM_PER_M, Paper};

/// Distance from a cut line's end (or a box corner) to where its mark starts, metres.
const MARK_OFFSET: f64 = 1.0 / MM_PER_M;
/// Longest cut mark, metres.
const MARK_LENGTH: f64 = 5.0 / MM_PER_M;
/// Gutter from which corner ticks are drawn between boxes, metres.
const TICK_GUTTER: f64 = 4.0 / MM_PER_M;

/// A sheet of markers to print.
#[derive(Debug, Clone, PartialEq)]
pub struct SheetSpec {
    /// Id of the first marker; the others follow.
    pub first_id: usize,
    /// Number of markers; `None` fills one page (or stops at the dictionary's end).
    pub count: Option<usize>,
    /// Marker side including its border, metres.
    pub side: f64,
    /// Black border, cells.
    pub border_bits: usize,
    /// White margin around each marker inside its cut box, metres; `None` = one cell.
    pub quiet: Option<f64>,
    /// Gutter between cut boxes, metres.
    pub gap: f64,
    /// Page margin that nothing but cut marks enters, metres.
    pub margin: f64,
    /// Paper.
    pub paper: Paper,
    /// Print `dictionary, id, size` under each marker, inside its box.
    pub caption: bool,
}

/// How markers are arranged on each page.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SheetGrid {
    /// Boxes per row.
    pub cols: usize,
    /// Rows of boxes.
    pub rows: usize,
    /// Cut box width, metres.
    pub box_w: f64,
    /// Cut box height, metres.
    pub box_h: f64,
    /// Quiet zone, metres.
    pub quiet: f64,
}

impl SheetGrid {
    /// Markers per page.
    pub fn per_page(&self) -> usize {
        self.cols * self.rows
    }
}

/// The grid of cut boxes that fits on one page.
pub fn sheet_grid(dict: &Dictionary, spec: &SheetSpec) -> Result<SheetGrid, PrintError> {
    let quiet = checked_quiet(dict, spec.side, spec.border_bits, spec.quiet)?;
    for (name, v) in [("gap", spec.gap), ("margin", spec.margin)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(PrintError::invalid(name, "finite and >= 0", v));
        }
    }
    let box_w = spec.side + 2.0 * quiet;
    let box_h = box_w + if spec.caption { CAPTION_BAND } else { 0.0 };
    let room = |paper: f64| paper - 2.0 * spec.margin;
    // n boxes need n·box + (n−1)·gap; the epsilon keeps an exact fit from being lost to
    // rounding.
    let fit =
        |room: f64, b: f64| ((room + spec.gap) / (b + spec.gap) + 1e-9).floor().max(0.0) as usize;
    let (cols, rows) = (
        fit(room(spec.paper.width), box_w),
        fit(room(spec.paper.height), box_h),
    );
    if cols == 0 || rows == 0 {
        return Err(PrintError::DoesNotFit {
            what: "a marker with its quiet zone".into(),
            content_mm: box_w * MM_PER_M,
            content_mm_h: box_h * MM_PER_M,
            paper: spec.paper.name.clone(),
            room_mm: room(spec.paper.width) * MM_PER_M,
            room_mm_h: room(spec.paper.height) * MM_PER_M,
        });
    }
    Ok(SheetGrid {
        cols,
        rows,
        box_w,
        box_h,
        quiet,
    })
}

/// The pages of a marker sheet, ids running row by row from the top-left.
pub fn marker_sheets(dict: &Dictionary, spec: &SheetSpec) -> Result<Vec<Artwork>, PrintError> {
    let grid = sheet_grid(dict, spec)?;
    let out_of_range = |id: usize| MarkersError::IdOutOfRange {
        dictionary: dict.name().to_string(),
        id,
        count: dict.len(),
    };
    if spec.first_id >= dict.len() {
        return Err(out_of_range(spec.first_id).into());
    }
    let count = spec
        .count
        .unwrap_or_else(|| grid.per_page().min(dict.len() - spec.first_id));
    if count == 0 {
        return Err(PrintError::invalid("count", "at least 1", 0));
    }
    let last = spec.first_id + count - 1;
    if last >= dict.len() {
        return Err(out_of_range(last).into());
    }
    let ids: Vec<usize> = (spec.first_id..=last).collect();
    let pages = ids.len().div_ceil(grid.per_page());
    ids.chunks(grid.per_page())
        .enumerate()
        .map(|(k, ids)| sheet_page(dict, spec, &grid, ids, (k + 1, pages)))
        .collect()
}

fn sheet_page(
    dict: &Dictionary,
    spec: &SheetSpec,
    grid: &SheetGrid,
    ids: &[usize],
    (page, pages): (usize, usize),
) -> Result<Artwork, PrintError> {
    let (w, h) = (spec.paper.width, spec.paper.height);
    // Rows actually used (the last page may be short), centred on the page.
    let cols = grid.cols.min(ids.len());
    let rows = ids.len().div_ceil(grid.cols);
    let grid_w = cols as f64 * grid.box_w + (cols - 1) as f64 * spec.gap;
    let grid_h = rows as f64 * grid.box_h + (rows - 1) as f64 * spec.gap;
    let (x0, top) = ((w - grid_w) / 2.0, (h + grid_h) / 2.0);
    let band = grid.box_h - grid.box_w;
    let mut markers = Vec::with_capacity(ids.len());
    let mut notes = Vec::new();
    let mut boxes = Vec::with_capacity(ids.len());
    for (k, &id) in ids.iter().enumerate() {
        let (r, c) = (k / grid.cols, k % grid.cols);
        let bx = x0 + c as f64 * (grid.box_w + spec.gap);
        let by = top - r as f64 * (grid.box_h + spec.gap) - grid.box_h;
        boxes.push([bx, by, bx + grid.box_w, by + grid.box_h]);
        markers.push(MarkerPlacement {
            id,
            side: spec.side,
            center: [
                bx + grid.box_w / 2.0,
                by + band + grid.quiet + spec.side / 2.0,
            ],
            angle: 0.0,
        });
        if spec.caption {
            notes.push(caption_below(
                bx + grid.box_w / 2.0,
                by + band,
                marker_caption(dict, id, spec.side),
            ));
        }
    }
    notes.extend(cut_marks(&boxes, spec.gap, [w, h]));
    let name = match pages {
        1 => format!("{} ids {}-{}", dict.name(), ids[0], ids[ids.len() - 1]),
        _ => format!(
            "{} ids {}-{} (page {page} of {pages})",
            dict.name(),
            ids[0],
            ids[ids.len() - 1]
        ),
    };
    let layout = Layout {
        name,
        dictionary: dict.name().to_string(),
        size: [w, h],
        border_bits: spec.border_bits,
        markers,
        grids: vec![],
        charuco: None,
        track: None,
        robot: None,
    };
    Ok(Artwork::new(layout, dict.clone())?.with_annotations(notes))
}

fn line(from: [f64; 2], to: [f64; 2]) -> Annotation {
    Annotation::Line {
        from,
        to,
        width: MARK_WIDTH,
        dashed: false,
    }
}

/// Cut marks for boxes `[x0, y0, x1, y1]`: every cut line continued into the page margins,
/// and corner ticks in gutters of at least `TICK_GUTTER`.
pub(crate) fn cut_marks(boxes: &[[f64; 4]], gap: f64, page: [f64; 2]) -> Vec<Annotation> {
    let mut out = Vec::new();
    let lo_x = boxes.iter().map(|b| b[0]).fold(f64::INFINITY, f64::min);
    let hi_x = boxes.iter().map(|b| b[2]).fold(f64::NEG_INFINITY, f64::max);
    let lo_y = boxes.iter().map(|b| b[1]).fold(f64::INFINITY, f64::min);
    let hi_y = boxes.iter().map(|b| b[3]).fold(f64::NEG_INFINITY, f64::max);
    let dedup = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        v
    };
    let xs = dedup(boxes.iter().flat_map(|b| [b[0], b[2]]).collect());
    let ys = dedup(boxes.iter().flat_map(|b| [b[1], b[3]]).collect());
    // Each mark ends 0.5 mm short of the paper's edge at most.
    let room = |space: f64| (space - MARK_OFFSET - 0.5 / MM_PER_M).min(MARK_LENGTH);
    let (below, above) = (room(lo_y), room(page[1] - hi_y));
    let (left, right) = (room(lo_x), room(page[0] - hi_x));
    let min_len = 1.0 / MM_PER_M;
    for &x in &xs {
        if below >= min_len {
            out.push(line(
                [x, lo_y - MARK_OFFSET],
                [x, lo_y - MARK_OFFSET - below],
            ));
        }
        if above >= min_len {
            out.push(line(
                [x, hi_y + MARK_OFFSET],
                [x, hi_y + MARK_OFFSET + above],
            ));
        }
    }
    for &y in &ys {
        if left >= min_len {
            out.push(line(
                [lo_x - MARK_OFFSET, y],
                [lo_x - MARK_OFFSET - left, y],
            ));
        }
        if right >= min_len {
            out.push(line(
                [hi_x + MARK_OFFSET, y],
                [hi_x + MARK_OFFSET + right, y],
            ));
        }
    }
    if gap >= TICK_GUTTER {
        let len = (gap / 2.0 - 2.0 * MARK_OFFSET).min(3.0 / MM_PER_M);
        let off = MARK_OFFSET / 2.0;
        for b in boxes {
            for (x, sx) in [(b[0], -1.0), (b[2], 1.0)] {
                for (y, sy) in [(b[1], -1.0), (b[3], 1.0)] {
                    // Only ticks that point towards a neighbour: the margin marks cover
                    // the grid's outline.
                    if (sx < 0.0 && x > lo_x + 1e-9) || (sx > 0.0 && x < hi_x - 1e-9) {
                        out.push(line([x + sx * off, y], [x + sx * (off + len), y]));
                    }
                    if (sy < 0.0 && y > lo_y + 1e-9) || (sy > 0.0 && y < hi_y - 1e-9) {
                        out.push(line([x, y + sy * off], [x, y + sy * (off + len)]));
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::mm;

    fn spec() -> SheetSpec {
        SheetSpec {
            first_id: 0,
            count: None,
            side: mm(50.0),
            border_bits: 1,
            quiet: None,
            gap: mm(8.0),
            margin: mm(10.0),
            paper: Paper::by_name("A4").unwrap(),
            caption: true,
        }
    }

    #[test]
    fn a4_holds_six_50mm_markers_and_pages_split() {
        let d = Dictionary::predefined("DICT_6X6_250").unwrap();
        let g = sheet_grid(&d, &spec()).unwrap();
        assert_eq!((g.cols, g.rows), (2, 3));
        let pages = marker_sheets(
            &d,
            &SheetSpec {
                count: Some(14),
                ..spec()
            },
        )
        .unwrap();
        assert_eq!(pages.len(), 3);
        assert_eq!(pages[2].layout().markers.len(), 2);
        assert_eq!(pages[2].layout().markers[1].id, 13);
        assert!(pages[0].layout().name.contains("page 1 of 3"));
    }

    #[test]
    fn boxes_stay_inside_the_margins_and_marks_outside_the_quiet_zones() {
        let d = Dictionary::predefined("DICT_4X4_50").unwrap();
        let s = SheetSpec {
            side: mm(30.0),
            ..spec()
        };
        let g = sheet_grid(&d, &s).unwrap();
        let page = &marker_sheets(&d, &s).unwrap()[0];
        let q = g.quiet;
        for m in page.layout().placed_markers() {
            let h = m.side / 2.0 + q;
            assert!(
                m.center.x - h >= s.margin - 1e-12
                    && m.center.x + h <= s.paper.width - s.margin + 1e-12
            );
            for a in page.annotations() {
                if let Annotation::Line { from, to, .. } = a {
                    for t in [0.0, 0.5, 1.0] {
                        let p = [
                            from[0] + t * (to[0] - from[0]),
                            from[1] + t * (to[1] - from[1]),
                        ];
                        let inside = (p[0] - m.center.x).abs() < h && (p[1] - m.center.y).abs() < h;
                        assert!(!inside, "cut mark {p:?} inside the quiet zone of {}", m.id);
                    }
                }
            }
        }
        assert!(
            page.annotations()
                .iter()
                .any(|a| matches!(a, Annotation::Line { .. }))
        );
    }

    #[test]
    fn bad_ids_and_sizes_are_errors() {
        let d = Dictionary::predefined("DICT_4X4_50").unwrap();
        let e = marker_sheets(
            &d,
            &SheetSpec {
                first_id: 45,
                count: Some(10),
                ..spec()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("marker id 54"), "{e}");
        let e = marker_sheets(
            &d,
            &SheetSpec {
                side: mm(300.0),
                ..spec()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("does not fit on A4"), "{e}");
        // The default count stops at the dictionary's end.
        let p = marker_sheets(
            &d,
            &SheetSpec {
                first_id: 48,
                ..spec()
            },
        )
        .unwrap();
        assert_eq!(p[0].layout().markers.len(), 2);
    }
}
