//! The streaming run: the calling thread decodes, a worker thread detects and localizes
//! batches of frames on the rayon pool, and results come back in decode order to the calling
//! thread, which keeps the fixed-camera periods and the records. At most about four batches
//! of frames are alive at once, whatever the length of the video.

use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tagtrail_geometry::CameraModel;
use tagtrail_image::GrayImage;
use tagtrail_markers::Layout;
use tagtrail_video::{Frame, FrameSource};

use crate::LocalizeError;
use crate::config::LocalizeConfig;
use crate::fixed::{Assignment, StillCamera, StillPeriod};
use crate::frame::{FrameObservation, Localizer};
use crate::record::{FrameRecord, RecordInput, Status, make_record};
use crate::roi::{CHECK_MARKERS, Hint, spread};
use crate::smooth::smooth_records;
use tagtrail_geometry::nalgebra::{Point2, Vector2};

/// Where the source broke, when it did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecodeFailure {
    /// Frames decoded before the failure.
    pub frames_decoded: u64,
    /// The source's message (it names the file and the sample).
    pub message: String,
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Layout name.
    pub layout: String,
    /// One record per decoded frame, in decode order.
    pub records: Vec<FrameRecord>,
    /// Still periods (fixed-camera mode only).
    pub periods: Vec<StillPeriod>,
    /// Set when the source ended with an error (truncated or corrupt video).
    pub decode_failure: Option<DecodeFailure>,
    /// Frames searched only in windows (a settled fixed camera; see `roi.rs`).
    pub windowed_frames: u64,
}

impl Trace {
    /// Frames with each status: `[ok, robot_not_seen, arena_not_seen, low_confidence]`.
    pub fn status_counts(&self) -> [usize; 4] {
        let mut c = [0; 4];
        for r in &self.records {
            c[match r.status {
                Status::Ok => 0,
                Status::RobotNotSeen => 1,
                Status::ArenaNotSeen => 2,
                Status::LowConfidence => 3,
            }] += 1;
        }
        c
    }

    /// The best estimate of each `ok` frame (smoothed when there is one), the e-Yantra trace.
    pub fn ok_estimates(&self) -> impl Iterator<Item = (&FrameRecord, crate::RobotEstimate)> {
        self.records
            .iter()
            .filter(|r| r.status == Status::Ok)
            .filter_map(|r| r.smoothed.or(r.raw).map(|e| (r, e)))
    }
}

/// Sees the run as it goes: progress, and each frame with its record (e.g. to draw it).
pub trait Observer {
    /// `done` frames processed of `total` (when the source knows).
    fn progress(&mut self, _done: u64, _total: Option<u64>) {}
    /// Whether [`Observer::frame`] needs the images (otherwise they are dropped early).
    fn wants_images(&self) -> bool {
        false
    }
    /// One frame in order, with its observation and its record (in fixed-camera mode, under the
    /// period's pose known so far; the final trace refits with the period's final pose).
    fn frame(
        &mut self,
        _image: &GrayImage,
        _obs: &FrameObservation,
        _record: &FrameRecord,
    ) -> Result<(), String> {
        Ok(())
    }
}

/// An observer that does nothing.
pub struct Quiet;
impl Observer for Quiet {}

type Batch = (Vec<Frame>, Option<Hint>);

/// Frames per batch: fixed, so that the hints (and so the results) do not depend on the
/// number of threads.
const DEFAULT_BATCH: usize = 8;
type Done = Vec<(FrameObservation, Option<GrayImage>)>;
/// At most this many records are reserved up front (about 3 h at 25 fps).
const MAX_RESERVED_RECORDS: u64 = 1 << 18;

