//! From camera images to marker sightings: detection inside a region of interest that follows
//! the marker, and the marker's pose from its four corners.
//!
//! While the marker is tracked, only a window around its last corners (grown by the motion
//! allowed between frames) is read; otherwise the whole image. [`Perception::roi`] says which
//! window the next image needs, so a caller with a sensor that can crop (or a simulator that
//! renders) can provide just that window.
//!
//! With odometry ([`Perception::predict`]) the last sighting is carried along with the robot:
//! the window is where the marker must be now, and while the marker is out of view (turned
//! away, or beside the view as the robot closes in) no whole image is searched for it, save
//! a rare check that the prediction is not wrong.

use nalgebra::{Point2, Vector2};
use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_geometry::{CameraModel, Pose};
use tagtrail_image::GrayImage;
use tagtrail_markers::Dictionary;

use crate::error::DockError;
use crate::frames::Se2;

/// A rectangle of pixels `[x0, x0 + width) × [y0, y0 + height)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Roi {
    /// Left column.
    pub x0: usize,
    /// Top row.
    pub y0: usize,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

impl Roi {
    /// The whole `camera` image.
    pub fn full(camera: &CameraModel) -> Roi {
        Roi {
            x0: 0,
            y0: 0,
            width: camera.width as usize,
            height: camera.height as usize,
        }
    }

    /// Pixels in the window.
    pub fn area(&self) -> usize {
        self.width * self.height
    }

    /// Whether `other` lies inside this window.
    pub fn contains(&self, other: &Roi) -> bool {
        other.x0 >= self.x0
            && other.y0 >= self.y0
            && other.x0 + other.width <= self.x0 + self.width
            && other.y0 + other.height <= self.y0 + self.height
    }

    /// The camera that renders exactly this window of `camera`'s image.
    pub fn camera(&self, camera: &CameraModel) -> CameraModel {
        CameraModel {
            width: self.width as u32,
            height: self.height as u32,
            cx: camera.cx - self.x0 as f64,
            cy: camera.cy - self.y0 as f64,
            ..*camera
        }
    }

    /// Copies the window out of a full image.
    pub fn crop(&self, img: &GrayImage) -> GrayImage {
        let mut data = Vec::with_capacity(self.area());
        for y in self.y0..self.y0 + self.height {
            data.extend_from_slice(&img.row(y)[self.x0..self.x0 + self.width]);
        }
        GrayImage::from_vec(self.width, self.height, data).expect("window inside the image")
    }
}

/// The dock marker seen in one image.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerSighting {
    /// `T_camera_marker` (IPPE's better solution, refined).
    pub t_camera_marker: Pose,
    /// Reprojection error ratio of the other IPPE solution to this one (near 1: ambiguous).
    pub ambiguity: f64,
    /// RMS reprojection error of the corners, pixels.
    pub rms_px: f64,
    /// Corners TL, TR, BR, BL in the full image, pixels.
    pub corners: [Point2<f64>; 4],
}

/// What one image gave.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameResult {
    /// When the image was exposed, seconds (the caller's clock).
    pub capture_time: f64,
    /// The dock marker, when found.
    pub dock: Option<MarkerSighting>,
    /// Ids of other markers of the dictionary seen (a wrong id configured shows up here).
    pub other_ids: Vec<usize>,
}

