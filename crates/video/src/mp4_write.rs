//! Gray frames to an H.264 MP4 file: the file side of writing (sizes, timescale, the index,
//! the temporary sample file); `h264_encode` does the encoding.
//!
//! Samples are appended to a hidden temporary file next to the output as they are encoded (so
//! memory stays flat: 4 bytes of index per frame); `finish` writes the header with the index
//! first and then copies the samples after it.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use tagtrail_image::GrayImage;

use crate::VideoError;
use crate::avcc::AvcConfig;
use crate::folder::check_fps;
use crate::h264_encode::{EncodeSettings, H264Encoder};
use crate::mux::{self, TrackHeader};

/// Bitrate used at 1920x1080 and 30 fps when none is given: what phones record at (8–16
/// Mbit/s), so test videos carry phone-like compression artefacts.
pub const DEFAULT_BITRATE_1080P30: u32 = 12_000_000;

/// Encoder settings. `Default` is phone-like: 12 Mbit/s at 1080p30 (scaled with the pixel
/// rate), a keyframe every second, one thread.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Mp4WriterConfig {
    /// Target bitrate in bits per second. `None`: [`DEFAULT_BITRATE_1080P30`] scaled by
    /// `width * height * fps` relative to 1920x1080 at 30 fps, clamped to 0.5–100 Mbit/s.
    pub bitrate_bps: Option<u32>,
    /// Frames from one IDR keyframe to the next. `None`: one second of frames (rounded).
    /// More keyframes make damage recoverable sooner and cost bits.
    pub keyframe_interval: Option<u32>,
    /// Encoder threads; 0 is read as 1. One thread gives byte-identical files run to run.
    pub threads: u16,
}

/// What [`Mp4Writer::finish`] wrote.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrittenVideo {
    /// Frames (samples) in the file.
    pub frames: u64,
    /// File size in bytes.
    pub bytes: u64,
    /// Average video bitrate in bits per second.
    pub bitrate_bps: f64,
}

/// Largest frame OpenH264 encodes (its level 5.2 limit), long side x short side.
const MAX_SIZE: (usize, usize) = (3840, 2160);

/// An H.264 MP4 being written. Frames must all have the size given to [`Mp4Writer::create`].
///
/// Width and height must be even: H.264 stores chroma at half resolution (4:2:0) and can only
/// crop whole chroma samples, so an odd size cannot be represented exactly. Crop or pad the
/// images before writing; the writer rejects odd sizes with [`VideoError::InvalidSize`] rather
/// than silently changing the picture.
///
/// Dropping the writer without calling [`Mp4Writer::finish`] removes the temporary sample file
/// and leaves an empty output file.
pub struct Mp4Writer {
    path: PathBuf,
    temp_path: PathBuf,
    out: File,
    temp: Option<BufWriter<File>>,
    encoder: H264Encoder,
    width: usize,
    height: usize,
    timescale: u32,
    frame_duration: u32,
    sizes: Vec<u32>,
    sync: Vec<u32>,
    durations: Vec<(u32, u32)>,
    frames_in: u64,
    sample: Vec<u8>,
}

impl std::fmt::Debug for Mp4Writer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mp4Writer")
            .field("path", &self.path)
            .field("size", &(self.width, self.height))
            .field("frames", &self.sizes.len())
            .finish_non_exhaustive()
    }
}

impl Mp4Writer {
    /// Creates `path` (truncating it) for `width x height` frames at `fps`, with the default,
    /// phone-like [`Mp4WriterConfig`].
    pub fn create(path: &Path, width: usize, height: usize, fps: f64) -> Result<Self, VideoError> {
        Self::create_with(path, width, height, fps, Mp4WriterConfig::default())
    }