/// Video (or any frame source) to robot trace. See the crate docs.
pub fn localize<S: FrameSource + ?Sized>(
    source: &mut S,
    layout: &Layout,
    camera: &CameraModel,
    config: &LocalizeConfig,
    observer: &mut dyn Observer,
) -> Result<Trace, LocalizeError> {
    let loc = Localizer::new(layout, camera, config)?;
    let batch = if config.batch > 0 {
        config.batch
    } else {
        DEFAULT_BATCH
    };
    let total = source.frame_count();
    let keep_images = observer.wants_images();
    // The records are the trace: reserved once when the source knows its length (no doubling
    // slack; pages beyond what is written are never touched, so a wrong count costs nothing).
    let reserve = total.map_or(0, |n| n.min(MAX_RESERVED_RECORDS) as usize);
    let mut sink = Sink {
        loc: &loc,
        observer,
        still: config.fixed_camera.clone().map(StillCamera::new),
        records: Vec::with_capacity(reserve),
        total,
        consumed: 0,
        hints: VecDeque::new(),
        last_robot: VecDeque::new(),
        windowed: 0,
    };
    let mut decode_failure = None;
    let mut decoded = 0u64;
    std::thread::scope(|scope| -> Result<(), LocalizeError> {
        let (to_worker, from_main): (SyncSender<Batch>, Receiver<Batch>) = sync_channel(1);
        let (to_main, from_worker): (SyncSender<Done>, Receiver<Done>) = sync_channel(2);
        let worker_loc = &loc;
        scope.spawn(move || {
            while let Ok((frames, hint)) = from_main.recv() {
                let done: Done = frames
                    .into_par_iter()
                    .map(|f| {
                        let obs = worker_loc.observe_hinted(
                            f.index,
                            f.pts_seconds,
                            &f.image,
                            hint.as_ref(),
                        );
                        (obs, keep_images.then_some(f.image))
                    })
                    .collect();
                if to_main.send(done).is_err() {
                    break;
                }
            }
        });
        let mut in_flight = 0usize;
        let mut pending: Vec<Frame> = Vec::with_capacity(batch);
        let mut sent = 0usize;
        let mut send = |pending: &mut Vec<Frame>,
                        in_flight: &mut usize,
                        sink: &mut Sink|
         -> Result<(), LocalizeError> {
            // Never more than two batches out: the worker can always hand its result back.
            while *in_flight >= 2 {
                let done = from_worker.recv().expect("the worker outlives the sender");
                *in_flight -= 1;
                sink.take(done)?;
            }
            // Batch n searches with the state after batch n - 2, which is consumed by now
            // (at most one batch is out): the same hint whatever the threads' timing.
            let hint = sent.checked_sub(2).and_then(|k| sink.hint_after(k));
            to_worker
                .send((std::mem::take(pending), hint))
                .expect("the worker is running");
            sent += 1;
            *in_flight += 1;
            while let Ok(done) = from_worker.try_recv() {
                *in_flight -= 1;
                sink.take(done)?;
            }
            Ok(())
        };
        for item in &mut *source {
            let frame = match item {
                Ok(f) => f,
                Err(e) => {
                    decode_failure = Some(DecodeFailure {
                        frames_decoded: decoded,
                        message: e.to_string(),
                    });
                    break;
                }
            };
            if (frame.image.width(), frame.image.height())
                != (camera.width as usize, camera.height as usize)
            {
                return Err(LocalizeError::Resolution {
                    frame: frame.index,
                    width: frame.image.width(),
                    height: frame.image.height(),
                    camera_width: camera.width,
                    camera_height: camera.height,
                });
            }
            decoded += 1;
            pending.push(frame);
            if pending.len() >= batch {
                send(&mut pending, &mut in_flight, &mut sink)?;
            }
        }
        if !pending.is_empty() {
            send(&mut pending, &mut in_flight, &mut sink)?;
        }
        drop(to_worker);
        while in_flight > 0 {
            let done = from_worker.recv().expect("the worker answers every batch");
            in_flight -= 1;
            sink.take(done)?;
        }
        Ok(())
    })?;
    let Sink {
        still,
        mut records,
        windowed,
        ..
    } = sink;
    if decoded == 0 {
        return Err(LocalizeError::NoFrames {
            detail: decode_failure.map_or(String::new(), |d| format!(": {}", d.message)),
        });
    }
    let mut periods = vec![];
    if let Some(still) = still {
        let (p, tail) = still.finish(&loc.camera, &loc.map);
        periods = p;
        for (obs, a) in tail {
            records.push(Sink::period_record_with(&loc, None, &obs, a));
        }
        // Frame indices are unique: an in-place sort, without the stable sort's copy of the
        // whole trace.
        records.sort_unstable_by_key(|r| r.frame);
        for r in records.iter_mut() {
            if let Some(p) = r.period.and_then(|i| periods.get(i)) {
                let corners = r
                    .robot_corners
                    .map(|c| c.map(|q| tagtrail_geometry::nalgebra::Point2::new(q[0], q[1])));
                *r = make_record(
                    &loc.camera,
                    &loc.map,
                    &loc.config.confidence,
                    &RecordInput {
                        frame: r.frame,
                        time: r.time,
                        arena_detected: r.arena_detected,
                        arena_used: r.arena_used,
                        pose: Some((
                            &p.t_camera_world,
                            r.arena_rms_px.filter(|v| v.is_finite()).unwrap_or(p.rms_px),
                            p.covariance.as_ref(),
                        )),
                        robot_corners: corners.as_ref(),
                        period: r.period,
                    },
                );
            }
        }
    }
    if !records.iter().any(|r| r.status != Status::ArenaNotSeen) {
        return Err(LocalizeError::ArenaNeverSeen {
            frames: decoded,
            layout: loc.map.name.clone(),
            dictionary: loc.map.dictionary.name().to_string(),
        });
    }
    if let Some(s) = &config.smooth {
        smooth_records(&mut records, s);
    }
    Ok(Trace {
        layout: loc.map.name.clone(),
        records,
        periods,
        decode_failure,
        windowed_frames: windowed,
    })
}

