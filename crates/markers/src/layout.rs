//! Layouts: where markers (and a ChArUco chessboard, and a line track) sit on a board or an
//! arena floor. One schema for boards and arenas; see `docs/layout.md` for the file format.
//!
//! Frame: the layout frame is the arena/world frame — x right, y up, z up out of the floor,
//! metres, origin at the bottom-left corner of the sheet. A marker's own frame has x to its
//! right and y to its top edge; `angle` turns it counter-clockwise about +z. Corners are listed
//! TL, TR, BR, BL in the marker's own frame, as OpenCV does.

use nalgebra::{Point2, Point3, Vector2};
use serde::{Deserialize, Serialize};

use crate::{Dictionary, MarkersError};

/// Most markers a layout may hold (far more than any dictionary has ids).
pub const MAX_MARKERS: usize = 100_000;

/// A whole layout file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// Human-readable name.
    pub name: String,
    /// Dictionary of the layout's markers (OpenCV name, or the name of a custom dictionary).
    pub dictionary: String,
    /// Extent of the sheet or floor `[width, height]`, metres.
    pub size: [f64; 2],
    /// Black border of every marker, in cells (OpenCV's `borderBits`, default 1).
    #[serde(default = "one")]
    pub border_bits: usize,
    /// Markers placed one by one.
    #[serde(default, rename = "marker", skip_serializing_if = "Vec::is_empty")]
    pub markers: Vec<MarkerPlacement>,
    /// Grids of markers (OpenCV GridBoards).
    #[serde(default, rename = "grid", skip_serializing_if = "Vec::is_empty")]
    pub grids: Vec<GridSpec>,
    /// A ChArUco board.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charuco: Option<CharucoSpec>,
    /// The line a robot must follow.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track: Option<Track>,
    /// The marker carried by the robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotMarker>,
}

fn one() -> usize {
    1
}

/// One marker on the layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerPlacement {
    /// Marker id in the layout's dictionary.
    pub id: usize,
    /// Side of the marker including its border, metres.
    pub side: f64,
    /// Centre `[x, y]`, metres.
    pub center: [f64; 2],
    /// Counter-clockwise turn about +z, radians; 0 = the marker's top edge faces +y.
    #[serde(default)]
    pub angle: f64,
}

/// An OpenCV GridBoard placed on the layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Markers per row.
    pub markers_x: usize,
    /// Number of rows.
    pub markers_y: usize,
    /// Marker side, metres.
    pub marker: f64,
    /// Gap between markers, metres.
    pub separation: f64,
    /// Bottom-left corner of the bottom-left marker, metres.
    #[serde(default)]
    pub origin: [f64; 2],
    /// Id of the top-left marker; ids run row by row from the top, as in OpenCV.
    #[serde(default)]
    pub first_id: usize,
    /// Measured centre-to-centre pitch `[x, y]` when the print differs from
    /// `marker + separation` (e.g. the e-Yantra strip), metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch: Option<[f64; 2]>,
}

/// An OpenCV ChArUco board placed on the layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CharucoSpec {
    /// Chessboard squares along x.
    pub squares_x: usize,
    /// Chessboard squares along y.
    pub squares_y: usize,
    /// Square side, metres.
    pub square: f64,
    /// Marker side, metres.
    pub marker: f64,
    /// Bottom-left corner of the chessboard, metres.
    #[serde(default)]
    pub origin: [f64; 2],
    /// Id of the first marker.
    #[serde(default)]
    pub first_id: usize,
    /// OpenCV's legacy pattern (before 4.6): with an even number of rows the chessboard
    /// starts with a white square at the top-left.
    #[serde(default)]
    pub legacy: bool,
}

/// The line track: paths between nodes, each a chain of straight and circular pieces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Track {
    /// Line width, metres.
    pub width: f64,
    /// Branches of the track graph.
    #[serde(rename = "path")]
    pub paths: Vec<TrackPath>,
    /// Node where a run starts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<u32>,
    /// Node where a run ends.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finish: Option<u32>,
}

/// One branch of the track, from node `from` to node `to`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackPath {
    /// Node at the start.
    #[serde(default)]
    pub from: u32,
    /// Node at the end.
    #[serde(default)]
    pub to: u32,
    /// Pieces, drawn in order.
    pub elements: Vec<TrackElement>,
}

