//! What gets printed: a layout, the dictionary its markers come from, and annotations
//! (captions, cut marks, a check bar) that are printed but are not part of the layout that
//! a detector would use.

use tagtrail_markers::layout::{Layout, TrackElement};
use tagtrail_markers::paint::LayoutPaint;
use tagtrail_markers::{Dictionary, MarkersError};

use crate::PrintError;
use crate::units::{MM_PER_M, Paper};

/// How a text is placed on its anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// The text starts at the point.
    Start,
    /// The text is centred on the point.
    Middle,
    /// The text ends at the point.
    End,
}

/// Something printed besides the layout.
#[derive(Debug, Clone, PartialEq)]
pub enum Annotation {
    /// One line of text (ASCII is printed as is; other characters become `?` in PDF).
    Text {
        /// Baseline point, metres, layout frame.
        at: [f64; 2],
        /// Font size (em height), metres.
        height: f64,
        /// The text.
        text: String,
        /// Placement on `at`.
        anchor: Anchor,
    },
    /// A straight line with butt ends (cut marks, check bars).
    Line {
        /// Start, metres.
        from: [f64; 2],
        /// End, metres.
        to: [f64; 2],
        /// Line width, metres.
        width: f64,
        /// Dashed (alignment lines) rather than solid.
        dashed: bool,
    },
}

/// Dash and gap length of dashed annotation lines, metres.
pub const DASH: f64 = 2.0 / MM_PER_M;
/// Width of cut marks and alignment lines, metres (0.1 mm, visible but thin).
pub const MARK_WIDTH: f64 = 0.1 / MM_PER_M;

/// A layout ready to print.
#[derive(Debug, Clone)]
pub struct Artwork {
    layout: Layout,
    dictionary: Dictionary,
    annotations: Vec<Annotation>,
}

impl Artwork {
    /// Checks the layout, that `dictionary` is the one it names (case-insensitive), and that
    /// every marker id is in the dictionary.
    pub fn new(layout: Layout, dictionary: Dictionary) -> Result<Self, PrintError> {
        check_extents(&layout, dictionary.len())?;
        layout.validate()?;
        if !layout.dictionary.eq_ignore_ascii_case(dictionary.name()) {
            return Err(PrintError::DictionaryMismatch {
                layout: layout.dictionary.clone(),
                given: dictionary.name().to_string(),
            });
        }
        if let Some(m) = layout
            .placed_markers()
            .iter()
            .find(|m| m.id >= dictionary.len())
        {
            return Err(MarkersError::IdOutOfRange {
                dictionary: dictionary.name().to_string(),
                id: m.id,
                count: dictionary.len(),
            }
            .into());
        }
        Ok(Artwork {
            layout,
            dictionary,
            annotations: Vec::new(),
        })
    }

    /// Adds annotations (drawn after, so over, the layout).
    pub fn with_annotations(mut self, annotations: impl IntoIterator<Item = Annotation>) -> Self {
        self.annotations.extend(annotations);
        self
    }

    /// The layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The dictionary of the layout's markers.
    pub fn dictionary(&self) -> &Dictionary {
        &self.dictionary
    }

    /// Captions, cut marks and the like.
    pub fn annotations(&self) -> &[Annotation] {
        &self.annotations
    }

    /// Page size `[width, height]`, metres: the layout's size.
    pub fn size(&self) -> [f64; 2] {
        self.layout.size
    }

    /// The exact artwork of the layout as a function of position (annotations excluded).
    pub fn paint(&self) -> Result<LayoutPaint, PrintError> {
        Ok(LayoutPaint::new(&self.layout, &self.dictionary)?)
    }

