//! One frame, on its own: detect the markers, estimate the camera pose from the arena markers,
//! recover arena markers the detector rejected where the pose says they are, and find the
//! robot marker. Pure: image in, observation out, so frames can run in parallel.

use tagtrail_detect::{Detection, Detector, Rejected, Wanted};
use tagtrail_geometry::CameraModel;
use tagtrail_geometry::nalgebra::Point2;
use tagtrail_image::GrayImage;
use tagtrail_markers::Layout;

use crate::camera_pose::{ArenaPose, MarkerSighting, estimate_arena_pose};
use crate::config::LocalizeConfig;
use crate::record::{FrameRecord, RecordInput, make_record};
use crate::roi::{Hint, Window, crop, project_square, window};
use crate::{ArenaMap, LocalizeError};

/// What one frame shows.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameObservation {
    /// Frame index.
    pub frame: u64,
    /// Timestamp, seconds.
    pub time: f64,
    /// Arena markers seen (detected, then recovered).
    pub arena: Vec<MarkerSighting>,
    /// How many of `arena` were recovered from rejected quads.
    pub recovered: usize,
    /// True when only windows of the frame were searched (a settled fixed camera).
    pub windowed: bool,
    /// The frame's own camera pose.
    pub pose: Option<ArenaPose>,
    /// The robot marker's corners (TL, TR, BR, BL), pixels.
    pub robot: Option<[Point2<f64>; 4]>,
}

/// A configured localizer: arena map, camera, detector and settings.
#[derive(Debug, Clone)]
pub struct Localizer {
    /// The arena.
    pub map: ArenaMap,
    /// The camera.
    pub camera: CameraModel,
    /// The settings.
    pub config: LocalizeConfig,
    detector: Detector,
}

/// The shortest side of a quad.
fn min_side(q: &[Point2<f64>]) -> f64 {
    (0..q.len())
        .map(|k| (q[(k + 1) % q.len()] - q[k]).norm())
        .fold(f64::INFINITY, f64::min)
}

fn area(c: &[Point2<f64>; 4]) -> f64 {
    let mut a = 0.0;
    for k in 0..4 {
        a += c[k].x * c[(k + 1) % 4].y - c[(k + 1) % 4].x * c[k].y;
    }
    a.abs() / 2.0
}

impl Localizer {
    /// Checks the layout, the camera and the settings once.
    pub fn new(
        layout: &Layout,
        camera: &CameraModel,
        config: &LocalizeConfig,
    ) -> Result<Self, LocalizeError> {
        config.validate()?;
        camera
            .validate()
            .map_err(|e| LocalizeError::InvalidConfig {
                field: "camera",
                expected: "a valid camera model",
                value: e.to_string(),
            })?;
        let map = ArenaMap::new(layout)?;
        let detector = Detector::new(
            config.detect.clone(),
            vec![map.dictionary.clone(), map.robot_dictionary.clone()],
        )?;
        Ok(Localizer {
            map,
            camera: *camera,
            config: config.clone(),
            detector,
        })
    }

    /// Whether marker `id` of the detector's dictionary `dictionary` is the robot's.
    fn is_robot(&self, dictionary: usize, id: usize) -> bool {
        let same_dict = self.map.dictionary.name() == self.map.robot_dictionary.name();
        id == self.map.robot.id && (dictionary == 1 || (same_dict && dictionary == 0))
    }

    /// Splits detections into arena sightings and the robot marker (the largest if several).
    fn sort_detections(
        &self,
        detections: &[Detection],
    ) -> (Vec<MarkerSighting>, Option<[Point2<f64>; 4]>) {
        let mut arena: Vec<MarkerSighting> = vec![];
        let mut robot: Option<[Point2<f64>; 4]> = None;
        for d in detections {
            if self.is_robot(d.dictionary, d.id) {
                if robot.is_none_or(|r| area(&d.corners) > area(&r)) {
                    robot = Some(d.corners);
                }
            } else if d.dictionary == 0
                && self.map.corners(d.id).is_some()
                && !arena.iter().any(|s| s.id == d.id)
            {
                arena.push(MarkerSighting {
                    id: d.id,
                    corners: d.corners,
                });
            }
        }
        (arena, robot)
    }

    /// Arena markers the pose projects where the detector rejected a quad (a blurred or
    /// partly shaded marker whose bits did not read).
    fn recover(
        &self,
        pose: &ArenaPose,
        seen: &[MarkerSighting],
        rejected: &[Rejected],
    ) -> Vec<MarkerSighting> {
        let tol = self.config.arena.recover_tolerance;
        let mut out = vec![];
        for id in self.map.ids() {
            if seen.iter().any(|s| s.id == id) {
                continue;
            }
            let world = self.map.corners(id).expect("listed id");
            let Some(proj) = world
                .iter()
                .map(|p| self.camera.project(&(pose.t_camera_world * p)))
                .collect::<Option<Vec<Point2<f64>>>>()
            else {
                continue;
            };
            let side = area(&[proj[0], proj[1], proj[2], proj[3]]).sqrt();
            if side < self.config.detect.quad.min_side_px
                || !proj.iter().all(|q| self.camera.contains(q))
            {
                continue;
            }
            let limit = tol * side;
            for r in rejected {
                // Rejected corners have no known rotation: try the four.
                let best = (0..4)
                    .map(|shift| {
                        (0..4)
                            .map(|k| (r.corners[(k + shift) % 4] - proj[k]).norm())
                            .fold(0.0, f64::max)
                    })
                    .enumerate()
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                if let Some((shift, worst)) = best
                    && worst < limit
                {
                    out.push(MarkerSighting {
                        id,
                        corners: std::array::from_fn(|k| r.corners[(k + shift) % 4]),
                    });
                    break;
                }
            }
        }
        out
    }