    /// As [`Mp4Writer::create`] with explicit encoder settings.
    pub fn create_with(
        path: &Path,
        width: usize,
        height: usize,
        fps: f64,
        config: Mp4WriterConfig,
    ) -> Result<Self, VideoError> {
        check_size(path, width, height)?;
        check_fps(fps)?;
        let (timescale, frame_duration) = time_base(fps);
        let bitrate = config
            .bitrate_bps
            .unwrap_or_else(|| default_bitrate(width, height, fps));
        let keyframes = config
            .keyframe_interval
            .unwrap_or(fps.round().max(1.0) as u32);
        let encoder = H264Encoder::new(EncodeSettings {
            width,
            height,
            fps,
            bitrate_bps: bitrate,
            keyframe_interval: keyframes,
            threads: config.threads,
        })
        .map_err(|message| VideoError::Encode {
            path: path.to_path_buf(),
            frame: 0,
            message,
        })?;
        let out = File::create(path).map_err(|e| VideoError::io(path, e))?;
        let temp_path = temp_path_for(path);
        let temp = File::create(&temp_path).map_err(|e| VideoError::io(&temp_path, e))?;
        Ok(Mp4Writer {
            path: path.to_path_buf(),
            temp_path,
            out,
            temp: Some(BufWriter::with_capacity(1 << 20, temp)),
            encoder,
            width,
            height,
            timescale,
            frame_duration,
            sizes: Vec::new(),
            sync: Vec::new(),
            durations: Vec::new(),
            frames_in: 0,
            sample: Vec::new(),
        })
    }

    /// Encodes and appends one frame.
    pub fn write(&mut self, image: &GrayImage) -> Result<(), VideoError> {
        let frame = self.frames_in;
        if (image.width(), image.height()) != (self.width, self.height) {
            return Err(VideoError::FrameSize {
                path: self.path.clone(),
                frame,
                width: image.width(),
                height: image.height(),
                expected_width: self.width,
                expected_height: self.height,
            });
        }
        let idr = self
            .encoder
            .encode(image, &mut self.sample)
            .map_err(|m| self.encode_error(m))?;
        if self.sample.is_empty() {
            // The encoder dropped the frame: the previous one is shown for longer, so the
            // timestamps of the following frames stay right.
            return match self.durations.last().map(|&(_, d)| d) {
                Some(last) => {
                    extend_last(&mut self.durations, last, self.frame_duration);
                    self.frames_in += 1;
                    Ok(())
                }
                None => {
                    Err(self
                        .encode_error("the encoder produced no data for the first frame".into()))
                }
            };
        }
        let size = u32::try_from(self.sample.len())
            .map_err(|_| self.encode_error("one frame encoded to more than 4 GiB".into()))?;
        let Some(temp) = self.temp.as_mut() else {
            return Err(self.encode_error("the writer is closed".into()));
        };
        temp.write_all(&self.sample)
            .map_err(|e| VideoError::io(&self.temp_path, e))?;
        self.sizes.push(size);
        if idr {
            self.sync.push(self.sizes.len() as u32);
        }
        push_duration(&mut self.durations, self.frame_duration);
        self.frames_in += 1;
        Ok(())
    }

    /// Frames accepted so far.
    pub fn frames_written(&self) -> u64 {
        self.frames_in
    }

    /// Writes the index and the samples to the output file and removes the temporary file.
    pub fn finish(mut self) -> Result<WrittenVideo, VideoError> {
        let result = self.finish_inner();
        if result.is_err() {
            // Leave no half-written file that looks like a video.
            let _ = std::fs::remove_file(&self.path);
        }
        result
    }

    fn finish_inner(&mut self) -> Result<WrittenVideo, VideoError> {
        let Some(temp) = self.temp.take() else {
            return Err(self.encode_error("the writer is closed".into()));
        };
        temp.into_inner()
            .map_err(|e| VideoError::io(&self.temp_path, e.into_error()))?;
        let Some((sps, pps)) = self.encoder.parameter_sets() else {
            return Err(
                self.encode_error("no frames were written; an MP4 needs at least one".into())
            );
        };
        let avcc = AvcConfig::to_bytes(sps, pps).map_err(|m| self.encode_error(m))?;
        let header = mux::header(&TrackHeader {
            width: self.width as u16,
            height: self.height as u16,
            timescale: self.timescale,
            durations: &self.durations,
            sizes: &self.sizes,
            sync: &self.sync,
            avcc: &avcc,
        });
        let mut out = BufWriter::with_capacity(1 << 20, &self.out);
        out.write_all(&header)
            .map_err(|e| VideoError::io(&self.path, e))?;
        let mut samples =
            File::open(&self.temp_path).map_err(|e| VideoError::io(&self.temp_path, e))?;
        let copied =
            std::io::copy(&mut samples, &mut out).map_err(|e| VideoError::io(&self.path, e))?;
        out.flush().map_err(|e| VideoError::io(&self.path, e))?;
        drop(out);
        let payload: u64 = self.sizes.iter().map(|&s| s as u64).sum();
        if copied != payload {
            return Err(self.encode_error(format!(
                "the temporary sample file {} holds {copied} bytes, expected {payload}",
                self.temp_path.display()
            )));
        }
        let _ = std::fs::remove_file(&self.temp_path);
        let bytes = header.len() as u64 + payload;
        let ticks: u64 = self
            .durations
            .iter()
            .map(|&(n, d)| n as u64 * d as u64)
            .sum();
        let seconds = ticks as f64 / self.timescale as f64;
        Ok(WrittenVideo {
            frames: self.sizes.len() as u64,
            bytes,
            bitrate_bps: if seconds > 0.0 {
                payload as f64 * 8.0 / seconds
            } else {
                0.0
            },
        })
    }

