//! `tagtrail localize`: a video (or an image folder) of the arena to the robot's trace.
//! Writes the e-Yantra trace CSV (`frame, heading_deg, x_cm, y_cm, time_s`, no header, `ok`
//! frames only), and on request a rich CSV (every frame, status, uncertainty), a JSON document
//! and an annotated video. See `docs/localize.md`.
//!
//! Exit codes: 0 done; 1 the video broke part way (the frames before were localized and
//! written, the message says where); 2 error (bad input, arena never seen, ...).

use std::collections::VecDeque;
use std::path::PathBuf;

use anyhow::{Context, Result};
use tagtrail_detect::DetectConfig;
use tagtrail_geometry::CameraModel;
use tagtrail_geometry::nalgebra::Point3;
use tagtrail_image::GrayImage;
use tagtrail_io::trace::{TraceRow, write_trace};
use tagtrail_localize::draw::draw_frame;
use tagtrail_localize::report::rich_csv;
use tagtrail_localize::{
    ArenaMap, FixedCameraConfig, FrameObservation, FrameRecord, LocalizeConfig, Observer,
    SmoothConfig, Trace, localize,
};
use tagtrail_markers::Layout;
use tagtrail_video::{FrameSource, Mp4Writer, SourceOptions, VideoDecoder};

/// Arguments of `tagtrail localize`.
#[derive(clap::Args)]
pub struct Args {
    /// Camera file (OpenCV YAML or XML) for this video's resolution.
    #[arg(long, value_name = "CAMERA.yml|xml")]
    pub camera: PathBuf,
    #[command(flatten)]
    pub common: Common,
}

/// Options shared with `tagtrail track`.
#[derive(clap::Args)]
pub struct Common {
    /// Arena layout: `builtin`, `eyantra2012` or a layout file (TOML).
    #[arg(long, value_name = "ARENA")]
    pub arena: String,
    /// The camera stands still (tripod): one pose per still period from many frames, re-checked
    /// every frame for motion.
    #[arg(long)]
    pub fixed_camera: bool,
    /// Video file (H.264 MP4/MOV).
    #[arg(
        long,
        value_name = "FILE",
        required_unless_present_any = ["images", "webcam"],
        conflicts_with_all = ["images", "webcam"]
    )]
    pub video: Option<PathBuf>,
    /// Folder of images (PNG/JPEG), in natural order.
    #[arg(long, value_name = "DIR", conflicts_with = "webcam")]
    pub images: Option<PathBuf>,
    /// Webcam number N (/dev/videoN; needs the `webcam` feature). The trace is written when
    /// the stream ends.
    #[arg(long, value_name = "N")]
    pub webcam: Option<u32>,
    /// Video decoder: auto (OpenH264 for H.264 MP4, FFmpeg for the rest when built in),
    /// openh264, ffmpeg (needs the `ffmpeg` feature).
    #[arg(long, default_value = "auto", value_parser = ["auto", "openh264", "ffmpeg"])]
    pub decoder: String,
    /// FFmpeg decoder threads (0 = FFmpeg chooses, one per core).
    #[arg(long, default_value_t = 1)]
    pub ffmpeg_threads: usize,
    /// Frame rate of an image folder (timestamps = index / fps).
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// The e-Yantra trace to write (CSV).
    #[arg(short, long, value_name = "TRACE.csv")]
    pub output: PathBuf,
    /// Also write every frame's record as JSON (`-` for stdout).
    #[arg(long, value_name = "TRACE.json")]
    pub json: Option<PathBuf>,
    /// Also write every frame's record as CSV with a header (status, uncertainty, raw and
    /// smoothed values).
    #[arg(long, value_name = "FRAMES.csv")]
    pub csv: Option<PathBuf>,
    /// Annotated output: an `.mp4` file (gray H.264) or a folder of PNG frames.
    #[arg(long, value_name = "OUT")]
    pub draw: Option<PathBuf>,
    /// Smooth the track (constant-velocity Kalman + RTS); the e-Yantra trace gets the
    /// smoothed values, the JSON/CSV keep both.
    #[arg(long)]
    pub smooth: bool,
    /// Detector preset: standard, fast, accurate.
    #[arg(long, default_value = "standard")]
    pub preset: String,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl Common {
    /// The input path (a webcam is its device file).
    pub fn input(&self) -> PathBuf {
        match (&self.video, &self.images, self.webcam) {
            (Some(p), _, _) | (None, Some(p), _) => p.clone(),
            (None, None, Some(n)) => PathBuf::from(format!("/dev/video{n}")),
            _ => unreachable!("clap requires one input"),
        }
    }

    /// Opens the input.
    pub fn open(&self) -> Result<Box<dyn FrameSource>> {
        let path = self.input();
        if self.images.is_some() && !path.is_dir() {
            anyhow::bail!("--images {}: not a folder", path.display());
        }
        let options = SourceOptions {
            image_fps: self.fps,
            decoder: match self.decoder.as_str() {
                "openh264" => VideoDecoder::OpenH264,
                "ffmpeg" => VideoDecoder::Ffmpeg,
                _ => VideoDecoder::Auto,
            },
            ffmpeg_threads: self.ffmpeg_threads,
        };
        tagtrail_video::open_source_with(&path, &options)
            .with_context(|| format!("opening {}", path.display()))
    }

    /// The layout.
    pub fn layout(&self) -> Result<Layout> {
        tagtrail_io::layout::load_layout(&self.arena)
            .with_context(|| format!("loading arena `{}`", self.arena))
    }

    /// The localizer settings.
    pub fn config(&self) -> Result<LocalizeConfig> {
        Ok(LocalizeConfig {
            detect: DetectConfig::preset(&self.preset)?,
            fixed_camera: self.fixed_camera.then(FixedCameraConfig::default),
            smooth: self.smooth.then(SmoothConfig::default),
            ..Default::default()
        })
    }
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    let layout = args.common.layout()?;
    let mut source = args.common.open()?;
    let dims = source.dimensions().map(|(w, h)| (w as u32, h as u32));
    let camera = tagtrail_io::camera::read_camera(&args.camera, dims)
        .with_context(|| format!("reading camera {}", args.camera.display()))?
        .camera;
    localize_and_write(&args.common, &mut *source, &layout, &camera)
}