    /// Observes one frame.
    pub fn observe(&self, frame: u64, time: f64, image: &GrayImage) -> FrameObservation {
        let report = self.detector.detect_report(image);
        let (mut arena, robot) = self.sort_detections(&report.detections);
        let mut pose = estimate_arena_pose(&self.camera, &self.map, &arena, &self.config.arena);
        let mut recovered = 0;
        if self.config.arena.recover_missing
            && let Some(p) = &pose
        {
            let extra = self.recover(p, &arena, &report.rejected);
            if !extra.is_empty() {
                recovered = extra.len();
                arena.extend(extra);
                pose = estimate_arena_pose(&self.camera, &self.map, &arena, &self.config.arena)
                    .or(pose);
            }
        }
        FrameObservation {
            frame,
            time,
            arena,
            recovered,
            windowed: false,
            pose,
            robot,
        }
    }

    /// Observes one frame given what earlier frames showed: only windows around the robot's
    /// predicted position and a few arena markers are searched, and the whole frame only when
    /// one of them is not found there.
    pub fn observe_hinted(
        &self,
        frame: u64,
        time: f64,
        image: &GrayImage,
        hint: Option<&Hint>,
    ) -> FrameObservation {
        let Some(h) = hint else {
            return self.observe(frame, time, image);
        };
        let (w, hgt) = (image.width(), image.height());
        let robot_only = |dict, id| self.is_robot(dict, id);
        let robot_wanted = |min_side_px| Wanted {
            accept: &robot_only,
            enough: 1,
            min_side_px,
        };
        let r = &self.map.robot;
        let detect_in = |win: Window, min_side_px: f64| -> Vec<Detection> {
            let mut d = self
                .detector
                .detect_wanted(&crop(image, win), &robot_wanted(min_side_px));
            for det in &mut d {
                for c in &mut det.corners {
                    c.x += win.0 as f64;
                    c.y += win.1 as f64;
                }
            }
            d
        };
        let robot = h.robot.and_then(|(p, v, t0)| {
            let dt = (time - t0).max(0.0);
            let center = p + v * dt;
            // The marker's smallest side there (3/4 of it, for tilt and perspective across
            // the window): how coarsely its search may be segmented.
            let marker = project_square(
                &self.camera,
                &h.t_camera_world,
                center,
                r.side / 2.0,
                r.height,
            );
            let robot_px = marker.map_or(0.0, |q| 0.75 * min_side(&q));
            // Room for the marker, for a change of speed over the gap, and for turning.
            let half = r.side + 0.5 * v.norm() * dt + 0.05;
            let q = project_square(&self.camera, &h.t_camera_world, center, half, r.height)?;
            let win = window(&q, 4.0, w, hgt)?;
            self.sort_detections(&detect_in(win, robot_px)).1
        });
        let mut arena = vec![];
        let ids = h.markers_to_read(frame);
        for &id in &ids {
            let Some(world) = self.map.corners(id) else {
                continue;
            };
            let Some(q) = world
                .iter()
                .map(|p| self.camera.project(&(h.t_camera_world * p)))
                .collect::<Option<Vec<Point2<f64>>>>()
            else {
                continue;
            };
            let q = [q[0], q[1], q[2], q[3]];
            // The pose says where the marker is: re-read it there, without a search. Once
            // the pool is full the corners only check the pose, so snapped sides will do.
            if let Some(d) = self.detector.reread(image, 0, id, &q, h.pooling) {
                arena.push(MarkerSighting {
                    id: d.id,
                    corners: d.corners,
                });
            }
        }
        if arena.len() < ids.len().div_ceil(2).max(3) {
            return self.observe(frame, time, image);
        }
        // The pose holds but the robot was not where expected (lost, occluded, or faster
        // than predicted): look for it alone in the whole frame, without refining the
        // arena's markers.
        let robot = robot.or_else(|| {
            // Anywhere in the frame, so no size is known (half of the last one would do,
            // but the robot may have been lost because it changed).
            let found = self.detector.detect_wanted(image, &robot_wanted(0.0));
            self.sort_detections(&found).1
        });
        let pose = estimate_arena_pose(&self.camera, &self.map, &arena, &self.config.arena);
        FrameObservation {
            frame,
            time,
            arena,
            recovered: 0,
            windowed: true,
            pose,
            robot,
        }
    }

    /// The record of a frame under its own camera pose.
    pub fn record(&self, obs: &FrameObservation) -> FrameRecord {
        make_record(
            &self.camera,
            &self.map,
            &self.config.confidence,
            &RecordInput {
                frame: obs.frame,
                time: obs.time,
                arena_detected: obs.arena.len(),
                arena_used: obs.pose.as_ref().map_or(0, |p| p.inliers.len()),
                pose: obs
                    .pose
                    .as_ref()
                    .map(|p| (&p.t_camera_world, p.rms, p.covariance.as_ref())),
                robot_corners: obs.robot.as_ref(),
                period: None,
            },
        )
    }
}