/// A piece of track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackElement {
    /// A polyline through the points, metres.
    Line(Vec<[f64; 2]>),
    /// A circular arc.
    Arc {
        /// Centre, metres.
        center: [f64; 2],
        /// Radius, metres.
        radius: f64,
        /// Start angle, radians from +x, counter-clockwise.
        start: f64,
        /// Signed sweep, radians (positive = counter-clockwise).
        sweep: f64,
    },
}

/// Which of the marker's axes points along the robot's forward direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Forward {
    /// The marker's top edge faces forward (the e-Yantra robots).
    #[default]
    Up,
    /// The marker's right edge faces forward.
    Right,
    /// The marker's bottom edge faces forward.
    Down,
    /// The marker's left edge faces forward.
    Left,
}

/// The marker on the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotMarker {
    /// Dictionary of the robot marker.
    pub dictionary: String,
    /// Marker id.
    pub id: usize,
    /// Side, metres.
    pub side: f64,
    /// Height of the marker plane above the floor, metres.
    pub height: f64,
    /// Marker axis that points forward.
    #[serde(default)]
    pub forward: Forward,
    /// Robot reference point relative to the marker centre in the robot frame
    /// (x forward, y left), metres.
    #[serde(default)]
    pub offset: [f64; 2],
}

/// A marker with its corners in the layout frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedMarker {
    /// Marker id.
    pub id: usize,
    /// Side, metres.
    pub side: f64,
    /// Centre, metres (z = 0).
    pub center: Point2<f64>,
    /// Counter-clockwise turn about +z, radians.
    pub angle: f64,
    /// Corners TL, TR, BR, BL in the layout frame, z = 0.
    pub corners: [Point3<f64>; 4],
}

/// A chessboard square of a ChArUco board (black squares only; white ones hold markers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Square {
    /// Bottom-left corner, metres.
    pub min: Point2<f64>,
    /// Side, metres.
    pub side: f64,
}

impl PlacedMarker {
    /// Places a marker from centre, side and angle.
    pub fn new(id: usize, side: f64, center: Point2<f64>, angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        let h = side / 2.0;
        let local = [(-h, h), (h, h), (h, -h), (-h, -h)];
        let corners = local
            .map(|(x, y)| Point3::new(center.x + c * x - s * y, center.y + s * x + c * y, 0.0));
        PlacedMarker {
            id,
            side,
            center,
            angle,
            corners,
        }
    }
}

