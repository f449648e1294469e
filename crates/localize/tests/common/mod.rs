//! Rendered test videos with exact robot truth, and an in-memory frame source.
#![allow(dead_code)]

use tagtrail_geometry::nalgebra::{Point2, Vector3};
use tagtrail_geometry::{CameraModel, Pose};
use tagtrail_render::{Assets, Sequence, SequenceSpec};
use tagtrail_video::{Frame, FrameSource, VideoError};

/// Frames held in memory.
pub struct VecSource {
    frames: std::vec::IntoIter<Result<Frame, VideoError>>,
    count: u64,
}

impl VecSource {
    pub fn new(frames: Vec<Frame>) -> Self {
        let count = frames.len() as u64;
        VecSource {
            frames: frames.into_iter().map(Ok).collect::<Vec<_>>().into_iter(),
            count,
        }
    }
}

impl Iterator for VecSource {
    type Item = Result<Frame, VideoError>;
    fn next(&mut self) -> Option<Self::Item> {
        self.frames.next()
    }
}

impl FrameSource for VecSource {
    fn frame_count(&self) -> Option<u64> {
        Some(self.count)
    }
    fn dimensions(&self) -> Option<(usize, usize)> {
        None
    }
}

/// A phone-like tripod sequence over the built-in arena: 1080p, ~65° FOV, distortion, noise
/// and slight blur; `frames` frames at `fps`, the robot starting `start` metres along the route.
pub fn tripod_spec(frames: usize, fps: f64, start: f64, noise: f64) -> String {
    tripod_spec_from([0.95, -0.75, 1.55], frames, fps, start, noise)
}

/// As [`tripod_spec`] with the camera at `eye`.
pub fn tripod_spec_from(eye: [f64; 3], frames: usize, fps: f64, start: f64, noise: f64) -> String {
    let [ex, ey, ez] = eye;
    format!(
        r#"
fps = {fps}
frames = {frames}
[scene]
seed = 11
t_world_camera = {{ eye = [{ex}, {ey}, {ez}], target = [0.9, 0.8, 0.0] }}
[scene.camera]
width = 1920
height = 1080
fx = 1500.0
fy = 1500.0
cx = 961.3
cy = 538.2
distortion = {{ model = "brown_conrady", k1 = 0.09, k2 = -0.21, p1 = 0.0004, p2 = -0.0003, k3 = 0.09 }}
[scene.degradations]
noise_sigma = {noise}
motion_length = 0.8

[[scene.plane]]
name = "floor"
t_world_plane = {{ rvec = [0, 0, 0], tvec = [0, 0, 0] }}
texture = {{ kind = "layout", layout = "builtin" }}

[motion]
kind = "tripod"
branches = [0, 1, 2, 4]
speed = 0.25
start = {start}
"#
    )
}

/// Rendered frames, the camera and the robot truth (`T_world_robot`) of each frame.
pub fn render(spec_toml: &str) -> (Vec<Frame>, CameraModel, Vec<Pose>) {
    let spec = SequenceSpec::from_toml_str(spec_toml).expect("spec parses");
    let mut seq = Sequence::new(spec, &Assets::default()).expect("sequence");
    seq.set_parallel(true);
    let mut frames = vec![];
    let mut truth = vec![];
    let mut camera = None;
    for f in seq {
        let f = f.expect("frame renders");
        camera = Some(f.truth.camera);
        truth.push(f.truth.robot.as_ref().expect("robot truth").t_world_robot);
        frames.push(Frame {
            index: f.index,
            pts_seconds: f.timestamp,
            image: f.image,
        });
    }
    (frames, camera.expect("frames"), truth)
}

/// Position (m) and heading (rad) of a robot pose.
pub fn xy_heading(p: &Pose) -> (Point2<f64>, f64) {
    let t = p.translation.vector;
    let x = p.rotation * Vector3::x();
    (Point2::new(t.x, t.y), x.y.atan2(x.x))
}
