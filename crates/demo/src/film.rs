//! Filming: a sequence rendered frame by frame straight into an H.264 MP4 (one frame in
//! memory at a time), keeping the robot's true pose of every frame.

use std::path::Path;

use serde::Serialize;
use tagtrail_render::{Assets, Sequence, SequenceSpec};
use tagtrail_video::{Mp4Writer, WrittenVideo};

use crate::DemoError;

/// The robot's true pose in one frame (its reference point, arena frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotPose {
    /// Frame index from 0.
    pub frame: u64,
    /// Time, seconds.
    pub t: f64,
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x.
    pub heading: f64,
}

/// Renders `spec` into `out` (H.264, phone-like bitrate). `progress(done, total)` is called
/// after every frame. Returns the video's summary and the robot's truth per frame (empty
/// for a sequence without a robot).
pub fn film(
    spec: SequenceSpec,
    what: &str,
    out: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(WrittenVideo, Vec<RobotPose>), DemoError> {
    let render = |source| DemoError::Render {
        what: what.to_string(),
        source,
    };
    let video = |source| DemoError::Video {
        path: out.display().to_string(),
        source,
    };
    let fps = spec.fps;
    let (w, h) = (
        spec.scene.camera.width as usize,
        spec.scene.camera.height as usize,
    );
    let mut seq = Sequence::new(spec, &Assets::new()).map_err(render)?;
    // Rows on all cores: the images are the same as on one.
    seq.set_parallel(true);
    // One camera for the whole video: its rays are solved once, not in every frame.
    seq.use_ray_grid();
    let total = seq.frames();
    let mut writer = Mp4Writer::create(out, w, h, fps).map_err(video)?;
    let mut robot = Vec::new();
    for (i, frame) in seq.enumerate() {
        let frame = frame.map_err(render)?;
        writer.write(&frame.image).map_err(video)?;
        if let Some(r) = frame.truth.robot {
            let t = r.t_world_robot;
            let x_axis = t.rotation * nalgebra::Vector3::x();
            robot.push(RobotPose {
                frame: frame.index,
                t: frame.timestamp,
                x: t.translation.x,
                y: t.translation.y,
                heading: x_axis.y.atan2(x_axis.x),
            });
        }
        progress(i + 1, total);
    }
    let written = writer.finish().map_err(video)?;
    Ok((written, robot))
}