    /// The artwork centred on a sheet of `paper`; the layout grows to the paper's size and
    /// everything moves with it. Fails when it does not fit inside `margin` (metres).
    pub fn on_paper(&self, paper: &Paper, margin: f64) -> Result<Self, PrintError> {
        let [w, h] = self.size();
        let (room_w, room_h) = (paper.width - 2.0 * margin, paper.height - 2.0 * margin);
        if w > room_w + 1e-12 || h > room_h + 1e-12 {
            return Err(PrintError::DoesNotFit {
                what: format!("`{}`", self.layout.name),
                content_mm: w * MM_PER_M,
                content_mm_h: h * MM_PER_M,
                paper: paper.name.clone(),
                room_mm: room_w * MM_PER_M,
                room_mm_h: room_h * MM_PER_M,
            });
        }
        let d = [(paper.width - w) / 2.0, (paper.height - h) / 2.0];
        let mut layout = shift_layout(&self.layout, d);
        layout.size = [paper.width, paper.height];
        Ok(Artwork {
            layout,
            dictionary: self.dictionary.clone(),
            annotations: self
                .annotations
                .iter()
                .map(|a| shift_annotation(a, d))
                .collect(),
        })
    }
}

/// Checks what `Layout::validate` leaves to the printer: that board origins, pitches and the
/// track are finite numbers, that arcs turn at most once around and are not absurdly long
/// (every shape is drawn, so an arc a million times the page would never finish), and that
/// the last id of every board is in the dictionary (before the board's markers are listed).
fn check_extents(layout: &Layout, ids: usize) -> Result<(), PrintError> {
    let finite = |name: &'static str, v: &[f64]| {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(PrintError::invalid(
                name,
                "finite numbers",
                format!("{v:?}"),
            ))
        }
    };
    // A board's ids run from `first_id`: its last id must exist (checked before the board's
    // markers are listed, which for absurd sizes would exhaust memory).
    let last_id = |first: usize, count: usize| first.saturating_add(count).saturating_sub(1);
    let mut last = 0;
    for g in &layout.grids {
        finite("grid origin", &g.origin)?;
        finite("grid pitch", &g.pitch.unwrap_or([0.0, 0.0]))?;
        last = last.max(last_id(g.first_id, g.markers_x.saturating_mul(g.markers_y)));
    }
    if let Some(c) = &layout.charuco {
        finite("charuco origin", &c.origin)?;
        last = last.max(last_id(
            c.first_id,
            c.squares_x.saturating_mul(c.squares_y) / 2,
        ));
    }
    if last >= ids {
        return Err(MarkersError::IdOutOfRange {
            dictionary: layout.dictionary.clone(),
            id: last,
            count: ids,
        }
        .into());
    }
    let longest = 100.0 * (layout.size[0].abs() + layout.size[1].abs());
    for e in layout
        .track
        .iter()
        .flat_map(|t| &t.paths)
        .flat_map(|p| &p.elements)
    {
        match e {
            TrackElement::Line(pts) => {
                for q in pts {
                    finite("track point", q)?;
                }
            }
            TrackElement::Arc {
                center,
                radius,
                start,
                sweep,
            } => {
                finite(
                    "track arc",
                    &[center[0], center[1], *radius, *start, *sweep],
                )?;
                if sweep.abs() > std::f64::consts::TAU + 1e-9 {
                    return Err(PrintError::invalid(
                        "track arc sweep",
                        "at most one full turn (2π)",
                        sweep,
                    ));
                }
                if radius * sweep.abs() > longest {
                    return Err(PrintError::invalid(
                        "track arc length",
                        format!("at most 100 times the layout's width plus height ({longest} m)"),
                        radius * sweep.abs(),
                    ));
                }
            }
        }
    }
    Ok(())
}

fn add(p: [f64; 2], d: [f64; 2]) -> [f64; 2] {
    [p[0] + d[0], p[1] + d[1]]
}