impl Layout {
    /// Parses a layout from TOML text and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self, MarkersError> {
        let layout: Layout =
            toml::from_str(text).map_err(|e| MarkersError::Layout(e.to_string()))?;
        layout.validate()?;
        Ok(layout)
    }

    /// The layout as TOML text.
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(self).expect("a layout always serialises")
    }

    /// Checks sizes, ids against the dictionary (when it is a predefined one), duplicate ids,
    /// and that the robot marker cannot be confused with an arena marker.
    pub fn validate(&self) -> Result<(), MarkersError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(MarkersError::invalid(name, "finite and > 0", v))
            }
        };
        positive("size[0]", self.size[0])?;
        positive("size[1]", self.size[1])?;
        if self.border_bits == 0 {
            return Err(MarkersError::invalid("border_bits", "at least 1", 0));
        }
        for m in &self.markers {
            positive("marker side", m.side)?;
            if !(m.center.iter().all(|v| v.is_finite()) && m.angle.is_finite()) {
                return Err(MarkersError::invalid(
                    "marker center/angle",
                    "finite",
                    format!("{:?}", m.center),
                ));
            }
        }
        for g in &self.grids {
            positive("grid marker", g.marker)?;
            if g.markers_x == 0 || g.markers_y == 0 {
                return Err(MarkersError::invalid(
                    "grid markers_x/markers_y",
                    "at least 1",
                    0,
                ));
            }
            if g.separation.is_nan() || g.separation < 0.0 {
                return Err(MarkersError::invalid(
                    "grid separation",
                    ">= 0",
                    g.separation,
                ));
            }
        }
        if let Some(c) = &self.charuco {
            positive("charuco square", c.square)?;
            positive("charuco marker", c.marker)?;
            if c.marker >= c.square {
                return Err(MarkersError::invalid(
                    "charuco marker",
                    format!("smaller than the square ({})", c.square),
                    c.marker,
                ));
            }
            if c.squares_x < 2 || c.squares_y < 2 {
                return Err(MarkersError::invalid(
                    "charuco squares_x/squares_y",
                    "at least 2",
                    c.squares_x.min(c.squares_y),
                ));
            }
        }
        if let Some(t) = &self.track {
            positive("track width", t.width)?;
            for p in &t.paths {
                for e in &p.elements {
                    match e {
                        TrackElement::Line(pts) if pts.len() < 2 => {
                            return Err(MarkersError::invalid(
                                "track line",
                                "at least 2 points",
                                pts.len(),
                            ));
                        }
                        TrackElement::Arc {
                            radius,
                            start,
                            sweep,
                            center,
                        } => {
                            positive("track arc radius", *radius)?;
                            if !(start.is_finite()
                                && sweep.is_finite()
                                && center.iter().all(|v| v.is_finite()))
                                || sweep.abs() > 4.0 * std::f64::consts::PI
                            {
                                return Err(MarkersError::invalid(
                                    "track arc",
                                    "finite, with |sweep| at most 4π",
                                    format!("start {start}, sweep {sweep}"),
                                ));
                            }
                        }
                        TrackElement::Line(pts) if pts.iter().flatten().any(|v| !v.is_finite()) => {
                            return Err(MarkersError::invalid(
                                "track line",
                                "finite points",
                                "a NaN or infinite coordinate",
                            ));
                        }
                        _ => {}
                    }
                }
            }
        }
        // Count before expanding, so that a malformed file cannot exhaust memory.
        let mut count = self.markers.len() as u128;
        for g in &self.grids {
            count += g.markers_x as u128 * g.markers_y as u128;
        }
        if let Some(c) = &self.charuco {
            count += c.squares_x as u128 * c.squares_y as u128;
        }
        if count > MAX_MARKERS as u128 {
            return Err(MarkersError::invalid(
                "number of markers",
                format!("at most {MAX_MARKERS}"),
                count,
            ));
        }
        let placed = self.placed_markers();
        let mut ids: Vec<usize> = placed.iter().map(|m| m.id).collect();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(MarkersError::Layout(format!(
                "marker id {} is placed twice",
                w[0]
            )));
        }
        if let Ok(dict) = Dictionary::predefined(&self.dictionary)
            && let Some(&id) = ids.iter().find(|&&id| id >= dict.len())
        {
            return Err(MarkersError::IdOutOfRange {
                dictionary: dict.name().to_string(),
                id,
                count: dict.len(),
            });
        }
        if let Some(r) = &self.robot {
            positive("robot side", r.side)?;
            if !(r.height.is_finite() && r.height >= 0.0) {
                return Err(MarkersError::invalid(
                    "robot height",
                    "finite and >= 0",
                    r.height,
                ));
            }
            let same_dict = r.dictionary.eq_ignore_ascii_case(&self.dictionary);
            if same_dict && ids.binary_search(&r.id).is_ok() {
                return Err(MarkersError::Layout(format!(
                    "robot marker {} id {} is also an arena marker: the robot could not be told from the arena",
                    r.dictionary, r.id
                )));
            }
        }
        Ok(())
    }

    /// Every marker of the layout (single placements, grids and the ChArUco board's), with its
    /// corners in the layout frame, sorted by id.
    pub fn placed_markers(&self) -> Vec<PlacedMarker> {
        let mut out: Vec<PlacedMarker> = self
            .markers
            .iter()
            .map(|m| {
                PlacedMarker::new(m.id, m.side, Point2::new(m.center[0], m.center[1]), m.angle)
            })
            .collect();
        for g in &self.grids {
            out.extend(g.placed_markers());
        }
        if let Some(c) = &self.charuco {
            out.extend(c.placed_markers());
        }
        out.sort_by_key(|m| m.id);
        out
    }
}

