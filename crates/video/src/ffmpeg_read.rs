//! Any video FFmpeg can read (HEVC, H.264, AV1, VP9, ... in MP4, MOV, MKV, WebM, TS, fragmented
//! MP4) as a stream of gray frames, through the system's libavformat/libavcodec.
//!
//! Same contract as [`crate::Mp4Source`]: frames in the decoder's output order (presentation
//! order) counted from 0, timestamps from the container (`pts * time_base`, edit lists applied
//! by FFmpeg's demuxer), gray full range, and a damaged file yields its decodable frames, then
//! one error naming the frame (decode order) and byte offset where it broke. Streaming: FFmpeg
//! reads packets on demand and the decoder holds a bounded number of pictures.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Once;

use ff::codec::context::Context as CodecContext;
use ff::decoder::Video as VideoDecoder;
use ff::format::context::Input;
use ff::util::color::Range;
use ff::{Packet, Rational, media};
use ffmpeg_next as ff;

use crate::ffmpeg_luma::LumaLayout;
use crate::{Frame, FrameSource, VideoError};

/// Decoder settings for [`FfmpegSource`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FfmpegConfig {
    /// Decoder threads: 0 lets FFmpeg choose (one per core, frame and slice threading), 1
    /// decodes on the calling thread only. Output is the same for every setting.
    pub threads: usize,
}

impl Default for FfmpegConfig {
    /// One decoder thread: the caller's pipeline decides how cores are shared.
    fn default() -> Self {
        FfmpegConfig { threads: 1 }
    }
}

/// Facts about a video opened with FFmpeg, known before decoding.
#[derive(Debug, Clone, PartialEq)]
pub struct FfmpegInfo {
    /// Container format as FFmpeg names it, e.g. `mov,mp4,m4a,3gp,3g2,mj2` or `matroska,webm`.
    pub container: String,
    /// Codec name, e.g. `h264`, `hevc`, `av1`.
    pub codec: String,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Frames the container's index lists, if it has one (MP4/MOV do, MKV usually not).
    pub frame_count: Option<u64>,
    /// The stream's time base as `(numerator, denominator)` seconds per timestamp unit.
    pub time_base: (i32, i32),
}

/// Frames of the best video stream of a file, decoded by FFmpeg (the `ffmpeg` feature).
pub struct FfmpegSource {
    path: PathBuf,
    file_len: u64,
    input: Input,
    decoder: VideoDecoder,
    stream: usize,
    time_base: Rational,
    frame_rate: Rational,
    info: FfmpegInfo,
    packet: Packet,
    picture: ff::frame::Video,
    luma: Option<(ff::format::Pixel, Range, LumaLayout)>,
    /// Packets of the stream read so far (decode order), including ones FFmpeg discards.
    packets: u64,
    /// Latest end (pts + duration, stream time base) of the packets read so far.
    data_end: Option<i64>,
    /// End of input reached or an error met: the decoder is being drained.
    draining: bool,
    /// The error to report once the decoder is drained.
    error: Option<VideoError>,
    queue: VecDeque<Result<Frame, VideoError>>,
    delivered: u64,
    last_pts: Option<f64>,
    finished: bool,
}

impl std::fmt::Debug for FfmpegSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FfmpegSource")
            .field("path", &self.path)
            .field("info", &self.info)
            .field("packets", &self.packets)
            .finish_non_exhaustive()
    }
}

/// FFmpeg's global setup, once: it would otherwise log every concealed error to stderr; the
/// errors that end a stream are reported through [`VideoError`] instead.
fn init() {
    static INIT: Once = Once::new();
    INIT.call_once(|| {
        let _ = ff::init();
        ff::util::log::set_level(ff::util::log::Level::Fatal);
    });
}

impl FfmpegSource {
    /// Opens a file with one decoder thread ([`FfmpegConfig::default`]).
    pub fn open(path: &Path) -> Result<Self, VideoError> {
        Self::open_with(path, FfmpegConfig::default())
    }

