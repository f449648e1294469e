//! H.264 video in MP4/MOV files as a stream of gray frames, decoded with OpenH264.
//!
//! Streaming: only the `moov` index is held in memory (plus 24 bytes per sample for the
//! flattened table); each sample is read from the file when its turn comes, and decoded frames
//! are handed out one at a time, so memory does not grow with the length of the video.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use openh264::OpenH264API;
use openh264::decoder::{Decoder, DecoderConfig, Flush};
use tagtrail_image::GrayImage;

use crate::annexb::{NAL_SPS, avcc_to_annexb, nal_type, push_parameter_sets};
use crate::bmff::{ScanError, TopBox, scan_top_level};
use crate::luma::LumaMap;
use crate::moov::{self, Edit, MoovContent, VideoTrack};
use crate::sps;
use crate::{Frame, FrameSource, VideoError};

/// Largest `moov` box read into memory. Real ones are kilobytes to a few megabytes (about
/// 20 bytes per frame); a bigger one is damage, and refusing it keeps memory bounded.
const MAX_MOOV_BYTES: u64 = 256 << 20;

/// Facts about an opened video, known before decoding.
#[derive(Debug, Clone, PartialEq)]
pub struct Mp4Info {
    /// Coded width in pixels, from the sample description.
    pub width: usize,
    /// Coded height in pixels.
    pub height: usize,
    /// Samples (coded frames) in the track; the edit list may present fewer.
    pub sample_count: u64,
    /// Media timescale: timestamp units per second.
    pub timescale: u32,
    /// Whether luma is full range (0..255). Video-range luma (16..235, what phones record) is
    /// stretched to 0..255 in the delivered frames.
    pub full_range: bool,
}

/// Frames of the first H.264 video track of an MP4 or MOV file.
///
/// Timestamps come from the container: decode times from `stts`, composition offsets from
/// `ctts`, shifted and trimmed by the edit list (a leading empty edit and the first media edit
/// are applied, as ffmpeg does; later edits are ignored). Frames outside the edit are decoded
/// (later frames may reference them) but not delivered. `Frame::index` counts delivered frames.
///
/// A damaged file yields every frame that could be decoded, then one error naming the frame
/// (decode order) and byte offset where it broke, then ends.
pub struct Mp4Source {
    path: PathBuf,
    file: File,
    file_len: u64,
    track: VideoTrack,
    length_size: usize,
    parameter_sets: Vec<Vec<u8>>,
    luma: LumaMap,
    decoder: Decoder,
    next_sample: usize,
    /// Composition times of samples fed to the decoder whose picture has not come out yet.
    /// The decoder outputs in presentation order, so the smallest is the next picture's.
    pending: BinaryHeap<Reverse<i64>>,
    last_cts: i64,
    queue: VecDeque<Result<Frame, VideoError>>,
    delivered: u64,
    finished: bool,
    sample: Vec<u8>,
    annexb: Vec<u8>,
}

impl std::fmt::Debug for Mp4Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mp4Source")
            .field("path", &self.path)
            .field("info", &self.info())
            .field("next_sample", &self.next_sample)
            .finish_non_exhaustive()
    }
}