impl GridSpec {
    /// The grid's markers, ids row by row from the top row, as OpenCV's GridBoard.
    pub fn placed_markers(&self) -> Vec<PlacedMarker> {
        let [px, py] = self
            .pitch
            .unwrap_or([self.marker + self.separation, self.marker + self.separation]);
        let mut out = Vec::with_capacity(self.markers_x * self.markers_y);
        for row in 0..self.markers_y {
            for col in 0..self.markers_x {
                let center = Point2::new(
                    self.origin[0] + self.marker / 2.0 + col as f64 * px,
                    self.origin[1] + self.marker / 2.0 + (self.markers_y - 1 - row) as f64 * py,
                );
                out.push(PlacedMarker::new(
                    self.first_id + row * self.markers_x + col,
                    self.marker,
                    center,
                    0.0,
                ));
            }
        }
        out
    }
}

impl CharucoSpec {
    /// True when square (x, y), counted from the top-left, is white and holds a marker
    /// (OpenCV ≥ 4.6: `(x + y)` odd; legacy pattern with an even row count: even).
    pub fn has_marker(&self, x: usize, y: usize) -> bool {
        if self.legacy && self.squares_y.is_multiple_of(2) {
            (x + y).is_multiple_of(2)
        } else {
            !(x + y).is_multiple_of(2)
        }
    }

    /// Bottom-left corner of square (x, y) counted from the top-left, in the layout frame.
    fn square_min(&self, x: usize, y: usize) -> Point2<f64> {
        Point2::new(
            self.origin[0] + x as f64 * self.square,
            self.origin[1] + (self.squares_y - 1 - y) as f64 * self.square,
        )
    }

    /// The board's markers, ids in OpenCV's order (row by row from the top).
    pub fn placed_markers(&self) -> Vec<PlacedMarker> {
        let mut out = Vec::new();
        let mut id = self.first_id;
        for y in 0..self.squares_y {
            for x in 0..self.squares_x {
                if self.has_marker(x, y) {
                    let c = self.square_min(x, y) + Vector2::repeat(self.square / 2.0);
                    out.push(PlacedMarker::new(id, self.marker, c, 0.0));
                    id += 1;
                }
            }
        }
        out
    }

    /// The black squares.
    pub fn black_squares(&self) -> Vec<Square> {
        let mut out = Vec::new();
        for y in 0..self.squares_y {
            for x in 0..self.squares_x {
                if !self.has_marker(x, y) {
                    out.push(Square {
                        min: self.square_min(x, y),
                        side: self.square,
                    });
                }
            }
        }
        out
    }

    /// Inner chessboard corners in OpenCV's id order (row by row from the top-left).
    pub fn chessboard_corners(&self) -> Vec<Point3<f64>> {
        let mut out = Vec::new();
        for y in 1..self.squares_y {
            for x in 1..self.squares_x {
                out.push(Point3::new(
                    self.origin[0] + x as f64 * self.square,
                    self.origin[1] + (self.squares_y - y) as f64 * self.square,
                    0.0,
                ));
            }
        }
        out
    }
}

impl TrackElement {
    /// Points along the piece, no further apart than `step` metres (arcs are sampled; lines
    /// keep their vertices).
    pub fn sample(&self, step: f64) -> Vec<Point2<f64>> {
        match self {
            TrackElement::Line(pts) => pts.iter().map(|p| Point2::new(p[0], p[1])).collect(),
            TrackElement::Arc {
                center,
                radius,
                start,
                sweep,
            } => {
                let n = ((radius * sweep.abs()) / step.max(1e-6)).ceil().max(1.0) as usize;
                (0..=n)
                    .map(|i| {
                        let a = start + sweep * i as f64 / n as f64;
                        Point2::new(center[0] + radius * a.cos(), center[1] + radius * a.sin())
                    })
                    .collect()
            }
        }
    }
}