    fn encode_error(&self, message: String) -> VideoError {
        VideoError::Encode {
            path: self.path.clone(),
            frame: self.frames_in,
            message,
        }
    }
}

impl Drop for Mp4Writer {
    fn drop(&mut self) {
        // Best effort: the temporary file is ours and useless without the index.
        drop(self.temp.take());
        let _ = std::fs::remove_file(&self.temp_path);
    }
}

fn push_duration(runs: &mut Vec<(u32, u32)>, duration: u32) {
    match runs.last_mut() {
        Some((count, d)) if *d == duration => *count += 1,
        _ => runs.push((1, duration)),
    }
}

/// Lengthens the last sample by one frame duration.
fn extend_last(runs: &mut Vec<(u32, u32)>, last_duration: u32, frame_duration: u32) {
    if let Some((count, _)) = runs.last_mut() {
        *count -= 1;
        if *count == 0 {
            runs.pop();
        }
    }
    runs.push((1, last_duration + frame_duration));
}

fn check_size(path: &Path, width: usize, height: usize) -> Result<(), VideoError> {
    let reject = |reason| {
        Err(VideoError::InvalidSize {
            path: path.to_path_buf(),
            width,
            height,
            reason,
        })
    };
    if width % 2 == 1 || height % 2 == 1 {
        return reject(
            "H.264 4:2:0 needs even width and height; crop or pad the images by one pixel",
        );
    }
    if width < 16 || height < 16 {
        return reject("frames must be at least 16x16");
    }
    if width.max(height) > MAX_SIZE.0 || width.min(height) > MAX_SIZE.1 {
        return reject("OpenH264 encodes at most 3840x2160 (or 2160x3840)");
    }
    Ok(())
}

/// Timescale and frame duration for a constant rate: NTSC rates `n * 1000 / 1001` exactly,
/// any other rate to the nearest millihertz.
fn time_base(fps: f64) -> (u32, u32) {
    let n = (fps * 1.001).round();
    if n >= 1.0 && (fps - n * 1000.0 / 1001.0).abs() < 1e-9 * fps && fps.fract() != 0.0 {
        return ((n as u32) * 1000, 1001);
    }
    (((fps * 1000.0).round() as u32).max(1), 1000)
}

fn default_bitrate(width: usize, height: usize, fps: f64) -> u32 {
    let scale = (width * height) as f64 * fps / (1920.0 * 1080.0 * 30.0);
    (DEFAULT_BITRATE_1080P30 as f64 * scale).clamp(500_000.0, 100_000_000.0) as u32
}

fn temp_path_for(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "video.mp4".into());
    path.with_file_name(format!(".{name}.samples.tmp"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_bases() {
        assert_eq!(time_base(30.0), (30000, 1000));
        assert_eq!(time_base(30000.0 / 1001.0), (30000, 1001));
        assert_eq!(time_base(60000.0 / 1001.0), (60000, 1001));
        assert_eq!(time_base(12.5), (12500, 1000));
        assert_eq!(time_base(29.97), (29970, 1000));
    }

    #[test]
    fn dropped_frames_lengthen_the_previous_one() {
        let mut runs = Vec::new();
        for _ in 0..3 {
            push_duration(&mut runs, 1000);
        }
        extend_last(&mut runs, 1000, 1000);
        push_duration(&mut runs, 1000);
        assert_eq!(runs, [(2, 1000), (1, 2000), (1, 1000)]);
    }

    #[test]
    fn default_bitrate_is_phone_like() {
        assert_eq!(default_bitrate(1920, 1080, 30.0), 12_000_000);
        assert_eq!(default_bitrate(160, 120, 30.0), 500_000);
    }
}
