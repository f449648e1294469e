//! A fixed camera: the frames of a still period share one camera pose, refined on the arena
//! corners of many frames at once (the corner noise averages out), and every frame is checked
//! against it so that a bumped tripod starts a new period instead of bending the trace.

use serde::{Deserialize, Serialize};
use tagtrail_geometry::nalgebra::{Matrix6, Point2, Point3};
use tagtrail_geometry::{CameraModel, Pose};
use tagtrail_pose::{reprojection_errors, rms};

use crate::ArenaMap;
use crate::camera_pose::{correspondences, refine_pooled};
use crate::config::FixedCameraConfig;
use crate::frame::FrameObservation;

/// One still period of the camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StillPeriod {
    /// First frame of the period.
    pub first_frame: u64,
    /// Last frame of the period.
    pub last_frame: u64,
    /// Frames whose corners were pooled for the pose.
    pub pooled_frames: usize,
    /// `T_world_camera` as a translation (metres) and rotation vector (radians).
    pub camera_position: [f64; 3],
    /// Rotation vector of `T_world_camera`, radians.
    pub camera_rotation: [f64; 3],
    /// Corner RMS of the pooled fit, pixels.
    pub rms_px: f64,
    #[serde(skip)]
    pub(crate) t_camera_world: Pose,
    #[serde(skip)]
    pub(crate) covariance: Option<Matrix6<f64>>,
}

struct Period {
    first: u64,
    last: u64,
    frames: usize,
    object: Vec<Point3<f64>>,
    image: Vec<Point2<f64>>,
    pose: Pose,
    rms: f64,
    covariance: Option<Matrix6<f64>>,
    /// Arena markers that agreed with the pose in pooled frames, sorted.
    ids: Vec<usize>,
}

/// How a frame relates to the current still period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assignment {
    /// Period index.
    pub period: usize,
    /// This frame's arena corner RMS under the period's (current) pose, pixels.
    pub rms_px: f64,
    /// This frame's arena markers that agree with it.
    pub used: usize,
}

/// Follows the still periods of a fixed camera, frame by frame in order.
pub struct StillCamera {
    config: FixedCameraConfig,
    periods: Vec<Period>,
    /// Frames disagreeing with the current period, not yet confirmed as motion.
    pending: Vec<FrameObservation>,
}

impl StillCamera {
    /// No period yet.
    pub fn new(config: FixedCameraConfig) -> Self {
        StillCamera {
            config,
            periods: vec![],
            pending: vec![],
        }
    }

    fn start(&mut self, obs: &FrameObservation, map: &ArenaMap) -> Option<usize> {
        let pose = obs.pose.as_ref()?;
        let used: Vec<_> = obs
            .arena
            .iter()
            .filter(|s| pose.inliers.contains(&s.id))
            .copied()
            .collect();
        let (object, image) = correspondences(map, &used);
        self.periods.push(Period {
            first: obs.frame,
            last: obs.frame,
            frames: 1,
            object,
            image,
            pose: pose.t_camera_world,
            rms: pose.rms,
            covariance: pose.covariance,
            ids: pose
                .inliers
                .iter()
                .copied()
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect(),
        });
        Some(self.periods.len() - 1)
    }

    /// This frame's corners that reproject within the bound under `pose`, and their RMS.
    fn agreement(
        camera: &CameraModel,
        map: &ArenaMap,
        obs: &FrameObservation,
        pose: &Pose,
        bound: f64,
    ) -> (Vec<Point3<f64>>, Vec<Point2<f64>>, f64, usize) {
        let mut object = vec![];
        let mut image = vec![];
        let mut all = vec![];
        let mut used = 0;
        for s in &obs.arena {
            let Some(w) = map.corners(s.id) else { continue };
            let e = reprojection_errors(camera, pose, w, &s.corners);
            let r = rms(&e);
            all.extend(e);
            if r < bound {
                object.extend_from_slice(w);
                image.extend_from_slice(&s.corners);
                used += 1;
            }
        }
        let r = if object.is_empty() {
            rms(&all)
        } else {
            rms(&reprojection_errors(camera, pose, &object, &image))
        };
        (object, image, r, used)
    }