impl Mp4Source {
    /// Opens a file and reads its index. Fails with a message naming the file if it is missing,
    /// not MP4/MOV, has no video track, uses another codec than H.264 or has a damaged index.
    pub fn open(path: &Path) -> Result<Self, VideoError> {
        let mut file = File::open(path).map_err(|e| VideoError::io(path, e))?;
        let file_len = file.metadata().map_err(|e| VideoError::io(path, e))?.len();
        let boxes = scan_top_level(&mut file, file_len).map_err(|e| match e {
            ScanError::Io(e) => VideoError::io(path, e),
            ScanError::NotBmff(reason) => VideoError::NotMp4 {
                path: path.to_path_buf(),
                reason,
            },
            ScanError::Damaged(reason) => VideoError::corrupt(path, reason),
        })?;
        let moov = read_moov(path, &mut file, file_len, &boxes)?;
        let track = match moov::parse(&moov).map_err(|r| VideoError::corrupt(path, r))? {
            MoovContent::Video(track) => track,
            MoovContent::NoVideo(tracks) => {
                return Err(VideoError::NoVideoTrack {
                    path: path.to_path_buf(),
                    tracks,
                });
            }
        };
        drop(moov);
        if !moov::is_h264(track.codec) {
            let (codec, hint) = moov::codec_hint(track.codec);
            return Err(VideoError::UnsupportedCodec {
                path: path.to_path_buf(),
                codec,
                hint,
            });
        }
        if track.samples.is_empty() && boxes.iter().any(|b| &b.kind == b"moof") {
            return Err(VideoError::corrupt(
                path,
                "fragmented MP4 (samples in moof boxes) is not supported; remux with \
                 ffmpeg -i IN -c copy OUT.mp4",
            ));
        }
        let (length_size, parameter_sets) = match &track.avc {
            Some(avc) => (avc.length_size, [avc.sps.clone(), avc.pps.clone()].concat()),
            // avc3 without avcC: parameter sets travel in the samples.
            None => (4, Vec::new()),
        };
        let full_range = parameter_sets
            .iter()
            .find(|s| nal_type(s) == NAL_SPS)
            .and_then(|s| sps::full_range(s))
            .unwrap_or(false);
        let config = DecoderConfig::new().flush_after_decode(Flush::NoFlush);
        let decoder =
            Decoder::with_api_config(OpenH264API::from_source(), config).map_err(|e| {
                VideoError::Decode {
                    path: path.to_path_buf(),
                    frame: 0,
                    offset: 0,
                    message: format!("cannot create the OpenH264 decoder: {e}"),
                }
            })?;
        Ok(Mp4Source {
            path: path.to_path_buf(),
            file,
            file_len,
            track,
            length_size,
            parameter_sets,
            luma: LumaMap::new(full_range),
            decoder,
            next_sample: 0,
            pending: BinaryHeap::new(),
            last_cts: 0,
            queue: VecDeque::new(),
            delivered: 0,
            finished: false,
            sample: Vec::new(),
            annexb: Vec::new(),
        })
    }

    /// Size, sample count, timescale and luma range of the video.
    pub fn info(&self) -> Mp4Info {
        Mp4Info {
            width: self.track.width as usize,
            height: self.track.height as usize,
            sample_count: self.track.samples.len() as u64,
            timescale: self.track.timescale,
            full_range: self.luma.is_identity(),
        }
    }

    /// The file being read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Feeds the next sample to the decoder, queueing any picture that comes out, or the
    /// error that ends the stream.
    fn step(&mut self) {
        let i = self.next_sample;
        self.next_sample += 1;
        let s = self.track.samples[i];
        let end = s.offset.saturating_add(s.size as u64);
        if end > self.file_len {
            let err = VideoError::Truncated {
                path: self.path.clone(),
                frame: i as u64,
                offset: s.offset,
                end,
                file_len: self.file_len,
            };
            return self.fail(err);
        }
        self.sample.resize(s.size as usize, 0);
        let read = self
            .file
            .seek(SeekFrom::Start(s.offset))
            .and_then(|_| self.file.read_exact(&mut self.sample));
        if let Err(e) = read {
            return self.fail(VideoError::io(&self.path, e));
        }
        self.annexb.clear();
        if i == 0 {
            // MP4 keeps SPS/PPS in avcC, but the decoder expects them in the stream.
            push_parameter_sets(&self.parameter_sets, &mut self.annexb);
        }
        if let Err(message) = avcc_to_annexb(&self.sample, self.length_size, &mut self.annexb) {
            return self.fail(self.decode_error(i, message));
        }
        self.pending.push(Reverse(s.cts));
        let decoded = match self.decoder.decode(&self.annexb) {
            Ok(Some(yuv)) => Ok(self.luma.to_gray(&yuv)),
            Ok(None) => Ok(None),
            Err(e) => Err(e.to_string()),
        };
        match decoded {
            Ok(Some(image)) => self.deliver(image),
            Ok(None) => {}
            Err(message) => self.fail(self.decode_error(i, message)),
        }
    }