    /// Opens a file and its best video stream. Fails with a message naming the file if it is
    /// missing, not a container FFmpeg knows, has no video stream, or no decoder for it.
    pub fn open_with(path: &Path, config: FfmpegConfig) -> Result<Self, VideoError> {
        init();
        let file_len = std::fs::metadata(path)
            .map_err(|e| VideoError::io(path, e))?
            .len();
        let ffmpeg_error = |what: &str, e: ff::Error| VideoError::Ffmpeg {
            path: path.to_path_buf(),
            message: format!("{what}: {e}"),
        };
        let input = ff::format::input(path).map_err(|e| ffmpeg_error("cannot open", e))?;
        let stream = input
            .streams()
            .best(media::Type::Video)
            .ok_or(VideoError::NoVideoTrack {
                path: path.to_path_buf(),
                tracks: input.nb_streams() as usize,
            })?;
        let index = stream.index();
        let time_base = stream.time_base();
        let frame_rate = match stream.avg_frame_rate() {
            r if r.numerator() > 0 && r.denominator() > 0 => r,
            _ => stream.rate(),
        };
        let listed = stream.frames();
        let mut context = CodecContext::from_parameters(stream.parameters())
            .map_err(|e| ffmpeg_error("cannot read the video stream's parameters", e))?;
        // SAFETY: a plain field of the codec context, set before the decoder is opened.
        unsafe { (*context.as_mut_ptr()).thread_count = config.threads.min(64) as i32 };
        let codec_name = context.id().name().to_string();
        let decoder = context.decoder().video().map_err(|e| {
            ffmpeg_error(&format!("no decoder for its {codec_name} video stream"), e)
        })?;
        if decoder.width() == 0 || decoder.height() == 0 {
            return Err(VideoError::Ffmpeg {
                path: path.to_path_buf(),
                message: format!("the {codec_name} stream has no frame size"),
            });
        }
        let info = FfmpegInfo {
            container: input.format().name().to_string(),
            codec: codec_name,
            width: decoder.width() as usize,
            height: decoder.height() as usize,
            frame_count: (listed > 0).then_some(listed as u64),
            time_base: (time_base.numerator(), time_base.denominator()),
        };
        Ok(FfmpegSource {
            path: path.to_path_buf(),
            file_len,
            input,
            decoder,
            stream: index,
            time_base,
            frame_rate,
            info,
            packet: Packet::empty(),
            picture: ff::frame::Video::empty(),
            luma: None,
            packets: 0,
            data_end: None,
            draining: false,
            error: None,
            queue: VecDeque::new(),
            delivered: 0,
            last_pts: None,
            finished: false,
        })
    }

    /// Container, codec, size, listed frame count and time base.
    pub fn info(&self) -> &FfmpegInfo {
        &self.info
    }

    /// The file being read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Takes a decoded picture if one is ready; otherwise feeds the decoder one packet (or the
    /// end of input), remembering why input ended early.
    fn step(&mut self) {
        match self.decoder.receive_frame(&mut self.picture) {
            Ok(()) => return self.deliver(),
            Err(ff::Error::Eof) => {
                self.finished = true;
                if let Some(e) = self.error.take() {
                    self.queue.push_back(Err(e));
                }
                return;
            }
            Err(ff::Error::Other { errno }) if errno == ff::error::EAGAIN => {}
            Err(e) => {
                // The decoder failed while producing a picture: nothing more can come out.
                let frame = self.packets.saturating_sub(1);
                let err = self
                    .error
                    .take()
                    .unwrap_or_else(|| self.damaged(frame, None, e));
                self.queue.push_back(Err(err));
                self.finished = true;
                return;
            }
        }
        if self.draining {
            // The decoder asked for input after end of input: treat as drained.
            self.finished = true;
            if let Some(e) = self.error.take() {
                self.queue.push_back(Err(e));
            }
            return;
        }
        match self.read_packet() {
            Ok(true) => {}
            Ok(false) => return self.end_input(None),
            Err(e) => return self.end_input(Some(e)),
        }
        let frame = self.packets - 1;
        if let Err(e) = self.decoder.send_packet(&self.packet) {
            let offset = position(&self.packet);
            let err = self.damaged(frame, offset, e);
            self.end_input(Some(err));
        }
    }

    /// Reads the next packet of our stream into `self.packet`. `Ok(false)` at the end of input.
    fn read_packet(&mut self) -> Result<bool, VideoError> {
        loop {
            match self.packet.read(&mut self.input) {
                Ok(()) if self.packet.stream() != self.stream => continue,
                Ok(()) => {}
                Err(ff::Error::Eof) => return self.check_complete().map(|()| false),
                Err(e) => return Err(self.damaged(self.packets, None, e)),
            }
            let frame = self.packets;
            self.packets += 1;
            if let Some(pts) = self.packet.pts() {
                let end = pts.saturating_add(self.packet.duration().max(0));
                self.data_end = Some(self.data_end.map_or(end, |e| e.max(end)));
            }
            if self.packet.is_corrupt() {
                // A short read at the end of the file is truncation; otherwise the demuxer
                // found the packet damaged (e.g. a transport stream continuity error).
                let offset = position(&self.packet);
                let end = offset.map(|o| o + self.packet.size() as u64);
                if end.is_some_and(|end| end >= self.file_len) {
                    let what = format!("its data is cut at byte {}", self.file_len);
                    return Err(self.ends_early(frame, what));
                }
                return Err(VideoError::Damaged {
                    path: self.path.clone(),
                    codec: self.info.codec.clone(),
                    frame,
                    offset,
                    message: "the demuxer marked the packet as corrupt".into(),
                });
            }
            return Ok(true);
        }
    }