impl TrackPath {
    /// The whole branch as one polyline sampled every `step` metres or finer.
    pub fn polyline(&self, step: f64) -> Vec<Point2<f64>> {
        let mut out: Vec<Point2<f64>> = Vec::new();
        for e in &self.elements {
            for p in e.sample(step) {
                if out.last().is_none_or(|q| (q - p).norm() > 1e-12) {
                    out.push(p);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_matches_opencv_corner_layout() {
        // marker_layout.csv of the e-Yantra arena: 22x2, 6 cm + 1 cm, id 0 top-left with
        // TL = (0, 0.13), id 22 bottom-left with BL = (0, 0).
        let g = GridSpec {
            markers_x: 22,
            markers_y: 2,
            marker: 0.06,
            separation: 0.01,
            origin: [0.0, 0.0],
            first_id: 0,
            pitch: None,
        };
        let m = g.placed_markers();
        assert_eq!(m.len(), 44);
        assert!((m[0].corners[0] - Point3::new(0.0, 0.13, 0.0)).norm() < 1e-12);
        assert!((m[0].corners[2] - Point3::new(0.06, 0.07, 0.0)).norm() < 1e-12);
        assert_eq!(m[22].id, 22);
        assert!((m[22].corners[3] - Point3::new(0.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((m[43].corners[1] - Point3::new(1.53, 0.06, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn charuco_matches_opencv_marker_squares() {
        // From OpenCV 5.1: CharucoBoard((5,4), 0.04, 0.02); marker square origins (in squares,
        // y down) are (1,0),(3,0),(0,1)... and with setLegacyPattern(True) (0,0),(2,0),(4,0)...
        let mut c = CharucoSpec {
            squares_x: 5,
            squares_y: 4,
            square: 0.04,
            marker: 0.02,
            origin: [0.0, 0.0],
            first_id: 0,
            legacy: false,
        };
        let col_row = |c: &CharucoSpec| -> Vec<(usize, usize)> {
            c.placed_markers()
                .iter()
                .map(|m| {
                    (
                        (m.center.x / 0.04) as usize,
                        3 - (m.center.y / 0.04) as usize,
                    )
                })
                .collect()
        };
        assert_eq!(&col_row(&c)[..4], &[(1, 0), (3, 0), (0, 1), (2, 1)]);
        c.legacy = true;
        assert_eq!(&col_row(&c)[..4], &[(0, 0), (2, 0), (4, 0), (1, 1)]);
        assert_eq!(c.placed_markers().len(), 10);
        assert_eq!(c.chessboard_corners().len(), 12);
        // First inner corner: one square right of and one below the top-left corner.
        assert!((c.chessboard_corners()[0] - Point3::new(0.04, 0.12, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn robot_id_clash_and_duplicates_are_rejected() {
        let text = r#"
            name = "t"
            dictionary = "DICT_5X5_250"
            size = [1.0, 1.0]
            [[marker]]
            id = 3
            side = 0.06
            center = [0.1, 0.1]
            [robot]
            dictionary = "DICT_5X5_250"
            id = 3
            side = 0.09
            height = 0.1
        "#;
        let e = Layout::from_toml_str(text).unwrap_err();
        assert!(e.to_string().contains("also an arena marker"), "{e}");
        let dup = text.replace("id = 3\n            side = 0.09", "id = 4\n            side = 0.09")
            .replace("[robot]", "[[marker]]\n            id = 3\n            side = 0.06\n            center = [0.5, 0.5]\n            [robot]");
        assert!(
            Layout::from_toml_str(&dup)
                .unwrap_err()
                .to_string()
                .contains("placed twice")
        );
        assert!(Layout::from_toml_str("name = 1").is_err());
    }

    #[test]
    fn huge_or_non_finite_layouts_are_rejected_without_expanding() {
        let base = "name = \"t\"\ndictionary = \"DICT_5X5_250\"\nsize = [1.0, 1.0]\n";
        let huge = format!(
            "{base}[[grid]]\nmarkers_x = 100000000\nmarkers_y = 100000000\nmarker = 0.01\nseparation = 0.0\n"
        );
        assert!(
            Layout::from_toml_str(&huge)
                .unwrap_err()
                .to_string()
                .contains("number of markers")
        );
        let arc = format!(
            "{base}[track]\nwidth = 0.02\n[[track.path]]\nelements = [{{ arc = {{ center = [0.5, 0.5], radius = 0.1, start = 0.0, sweep = 1e300 }} }}]\n"
        );
        assert!(
            Layout::from_toml_str(&arc)
                .unwrap_err()
                .to_string()
                .contains("track arc")
        );
    }

    #[test]
    fn rotated_marker_keeps_corner_order() {
        let m = PlacedMarker::new(0, 2.0, Point2::new(0.0, 0.0), std::f64::consts::FRAC_PI_2);
        // A quarter turn CCW moves TL from (-1, 1) to (-1, -1).
        assert!((m.corners[0] - Point3::new(-1.0, -1.0, 0.0)).norm() < 1e-12);
    }
}