    /// Takes the next frame; returns the frames whose period is now decided (this one, or
    /// the pending ones once motion is confirmed or refuted).
    pub fn push(
        &mut self,
        camera: &CameraModel,
        map: &ArenaMap,
        obs: FrameObservation,
    ) -> Vec<(FrameObservation, Option<Assignment>)> {
        let Some(own) = obs.pose.as_ref() else {
            // No arena in this frame: it belongs to the current period, if any.
            let a = self.periods.len().checked_sub(1).map(|p| Assignment {
                period: p,
                rms_px: f64::NAN,
                used: 0,
            });
            return vec![(obs, a)];
        };
        let own_rms = own.rms;
        let Some(current) = self.periods.len().checked_sub(1) else {
            let p = self.start(&obs, map);
            let a = p.map(|period| Assignment {
                period,
                rms_px: own_rms,
                used: own.inliers.len(),
            });
            return vec![(obs, a)];
        };
        let bound = self.config.motion_px.max(3.0 * own_rms);
        let pose = self.periods[current].pose;
        let (object, image, r, used) = Self::agreement(camera, map, &obs, &pose, bound);
        if r <= bound && used > 0 {
            // Agrees: a glitch (if any pending) is over; pool the corners.
            let mut out: Vec<(FrameObservation, Option<Assignment>)> =
                std::mem::take(&mut self.pending)
                    .into_iter()
                    .map(|o| {
                        let (_, _, r, u) = Self::agreement(camera, map, &o, &pose, bound);
                        (
                            o,
                            Some(Assignment {
                                period: current,
                                rms_px: r,
                                used: u,
                            }),
                        )
                    })
                    .collect();
            let p = &mut self.periods[current];
            p.last = obs.frame;
            if p.frames < self.config.pool_frames {
                p.frames += 1;
                for sight in &obs.arena {
                    if let Some(w) = map.corners(sight.id)
                        && rms(&reprojection_errors(camera, &pose, w, &sight.corners)) < bound
                        && let Err(at) = p.ids.binary_search(&sight.id)
                    {
                        p.ids.insert(at, sight.id);
                    }
                }
                p.object.extend(object);
                p.image.extend(image);
                // Re-solve as the pool doubles: cheap, and the motion check gets sharper.
                if (p.frames.is_power_of_two() || p.frames == self.config.pool_frames)
                    && let Some((pose, rms, cov)) =
                        refine_pooled(camera, &p.object, &p.image, &p.pose)
                {
                    p.pose = pose;
                    p.rms = rms;
                    p.covariance = cov;
                }
            }
            out.push((
                obs,
                Some(Assignment {
                    period: current,
                    rms_px: r,
                    used,
                }),
            ));
            return out;
        }
        self.pending.push(obs);
        if self.pending.len() < self.config.motion_frames {
            return vec![];
        }
        // Motion confirmed: the first pending frame opens a new period, the others are
        // checked against it.
        let mut pending = std::mem::take(&mut self.pending).into_iter();
        let first = pending.next().expect("at least one pending frame");
        let own = first.pose.as_ref().expect("pending frames have a pose");
        let (rms_px, used) = (own.rms, own.inliers.len());
        let a = self.start(&first, map).map(|period| Assignment {
            period,
            rms_px,
            used,
        });
        let mut out = vec![(first, a)];
        for o in pending {
            out.extend(self.push(camera, map, o));
        }
        out
    }

    /// The current period's pose and its agreeing markers, once its pool is full and no motion
    /// is pending: what frames may be searched around (see `roi.rs`).
    pub fn settled(&self) -> Option<(Pose, Vec<usize>)> {
        let p = self.periods.last()?;
        (p.frames >= self.config.pool_frames && self.pending.is_empty())
            .then(|| (p.pose, p.ids.clone()))
    }

    /// The current period's pose and agreeing markers while its pool fills, once the pose
    /// rests on two frames or more and no motion is pending: frames may re-read the markers
    /// where it puts them instead of searching for them.
    pub fn pooling(&self) -> Option<(Pose, Vec<usize>)> {
        let p = self.periods.last()?;
        (p.frames >= 2 && p.frames < self.config.pool_frames && self.pending.is_empty())
            .then(|| (p.pose, p.ids.clone()))
    }

    /// The pose of period `period` as known so far, and its covariance.
    pub fn current_pose(&self, period: usize) -> Option<(Pose, Option<Matrix6<f64>>)> {
        self.periods.get(period).map(|p| (p.pose, p.covariance))
    }

    /// The periods, each with its pose refined on all its pooled corners.
    pub fn finish(
        mut self,
        camera: &CameraModel,
        map: &ArenaMap,
    ) -> (
        Vec<StillPeriod>,
        Vec<(FrameObservation, Option<Assignment>)>,
    ) {
        // Unconfirmed motion at the very end: keep those frames in the last period.
        let pending = std::mem::take(&mut self.pending);
        let mut tail = vec![];
        if let Some(current) = self.periods.len().checked_sub(1) {
            let pose = self.periods[current].pose;
            self.periods[current].last = pending
                .last()
                .map_or(self.periods[current].last, |o| o.frame);
            for o in pending {
                let bound = self.config.motion_px;
                let (_, _, r, u) = Self::agreement(camera, map, &o, &pose, bound);
                tail.push((
                    o,
                    Some(Assignment {
                        period: current,
                        rms_px: r,
                        used: u,
                    }),
                ));
            }
        }
        let periods = self
            .periods
            .into_iter()
            .map(|p| {
                let (pose, rms, cov) = refine_pooled(camera, &p.object, &p.image, &p.pose)
                    .unwrap_or((p.pose, p.rms, p.covariance));
                let t_world_camera = pose.inverse();
                let c = t_world_camera.translation.vector;
                let rv = t_world_camera.rotation.scaled_axis();
                StillPeriod {
                    first_frame: p.first,
                    last_frame: p.last,
                    pooled_frames: p.frames,
                    camera_position: [c.x, c.y, c.z],
                    camera_rotation: [rv.x, rv.y, rv.z],
                    rms_px: rms,
                    t_camera_world: pose,
                    covariance: cov,
                }
            })
            .collect();
        (periods, tail)
    }
}