    /// At the end of input: an error if the container's index lists frames that never came,
    /// or, for a file without an index holding only this stream (so that the container's
    /// duration is the video's), if the data ends more than 1.5 frames before that duration.
    fn check_complete(&self) -> Result<(), VideoError> {
        let frame = self.packets;
        if let Some(listed) = self.info.frame_count {
            return match self.packets < listed {
                true => Err(self.ends_early(frame, format!("the index lists {listed} frames"))),
                false => Ok(()),
            };
        }
        let duration = self.input.duration();
        if self.input.nb_streams() != 1 || duration <= 0 {
            return Ok(());
        }
        // SAFETY: a plain field of the open format context.
        let start = match unsafe { (*self.input.as_ptr()).start_time } {
            ff::ffi::AV_NOPTS_VALUE => 0,
            t => t,
        };
        let promised = (start + duration) as f64 / f64::from(ff::ffi::AV_TIME_BASE);
        let reached = self
            .data_end
            .map_or(0.0, |e| e as f64 * f64::from(self.time_base));
        let period = 1.0 / f64::from(self.frame_rate).max(1e-3);
        if reached + 1.5 * period < promised {
            let what = format!(
                "the container says the video lasts until {promised:.3} s and the data ends at \
                 {reached:.3} s"
            );
            return Err(self.ends_early(frame, what));
        }
        Ok(())
    }

    fn ends_early(&self, frame: u64, promised: String) -> VideoError {
        VideoError::EndsEarly {
            path: self.path.clone(),
            frame,
            promised,
            file_len: self.file_len,
        }
    }

    fn damaged(&self, frame: u64, offset: Option<u64>, e: ff::Error) -> VideoError {
        VideoError::Damaged {
            path: self.path.clone(),
            codec: self.info.codec.clone(),
            frame,
            offset,
            message: e.to_string(),
        }
    }

    /// No more input: drain the pictures the decoder still holds, then report `error` if any.
    fn end_input(&mut self, error: Option<VideoError>) {
        self.error = error;
        self.draining = true;
        if self.decoder.send_eof().is_err() {
            self.finished = true;
            if let Some(e) = self.error.take() {
                self.queue.push_back(Err(e));
            }
        }
    }

    /// Converts the received picture to a gray frame with its timestamp and queues it.
    fn deliver(&mut self) {
        let (w, h) = (
            self.picture.width() as usize,
            self.picture.height() as usize,
        );
        if (w, h) != (self.info.width, self.info.height) {
            let err = VideoError::FrameSize {
                path: self.path.clone(),
                frame: self.delivered,
                width: w,
                height: h,
                expected_width: self.info.width,
                expected_height: self.info.height,
            };
            return self.stop(err);
        }
        let format = self.picture.format();
        let range = self.picture.color_range();
        if !matches!(&self.luma, Some((f, r, _)) if *f == format && *r == range) {
            let full = match range {
                Range::JPEG => true,
                Range::MPEG => false,
                _ => LumaLayout::default_full_range(format),
            };
            match LumaLayout::new(format, full) {
                Ok(layout) => self.luma = Some((format, range, layout)),
                Err(message) => {
                    let err = VideoError::Ffmpeg {
                        path: self.path.clone(),
                        message,
                    };
                    return self.stop(err);
                }
            }
        }
        let Some((_, _, layout)) = &self.luma else {
            return;
        };
        let plane = layout.plane();
        let image = if plane < self.picture.planes() {
            layout.to_gray(self.picture.data(plane), self.picture.stride(plane), w, h)
        } else {
            None
        };
        let Some(image) = image else {
            let err = VideoError::Ffmpeg {
                path: self.path.clone(),
                message: format!("decoded frame {} has a short luma plane", self.delivered),
            };
            return self.stop(err);
        };
        let pts_seconds = match self.picture.pts().or(self.picture.timestamp()) {
            Some(t) => t as f64 * f64::from(self.time_base),
            // No timestamp at all (raw elementary streams): one frame period after the last.
            None => self
                .last_pts
                .map_or(0.0, |p| p + 1.0 / f64::from(self.frame_rate).max(1e-3)),
        };
        self.last_pts = Some(pts_seconds);
        self.queue.push_back(Ok(Frame {
            index: self.delivered,
            pts_seconds,
            image,
        }));
        self.delivered += 1;
    }

    /// Ends the stream with `err` right away (the frames still in the decoder are not usable).
    fn stop(&mut self, err: VideoError) {
        self.queue.push_back(Err(err));
        self.finished = true;
    }
}

/// The packet's byte offset in the file, if the demuxer knows it.
fn position(packet: &Packet) -> Option<u64> {
    u64::try_from(packet.position()).ok()
}

impl Iterator for FfmpegSource {
    type Item = Result<Frame, VideoError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(item) = self.queue.pop_front() {
                return Some(item);
            }
            if self.finished {
                return None;
            }
            self.step();
        }
    }
}

impl FrameSource for FfmpegSource {
    fn frame_count(&self) -> Option<u64> {
        self.info.frame_count
    }

    fn dimensions(&self) -> Option<(usize, usize)> {
        Some((self.info.width, self.info.height))
    }
}