/// Parameters of perception.
#[derive(Debug, Clone, PartialEq)]
pub struct PerceptionConfig {
    /// The detector's parameters.
    pub detect: DetectConfig,
    /// Window growth around the last corners: a fraction of their extent (default 0.25).
    pub roi_grow: f64,
    /// And at least this many pixels on each side (default 8: the corner refinement's
    /// profiles reach 5 px across an edge, and predicted corners are off by a pixel or two;
    /// 16 cost 14 % more instructions per docking for no better docking).
    pub roi_margin_px: usize,
    /// The growth instead while odometry predicts the corners ([`Perception::predict`]):
    /// they are then off by its error over one frame, not by the motion (default 0.1).
    pub predicted_grow: f64,
    /// Images without the marker after which the whole image is searched again (default 2;
    /// each miss before that triples the window's growth).
    pub roi_patience: u32,
    /// While nothing is tracked, read only every n-th image (default 5): a whole-image
    /// search costs ~10x a tracked window, and at 10-15 fps a few searches a second find
    /// a marker as fast as the robot can turn to it. With odometry this holds for the first
    /// image of a search and while the robot moves; turning, [`Self::search_turn`] decides.
    pub search_every: u32,
    /// While odometry puts the marker out of view, search the whole image only every n-th
    /// image (default 12), in case the prediction is wrong.
    pub unseen_search_every: u32,
    /// With odometry ([`Perception::predict`]), a search reads the whole image again only
    /// when the camera has turned this fraction of its horizontal field of view (> 0)
    /// beyond the headings already searched from where it stands (within 3 cm), or at a
    /// turning point of its sweep at least a quarter of that beyond them (default 0.35): an
    /// image a few degrees on from the last shows little new. A 70° camera then reads one
    /// image every 24.5° of new headings instead of every 14° of turning, and every bearing
    /// still falls well inside two images.
    pub search_turn: f64,
    /// Otherwise (standing, or turning back over headings already searched) a search reads
    /// every n-th image (default 20).
    pub search_still_every: u32,
    /// A whole-image search reads the image binned `n×n` (1..=4; default 2: a quarter of the
    /// pixels, as AprilTag's `quad_decimate`). Tracked windows are read at full resolution.
    /// The docking marker is at least ~30 px across in the whole image where the
    /// simulator starts (1 m away), 15 px binned; on 200 start images binning by 2 and 3
    /// found every marker the full image did, with corners within 0.4 px of the full
    /// image's (median 0.04 px) for 2; by 4 it lost 24 of 158.
    pub search_binning: usize,
    /// Re-read a tracked marker from where it is expected before searching its window
    /// (default true; see [`Detector::reread`]).
    pub reread: bool,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        PerceptionConfig {
            detect: DetectConfig::default(),
            roi_grow: 0.25,
            roi_margin_px: 8,
            predicted_grow: 0.1,
            roi_patience: 2,
            search_every: 5,
            unseen_search_every: 12,
            search_turn: 0.35,
            search_still_every: 20,
            search_binning: 2,
            reread: true,
        }
    }
}

/// Detector, camera, dock marker and the tracking window.
#[derive(Debug, Clone)]
pub struct Perception {
    detector: Detector,
    camera: CameraModel,
    marker_id: usize,
    marker_side: f64,
    config: PerceptionConfig,
    /// Corners the window is built around: the last sighting's, or where odometry puts it.
    last: Option<[Point2<f64>; 4]>,
    misses: u32,
    idle: u32,
    /// Odometry at the next image's capture and `T_robot_camera`, from [`Self::predict`].
    odometry: Option<(Se2, Pose)>,
    /// `T_odom_marker` of the last sighting, when odometry was given.
    anchor: Option<Pose>,
    /// Odometry puts the marker outside the next image.
    unseen: bool,
    /// The window of the last image read.
    last_roi: Option<Roi>,
    /// The odometry heading, unwrapped, at the next image's capture; the sign of the turn
    /// into it; and whether a search's turn reversed (a sweep's end) since its last whole
    /// image, kept until the next one is read (the reversal's own image may be lost).
    heading: Option<f64>,
    turn_sign: f64,
    reversed: bool,
    /// Headings whose whole image was searched since the marker was last known.
    searched: Option<Searched>,
}

/// The span of headings `[lo, hi]` (unwrapped, rad) searched whole from odometry position
/// `at`.
#[derive(Debug, Clone, Copy)]
struct Searched {
    lo: f64,
    hi: f64,
    at: (f64, f64),
}

/// A search that has moved this far (m) from where it started sees another scene.
const SEARCH_MOVE_M: f64 = 0.03;