    fn decode_error(&self, i: usize, message: String) -> VideoError {
        VideoError::Decode {
            path: self.path.clone(),
            frame: i as u64,
            offset: self.track.samples[i].offset,
            message,
        }
    }

    /// Ends the stream: the pictures still inside the decoder first, then the error.
    fn fail(&mut self, err: VideoError) {
        self.drain_decoder();
        self.queue.push_back(Err(err));
        self.finished = true;
    }

    /// Takes the pictures the decoder still holds (reordering delay) and queues them.
    fn drain_decoder(&mut self) {
        let images: Vec<GrayImage> = match self.decoder.flush_remaining() {
            Ok(pictures) => pictures
                .iter()
                .filter_map(|yuv| self.luma.to_gray(yuv))
                .collect(),
            // Nothing more can be recovered; the caller reports why decoding stopped, or the
            // stream simply ends after the frames already delivered.
            Err(_) => Vec::new(),
        };
        for image in images {
            self.deliver(image);
        }
    }

    /// Gives a decoded picture its timestamp and queues it if the edit list presents it.
    fn deliver(&mut self, image: GrayImage) {
        let cts = match self.pending.pop() {
            Some(Reverse(t)) => t,
            None => self.last_cts, // more pictures than samples: never seen; keep going
        };
        self.last_cts = cts;
        let Edit {
            delay_seconds,
            media_start,
            media_end,
        } = self.track.edit;
        if cts < media_start || media_end.is_some_and(|end| cts >= end) {
            return;
        }
        let pts_seconds = delay_seconds + (cts - media_start) as f64 / self.track.timescale as f64;
        self.queue.push_back(Ok(Frame {
            index: self.delivered,
            pts_seconds,
            image,
        }));
        self.delivered += 1;
    }
}

/// Finds `moov` among the top-level boxes and reads it. A missing or cut-off `moov` is the
/// usual damage of an interrupted recording, so the messages say that.
fn read_moov(
    path: &Path,
    file: &mut File,
    file_len: u64,
    boxes: &[TopBox],
) -> Result<Vec<u8>, VideoError> {
    let Some(moov) = boxes.iter().find(|b| &b.kind == b"moov") else {
        let last = boxes.last().filter(|b| b.offset + b.size > file_len);
        let reason = match last {
            Some(cut) => format!(
                "no moov box (the index): the file is truncated inside the '{}' box that starts \
                 at byte {} and declares {} bytes, but the file ends at byte {file_len}",
                crate::bmff::fourcc_str(cut.kind),
                cut.offset,
                cut.size
            ),
            None => "no moov box (the index): the recording was not finished or the file was \
                     cut; frame data cannot be located without it"
                .to_string(),
        };
        return Err(VideoError::corrupt(path, reason));
    };
    if moov.offset + moov.size > file_len {
        return Err(VideoError::corrupt(
            path,
            format!(
                "the moov box (the index) at byte {} declares {} bytes but the file ends at \
                 byte {file_len}: the file is truncated",
                moov.offset, moov.size
            ),
        ));
    }
    let len = moov.size - moov.header;
    if len > MAX_MOOV_BYTES {
        return Err(VideoError::corrupt(
            path,
            format!("the moov box declares {len} bytes, more than the {MAX_MOOV_BYTES} accepted"),
        ));
    }
    let mut data = vec![0u8; len as usize];
    file.seek(SeekFrom::Start(moov.offset + moov.header))
        .and_then(|_| file.read_exact(&mut data))
        .map_err(|e| VideoError::io(path, e))?;
    Ok(data)
}

impl Iterator for Mp4Source {
    type Item = Result<Frame, VideoError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(item) = self.queue.pop_front() {
                return Some(item);
            }
            if self.finished {
                return None;
            }
            if self.next_sample < self.track.samples.len() {
                self.step();
            } else {
                self.drain_decoder();
                self.finished = true;
            }
        }
    }
}

impl FrameSource for Mp4Source {
    fn frame_count(&self) -> Option<u64> {
        Some(self.track.samples.len() as u64)
    }

    fn dimensions(&self) -> Option<(usize, usize)> {
        Some((self.track.width as usize, self.track.height as usize))
    }
}