/// Localizes and writes every requested output; shared with `tagtrail track`.
pub fn localize_and_write(
    common: &Common,
    source: &mut dyn FrameSource,
    layout: &Layout,
    camera: &CameraModel,
) -> Result<i32> {
    let config = common.config()?;
    let map = ArenaMap::new(layout)?;
    let mut observer = CliObserver::new(common, camera, map, source.frame_count())?;
    let input = common.input().display().to_string();
    let trace = localize(source, layout, camera, &config, &mut observer)
        .with_context(|| format!("localizing {input}"))?;
    observer.finish()?;
    write_outputs(common, &trace)?;
    let [ok, robot, arena, low] = trace.status_counts();
    eprintln!(
        "tagtrail: {} frames: {ok} ok, {robot} robot not seen, {arena} arena not seen, {low} low confidence{}",
        trace.records.len(),
        if trace.periods.is_empty() {
            String::new()
        } else {
            format!("; {} still camera period(s)", trace.periods.len())
        }
    );
    eprintln!("tagtrail: wrote {}", common.output.display());
    if let Some(d) = &trace.decode_failure {
        eprintln!(
            "tagtrail: warning: {input} broke after {} decoded frames (the trace covers them): {}",
            d.frames_decoded, d.message
        );
        return Ok(1);
    }
    Ok(0)
}