/// The in-order end of the pipeline.
struct Sink<'a> {
    loc: &'a Localizer,
    observer: &'a mut dyn Observer,
    still: Option<StillCamera>,
    records: Vec<FrameRecord>,
    total: Option<u64>,
    /// Batches consumed.
    consumed: usize,
    /// The hint after each of the last batches consumed: `(batch, hint)`.
    hints: VecDeque<(usize, Option<Hint>)>,
    /// The robot marker's last two centres: `(time, centre)`.
    last_robot: VecDeque<(f64, Point2<f64>)>,
    /// Frames observed in windows only.
    windowed: u64,
}

impl Sink<'_> {
    /// The hint made after batch `k` was consumed.
    fn hint_after(&self, k: usize) -> Option<Hint> {
        self.hints
            .iter()
            .find(|(b, _)| *b == k)
            .and_then(|(_, h)| h.clone())
    }

    /// What the next batches may assume: a settled fixed camera, and where the robot was.
    fn make_hint(&self) -> Option<Hint> {
        let still = self.still.as_ref()?;
        let (t_camera_world, ids, pooling) = match still.settled() {
            Some((pose, ids)) => (pose, spread(&ids, CHECK_MARKERS), false),
            None => {
                let (pose, ids) = still.pooling()?;
                (pose, ids, true)
            }
        };
        let robot = match (self.last_robot.front(), self.last_robot.back()) {
            (Some(&(t0, p0)), Some(&(t1, p1))) if t1 > t0 && t1 - t0 < 0.5 => {
                Some((p1, (p1 - p0) / (t1 - t0), t1))
            }
            (_, Some(&(t1, p1))) => Some((p1, Vector2::zeros(), t1)),
            _ => None,
        };
        Some(Hint {
            t_camera_world,
            markers: ids,
            pooling,
            robot,
        })
    }

    fn take(&mut self, done: Done) -> Result<(), LocalizeError> {
        self.take_frames(done)?;
        let hint = self.make_hint();
        self.hints.push_back((self.consumed, hint));
        if self.hints.len() > 3 {
            self.hints.pop_front();
        }
        self.consumed += 1;
        Ok(())
    }

    fn remember_robot(&mut self, record: &FrameRecord) {
        let Some(e) = record.raw else { return };
        let r = &self.loc.map.robot;
        let (s, c) = e.heading.sin_cos();
        // Back from the reference point to the marker centre.
        let centre = Point2::new(
            e.x - (c * r.offset[0] - s * r.offset[1]),
            e.y - (s * r.offset[0] + c * r.offset[1]),
        );
        self.last_robot.push_back((record.time, centre));
        if self.last_robot.len() > 2 {
            self.last_robot.pop_front();
        }
    }

    fn take_frames(&mut self, done: Done) -> Result<(), LocalizeError> {
        for (obs, image) in done {
            self.windowed += u64::from(obs.windowed);
            let record = match &mut self.still {
                None => {
                    let r = self.loc.record(&obs);
                    self.records.push(r.clone());
                    r
                }
                Some(still) => {
                    // The period's frames are refitted at the end; the observer sees the
                    // pose known so far (or the frame's own while motion is undecided).
                    let decided = still.push(&self.loc.camera, &self.loc.map, obs.clone());
                    let mut mine = None;
                    for (o, a) in decided {
                        let rec = Self::period_record_with(self.loc, self.still.as_ref(), &o, a);
                        if o.frame == obs.frame {
                            mine = Some(rec.clone());
                        }
                        self.records.push(rec);
                    }
                    mine.unwrap_or_else(|| self.loc.record(&obs))
                }
            };
            self.remember_robot(&record);
            if let Some(img) = &image {
                self.observer.frame(img, &obs, &record).map_err(|message| {
                    LocalizeError::Observer {
                        frame: obs.frame,
                        message,
                    }
                })?;
            }
            self.observer.progress(obs.frame + 1, self.total);
        }
        Ok(())
    }

    fn period_record_with(
        loc: &Localizer,
        still: Option<&StillCamera>,
        obs: &FrameObservation,
        a: Option<Assignment>,
    ) -> FrameRecord {
        let Some(a) = a else { return loc.record(obs) };
        let current = still.and_then(|s| s.current_pose(a.period));
        let Some((pose, cov)) =
            current.or_else(|| obs.pose.as_ref().map(|p| (p.t_camera_world, p.covariance)))
        else {
            return loc.record(obs);
        };
        make_record(
            &loc.camera,
            &loc.map,
            &loc.config.confidence,
            &RecordInput {
                frame: obs.frame,
                time: obs.time,
                arena_detected: obs.arena.len(),
                arena_used: a.used,
                pose: Some((&pose, a.rms_px, cov.as_ref())),
                robot_corners: obs.robot.as_ref(),
                period: Some(a.period),
            },
        )
    }
}