impl Perception {
    /// A perception stage for marker `marker_id` of `dictionary`, side `marker_side` metres.
    pub fn new(
        camera: CameraModel,
        dictionary: Dictionary,
        marker_id: usize,
        marker_side: f64,
        config: PerceptionConfig,
    ) -> Result<Self, DockError> {
        camera.validate()?;
        if !(marker_side.is_finite() && marker_side > 0.0) {
            return Err(DockError::invalid("marker_side", "> 0", marker_side));
        }
        if marker_id >= dictionary.len() {
            return Err(DockError::invalid(
                "marker_id",
                format!("below {} ({})", dictionary.len(), dictionary.name()),
                marker_id,
            ));
        }
        if !(config.search_turn.is_finite() && config.search_turn > 0.0) {
            return Err(DockError::invalid(
                "search_turn",
                "finite and > 0",
                config.search_turn,
            ));
        }
        if !(1..=4).contains(&config.search_binning) {
            return Err(DockError::invalid(
                "search_binning",
                "in 1..=4",
                config.search_binning,
            ));
        }
        for (name, v) in [
            ("roi_grow", config.roi_grow),
            ("predicted_grow", config.predicted_grow),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DockError::invalid(name, "finite and >= 0", v));
            }
        }
        for (name, v) in [
            ("roi_patience", config.roi_patience),
            ("search_every", config.search_every),
            ("unseen_search_every", config.unseen_search_every),
            ("search_still_every", config.search_still_every),
        ] {
            if v == 0 {
                return Err(DockError::invalid(name, "at least 1", v));
            }
        }
        let detector = Detector::new(config.detect.clone(), vec![dictionary])?;
        Ok(Perception {
            detector,
            camera,
            marker_id,
            marker_side,
            config,
            last: None,
            misses: 0,
            idle: u32::MAX / 2,
            odometry: None,
            anchor: None,
            unseen: false,
            last_roi: None,
            heading: None,
            turn_sign: 0.0,
            reversed: false,
            searched: None,
        })
    }

    /// The camera model.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// The window of the next image that will be read.
    pub fn roi(&self) -> Roi {
        let (w, h) = (self.camera.width as f64, self.camera.height as f64);
        let Some(c) = self.last else {
            return Roi::full(&self.camera);
        };
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for q in &c {
            x0 = x0.min(q.x);
            y0 = y0.min(q.y);
            x1 = x1.max(q.x);
            y1 = y1.max(q.y);
        }
        // After a miss the window widens (the marker moved more than expected) before the
        // whole image is searched.
        let widen = 1.0 + 2.0 * self.misses as f64;
        // An anchor exists only where odometry was given.
        let fraction = if self.anchor.is_some() {
            self.config.predicted_grow
        } else {
            self.config.roi_grow
        };
        let grow = |extent: f64| (extent * fraction).max(self.config.roi_margin_px as f64) * widen;
        let (gx, gy) = (grow(x1 - x0), grow(y1 - y0));
        let x0 = (x0 - gx).floor().clamp(0.0, w - 1.0);
        let y0 = (y0 - gy).floor().clamp(0.0, h - 1.0);
        let x1 = (x1 + gx).ceil().clamp(x0 + 1.0, w);
        let y1 = (y1 + gy).ceil().clamp(y0 + 1.0, h);
        let want = Roi {
            x0: x0 as usize,
            y0: y0 as usize,
            width: (x1 - x0) as usize,
            height: (y1 - y0) as usize,
        };
        // A window that still holds the wanted one, and is not much larger, is kept: the
        // window then stays put while the robot does (a simulator reuses its render).
        match self.last_roi {
            Some(r) if r.contains(&want) && r.area() * 4 <= want.area() * 5 => r,
            _ => want,
        }
    }

    /// Whether the next image will be read (always while tracking; while searching, every
    /// `search_every`-th, or with odometry by the headings searched, see
    /// [`PerceptionConfig::search_turn`]). Call [`skip`](Self::skip) for an image that is
    /// not read.
    pub fn will_read(&self) -> bool {
        if self.last.is_some() {
            return true;
        }
        if self.unseen {
            return self.idle + 1 >= self.config.unseen_search_every;
        }
        match self.unsearched() {
            // Moved on: another scene, searched as without odometry.
            Some(new) if new.is_infinite() => self.idle + 1 >= self.config.search_every,
            Some(new) => {
                // The pinhole's field of view (distortion widens it a little).
                let fov = 2.0 * (self.camera.width as f64 / 2.0 / self.camera.fx).atan();
                let step = self.config.search_turn * fov;
                new >= step
                    || (self.reversed && new >= step / 4.0)
                    || self.idle + 1 >= self.config.search_still_every
            }
            None => self.idle + 1 >= self.config.search_every,
        }
    }

    /// How far (rad) the next image's heading lies beyond the headings searched from here;
    /// `None` without odometry or before the first whole image of this search.
    fn unsearched(&self) -> Option<f64> {
        let (s, theta, (odom, _)) = (self.searched?, self.heading?, self.odometry?);
        if (odom.x - s.at.0).hypot(odom.y - s.at.1) > SEARCH_MOVE_M {
            return Some(f64::INFINITY);
        }
        if s.hi - s.lo >= std::f64::consts::TAU {
            return Some(0.0);
        }
        Some((theta - s.hi).max(s.lo - theta).max(0.0))
    }

    /// Adds the next image's heading to the searched span (a whole image without the marker).
    fn searched_here(&mut self) {
        let (Some(theta), Some((odom, _))) = (self.heading, self.odometry) else {
            return;
        };
        self.reversed = false;
        self.searched = match self.searched {
            Some(s) if self.unsearched() != Some(f64::INFINITY) => Some(Searched {
                lo: s.lo.min(theta),
                hi: s.hi.max(theta),
                at: s.at,
            }),
            _ => Some(Searched {
                lo: theta,
                hi: theta,
                at: (odom.x, odom.y),
            }),
        };
    }

    /// Counts an image that was not read.
    pub fn skip(&mut self) {
        self.idle = self.idle.saturating_add(1);
    }

    /// Reads a whole image.
    pub fn process(&mut self, img: &GrayImage, capture_time: f64) -> FrameResult {
        let roi = self.roi();
        if roi == Roi::full(&self.camera) {
            self.process_window(img, roi, capture_time)
        } else {
            self.process_window(&roi.crop(img), roi, capture_time)
        }
    }

    /// How window `roi` is read: binned `n×n` (a whole-image search,
    /// [`PerceptionConfig::search_binning`]) or 1 (as it is).
    pub fn binning_of(&self, roi: &Roi) -> usize {
        if *roi == Roi::full(&self.camera) {
            self.config.search_binning
        } else {
            1
        }
    }

    /// Reads the window `roi` of an image (`window` holds just those pixels). A window read
    /// binned ([`Self::binning_of`]) may come binned already (a simulator renders it so:
    /// `roi.width / n` by `roi.height / n` pixels) or whole, and is then binned here.
    pub fn process_window(
        &mut self,
        window: &GrayImage,
        roi: Roi,
        capture_time: f64,
    ) -> FrameResult {
        let n = self.binning_of(&roi);
        let binned;
        let (window, n) = if n == 1 {
            (window, 1)
        } else if (window.width(), window.height()) == (roi.width / n, roi.height / n) {
            (window, n)
        } else {
            binned = window.binned(n);
            (&binned, n)
        };
        // Binned pixel i sees pixels n·i .. n·i + n: its centre is at n·i + (n − 1)/2.
        let (scale, shift) = (n as f64, (n as f64 - 1.0) / 2.0);
        self.idle = 0;
        self.last_roi = Some(roi);
        let mut result = FrameResult {
            capture_time,
            dock: None,
            other_ids: Vec::new(),
        };
        let offset = Vector2::new(roi.x0 as f64, roi.y0 as f64);
        // A tracked marker is first re-read from the corners it is expected at (no
        // segmentation: the search's corner refinement and decode, the dock's code in the
        // expected orientation, a pattern check that must not reject it; a fraction of the
        // cost); the window is searched when that fails.
        let reread = match self.last {
            Some(c) if n == 1 && self.config.reread => {
                self.detector
                    .reread(window, 0, self.marker_id, &c.map(|q| q - offset), true)
            }
            _ => None,
        };
        let detections = match reread {
            Some(d) => vec![d],
            None => self.detector.detect(window),
        };
        for d in detections {
            if d.id != self.marker_id {
                result.other_ids.push(d.id);
                continue;
            }
            if result.dock.is_some() {
                continue;
            }
            let corners = d
                .corners
                .map(|q| q * scale + Vector2::repeat(shift) + offset);
            if let Ok(p) = tagtrail_pose::solve_square(&self.camera, self.marker_side, &corners) {
                result.dock = Some(MarkerSighting {
                    t_camera_marker: p.best.t_camera_object,
                    ambiguity: p.ambiguity,
                    rms_px: p.best.rms,
                    corners,
                });
            }
        }
        if result.dock.is_some() {
            self.searched = None;
        } else if roi == Roi::full(&self.camera) {
            self.searched_here();
        }
        match &result.dock {
            Some(s) => {
                self.last = Some(s.corners);
                self.misses = 0;
                self.anchor = self
                    .odometry
                    .map(|(odom, t_rc)| odom.to_pose(0.0) * t_rc * s.t_camera_marker);
            }
            // Not finding a marker that odometry puts out of view is no miss.
            None if self.unseen => {}
            None => {
                self.misses += 1;
                if self.misses >= self.config.roi_patience {
                    self.last = None;
                }
            }
        }
        result
    }

    /// Forgets the tracked window (the next image is read whole).
    pub fn reset(&mut self) {
        self.last = None;
        self.misses = 0;
        self.idle = u32::MAX / 2;
        self.odometry = None;
        self.anchor = None;
        self.unseen = false;
        self.last_roi = None;
        self.heading = None;
        self.turn_sign = 0.0;
        self.reversed = false;
        self.searched = None;
    }

    /// Gives the odometry `T_odom_robot` at the next image's capture and the camera's mount
    /// `T_robot_camera`; call it before each image. The last sighting, carried by odometry,
    /// then says where the marker is: the window is built around its projected corners
    /// while they are within half `roi_margin_px` of the image, and when they are farther
    /// out the whole image is searched only every `unseen_search_every`-th image. After
    /// `roi_patience` misses in a row (a miss with a predicted corner outside the image does
    /// not count) the prediction is not trusted until the marker is found again (by the
    /// whole-image search). While nothing is tracked, the headings it gives decide which
    /// images a search reads ([`PerceptionConfig::search_turn`]).
    pub fn predict(&mut self, t_odom_robot: &Se2, t_robot_camera: &Pose) {
        let last_theta = self.odometry.map(|(o, _)| o.theta);
        self.odometry = Some((*t_odom_robot, *t_robot_camera));
        self.track_heading(last_theta, t_odom_robot.theta);
        self.unseen = false;
        let Some(anchor) = self.anchor else { return };
        if self.misses >= self.config.roi_patience {
            return;
        }
        let t_camera_marker = (t_odom_robot.to_pose(0.0) * t_robot_camera).inverse() * anchor;
        let mut corners = [Point2::origin(); 4];
        let (w, h) = (self.camera.width as f64, self.camera.height as f64);
        // The detector rejects a marker that leaves the image, but odometry is off by a few
        // pixels: a window is read while every corner is within `m` of the image, and a miss
        // with a corner outside is not held against the prediction.
        let m = self.config.roi_margin_px as f64 / 2.0;
        let within = |px: &Point2<f64>, m: f64| {
            px.x >= -m && px.x <= w - 1.0 + m && px.y >= -m && px.y <= h - 1.0 + m
        };
        let (mut near, mut inside) = (true, true);
        for (c, p) in corners
            .iter_mut()
            .zip(tagtrail_pose::marker_object_points(self.marker_side))
        {
            // Near the image plane the lens model is meaningless: the marker is not readable.
            let q = t_camera_marker * p;
            match self.camera.project(&q).filter(|_| q.z > 0.05) {
                Some(px) => {
                    near &= within(&px, m);
                    inside &= within(&px, 0.0);
                    *c = px;
                }
                None => near = false,
            }
        }
        self.unseen = !inside;
        self.last = near.then_some(corners);
    }

    /// Unwraps the odometry heading and, while searching, notes a reversal of the turn (a
    /// sweep's end). Tracking forgets the turn, so a search starts without one.
    fn track_heading(&mut self, last: Option<f64>, theta: f64) {
        let d = last.map_or(0.0, |l| crate::frames::wrap(theta - l));
        self.heading = Some(self.heading.map_or(theta, |h| h + d));
        if self.last.is_some() {
            self.turn_sign = 0.0;
            self.reversed = false;
            return;
        }
        // Below this a turn is standing still (odometry noise).
        const STILL: f64 = 1e-4;
        if d.abs() > STILL {
            let sign = d.signum();
            self.reversed |= self.turn_sign != 0.0 && sign != self.turn_sign;
            self.turn_sign = sign;
        }
    }

    /// Moves the tracked window for a turn of the robot by `dtheta` radians (left positive)
    /// since the last image, from odometry or a gyro: the scene shifts by about `fx·dθ`
    /// pixels, so the window follows it instead of losing the marker after a turn.
    pub fn predict_turn(&mut self, dtheta: f64) {
        let Some(c) = &mut self.last else { return };
        let dx = self.camera.fx * dtheta;
        for q in c.iter_mut() {
            q.x += dx;
        }
        let w = self.camera.width as f64;
        if c.iter().all(|q| q.x < 0.0) || c.iter().all(|q| q.x > w) {
            self.last = None;
        }
    }
}