fn write_outputs(common: &Common, trace: &Trace) -> Result<()> {
    let rows: Vec<TraceRow> = trace
        .ok_estimates()
        .map(|(r, e)| TraceRow {
            line: 0,
            frame: r.frame as i64,
            heading: e.heading,
            x: e.x,
            y: e.y,
            t: r.time,
        })
        .collect();
    write_trace(&common.output, &rows)?;
    if let Some(path) = &common.csv {
        std::fs::write(path, rich_csv(trace))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &common.json {
        let text = serde_json::to_string_pretty(trace)?;
        if path.as_os_str() == "-" {
            println!("{text}");
        } else {
            std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        }
    }
    Ok(())
}

/// Progress bar, and the annotated output.
struct CliObserver {
    bar: Option<indicatif::ProgressBar>,
    camera: CameraModel,
    map: ArenaMap,
    draw: Option<Drawing>,
    trail: VecDeque<Point3<f64>>,
}

enum Drawing {
    /// The writer is opened at the second frame, when the frame rate is known.
    Video(PathBuf, Option<Box<Mp4Writer>>, Option<(GrayImage, f64)>),
    Folder(PathBuf),
}

/// Robot positions drawn behind it.
const TRAIL: usize = 600;

impl CliObserver {
    fn new(
        common: &Common,
        camera: &CameraModel,
        map: ArenaMap,
        total: Option<u64>,
    ) -> Result<Self> {
        let bar = (!common.quiet).then(|| {
            let bar = indicatif::ProgressBar::new(total.unwrap_or(0));
            let style = indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} frames {per_sec} ETA {eta}",
            )
            .expect("valid template");
            bar.set_style(style);
            bar
        });
        let draw = match &common.draw {
            None => None,
            Some(p) if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("mp4")) => {
                Some(Drawing::Video(p.clone(), None, None))
            }
            Some(p) => {
                std::fs::create_dir_all(p).with_context(|| format!("creating {}", p.display()))?;
                Some(Drawing::Folder(p.clone()))
            }
        };
        Ok(CliObserver {
            bar,
            camera: *camera,
            map,
            draw,
            trail: VecDeque::new(),
        })
    }

    fn finish(self) -> Result<()> {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
        if let Some(Drawing::Video(path, writer, first)) = self.draw {
            let writer = match (writer, first) {
                (Some(w), _) => Some(w),
                (None, Some((img, _))) => {
                    let mut w = Mp4Writer::create(&path, img.width(), img.height(), 30.0)?;
                    w.write(&img)?;
                    Some(Box::new(w))
                }
                (None, None) => None,
            };
            if let Some(w) = writer {
                w.finish()
                    .with_context(|| format!("writing {}", path.display()))?;
                eprintln!("tagtrail: wrote {}", path.display());
            }
        }
        Ok(())
    }
}

impl Observer for CliObserver {
    fn progress(&mut self, done: u64, total: Option<u64>) {
        if let Some(b) = &self.bar {
            if let Some(t) = total {
                b.set_length(t.max(done));
            }
            b.set_position(done);
        }
    }

    fn wants_images(&self) -> bool {
        self.draw.is_some()
    }

    fn frame(
        &mut self,
        image: &GrayImage,
        obs: &FrameObservation,
        record: &FrameRecord,
    ) -> Result<(), String> {
        if let Some(e) = record.raw {
            self.trail
                .push_back(Point3::new(e.x, e.y, self.map.robot.height));
            if self.trail.len() > TRAIL {
                self.trail.pop_front();
            }
        }
        let trail: Vec<Point3<f64>> = self.trail.iter().copied().collect();
        let img = draw_frame(image, &self.camera, &self.map, obs, record, &trail);
        match &mut self.draw {
            None => Ok(()),
            Some(Drawing::Folder(dir)) => {
                let path = dir.join(format!("frame_{:06}.png", record.frame));
                tagtrail_io::image::save_rgb_png(&path, &img).map_err(|e| e.to_string())
            }
            Some(Drawing::Video(path, writer, first)) => {
                let gray = img.to_gray();
                if let Some(w) = writer {
                    return w.write(&gray).map_err(|e| e.to_string());
                }
                let Some((first_img, t0)) = first.take() else {
                    *first = Some((gray, record.time));
                    return Ok(());
                };
                let dt = record.time - t0;
                let fps = if dt > 0.0 { 1.0 / dt } else { 30.0 };
                let mut w = Mp4Writer::create(path, gray.width(), gray.height(), fps)
                    .map_err(|e| e.to_string())?;
                w.write(&first_img).map_err(|e| e.to_string())?;
                w.write(&gray).map_err(|e| e.to_string())?;
                *writer = Some(Box::new(w));
                Ok(())
            }
        }
    }
}
