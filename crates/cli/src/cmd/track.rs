//! `tagtrail track`: the one-shot form of `localize`. Without `--camera`, the camera is first
//! calibrated from the arena markers of `--calibration-video` (default: the video itself), by
//! the same library path as `tagtrail calibrate arena`; the video must then see the arena
//! from several directions (a tripod that never moves cannot calibrate itself).
//!
//! Exit codes as `tagtrail localize`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use tagtrail_calib::{CalibConfig, SelectConfig};
use tagtrail_io::camera::{CameraExtras, write_camera};
use tagtrail_localize::calibrate_from_frames;

use super::localize::{Common, localize_and_write};

/// Arguments of `tagtrail track`.
#[derive(clap::Args)]
pub struct Args {
    /// Camera file (OpenCV YAML or XML); without it the camera is calibrated from the arena
    /// markers.
    #[arg(long, value_name = "CAMERA.yml|xml")]
    camera: Option<PathBuf>,
    /// Video to calibrate from (default: the input video), e.g. a short pan over the arena.
    #[arg(long, value_name = "FILE", conflicts_with = "camera")]
    calibration_video: Option<PathBuf>,
    /// Write the calibrated camera here (OpenCV YAML; XML when the name ends in .xml).
    #[arg(long, value_name = "CAMERA.yml|xml", conflicts_with = "camera")]
    save_camera: Option<PathBuf>,
    /// Most frames the calibration chooses.
    #[arg(long, default_value_t = 40)]
    calibration_frames: usize,
    #[command(flatten)]
    common: Common,
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    let layout = args.common.layout()?;
    let camera = match &args.camera {
        Some(path) => {
            let source = args.common.open()?;
            let dims = source.dimensions().map(|(w, h)| (w as u32, h as u32));
            tagtrail_io::camera::read_camera(path, dims)
                .with_context(|| format!("reading camera {}", path.display()))?
                .camera
        }
        None => {
            let (path, mut cal_source) = match &args.calibration_video {
                Some(p) => (
                    p.clone(),
                    tagtrail_video::open_source(p, args.common.fps)
                        .with_context(|| format!("opening {}", p.display()))?,
                ),
                None => (args.common.input(), args.common.open()?),
            };
            let select = SelectConfig {
                max_frames: args.calibration_frames,
                ..Default::default()
            };
            let detect = args.common.config()?.detect;
            let cal = calibrate_from_frames(&mut *cal_source, &layout, &detect, &select, &CalibConfig::default(), 300)
                .with_context(|| {
                    format!(
                        "calibrating the camera from the arena markers of {} (give --camera, or --calibration-video with a pan over the arena)",
                        path.display()
                    )
                })?;
            let c = &cal.calibration;
            eprintln!(
                "tagtrail: calibrated from {} of {} frames showing the arena ({} examined): RMS {:.3} px, fx {:.1} fy {:.1} cx {:.1} cy {:.1}",
                cal.frames_chosen,
                cal.frames_with_arena,
                cal.frames_examined,
                c.rms,
                c.camera.fx,
                c.camera.fy,
                c.camera.cx,
                c.camera.cy
            );
            for w in &c.warnings {
                eprintln!("tagtrail: calibration warning: {w}");
            }
            if let Some(out) = &args.save_camera {
                let extras = CameraExtras {
                    rms: Some(c.rms),
                    fields: vec![(
                        "calibration_target".into(),
                        format!("arena `{}`", args.common.arena),
                    )],
                };
                write_camera(out, &c.camera, &extras)?;
                eprintln!("tagtrail: wrote {}", out.display());
            }
            c.camera
        }
    };
    let mut source = args.common.open()?;
    localize_and_write(&args.common, &mut *source, &layout, &camera)
}