/// The layout with everything on the floor moved by `d` metres (the size is unchanged, and
/// the robot marker, which rides on the robot, is not moved).
pub fn shift_layout(layout: &Layout, d: [f64; 2]) -> Layout {
    let mut l = layout.clone();
    for m in &mut l.markers {
        m.center = add(m.center, d);
    }
    for g in &mut l.grids {
        g.origin = add(g.origin, d);
    }
    if let Some(c) = &mut l.charuco {
        c.origin = add(c.origin, d);
    }
    if let Some(t) = &mut l.track {
        for p in &mut t.paths {
            for e in &mut p.elements {
                match e {
                    TrackElement::Line(pts) => pts.iter_mut().for_each(|q| *q = add(*q, d)),
                    TrackElement::Arc { center, .. } => *center = add(*center, d),
                }
            }
        }
    }
    l
}

fn shift_annotation(a: &Annotation, d: [f64; 2]) -> Annotation {
    match a {
        Annotation::Text {
            at,
            height,
            text,
            anchor,
        } => Annotation::Text {
            at: add(*at, d),
            height: *height,
            text: text.clone(),
            anchor: *anchor,
        },
        Annotation::Line {
            from,
            to,
            width,
            dashed,
        } => Annotation::Line {
            from: add(*from, d),
            to: add(*to, d),
            width: *width,
            dashed: *dashed,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tagtrail_markers::builtin;

    #[test]
    fn wrong_dictionary_and_ids_are_refused() {
        let l = builtin::builtin_arena();
        let d4 = Dictionary::predefined("DICT_4X4_50").unwrap();
        assert!(matches!(
            Artwork::new(l.clone(), d4).unwrap_err(),
            PrintError::DictionaryMismatch { .. }
        ));
        let mut small = l.clone();
        small.dictionary = "tiny".into();
        let tiny = Dictionary::custom("tiny", 5, vec![1, 2, 3], 0).unwrap();
        let e = Artwork::new(small, tiny).unwrap_err().to_string();
        assert!(e.contains("marker id 3 is not in tiny"), "{e}");
    }

    #[test]
    fn impossible_numbers_are_refused_before_drawing() {
        let d = Dictionary::predefined("DICT_5X5_250").unwrap();
        let mut l = builtin::builtin_arena();
        if let Some(TrackElement::Arc { sweep, .. }) =
            l.track.as_mut().unwrap().paths[1].elements.first_mut()
        {
            *sweep = f64::INFINITY;
        }
        assert!(
            Artwork::new(l, d.clone())
                .unwrap_err()
                .to_string()
                .contains("track arc")
        );
        let mut l = builtin::eyantra2012();
        l.grids[0].markers_x = usize::MAX / 2;
        let e = Artwork::new(l, d.clone()).unwrap_err().to_string();
        assert!(e.contains("is not in DICT_5X5_250 (ids 0..250)"), "{e}");
        let mut l = builtin::eyantra2012();
        l.grids[0].pitch = Some([f64::NAN, 0.07]);
        assert!(
            Artwork::new(l, d)
                .unwrap_err()
                .to_string()
                .contains("grid pitch")
        );
    }

    #[test]
    fn on_paper_centres_and_refuses_what_does_not_fit() {
        let l = builtin::builtin_arena();
        let d = Dictionary::predefined(&l.dictionary).unwrap();
        let art = Artwork::new(l, d).unwrap();
        let a4 = Paper::by_name("A4").unwrap();
        let e = art.on_paper(&a4, 0.01).unwrap_err().to_string();
        assert!(e.contains("does not fit on A4"), "{e}");
        let big = Paper {
            name: "big".into(),
            width: 2.0,
            height: 2.0,
        };
        let moved = art.on_paper(&big, 0.0).unwrap();
        assert_eq!(moved.size(), [2.0, 2.0]);
        let shift = (2.0 - builtin::SIX_FEET) / 2.0;
        let before = art.layout().placed_markers()[0].center;
        let after = moved.layout().placed_markers()[0].center;
        assert!((after.x - before.x - shift).abs() < 1e-12);
        assert!((after.y - before.y - shift).abs() < 1e-12);
    }
}
