//! The crate's one error type. Every message names the file and says what is wrong with it, and
//! for broken video data at which frame and byte offset it broke.

use std::path::{Path, PathBuf};

use thiserror::Error;

/// Why a frame source or the MP4 writer failed.
#[derive(Debug, Error)]
pub enum VideoError {
    /// The path does not exist.
    #[error("{}: no such file or directory", path.display())]
    NotFound {
        /// The missing path.
        path: PathBuf,
    },
    /// Opening, reading, writing or listing failed for another reason (permissions, disk full, ...).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not an ISO-BMFF (MP4/MOV) file at all.
    #[error("{}: not an MP4/MOV file: {reason}", path.display())]
    NotMp4 {
        /// The file.
        path: PathBuf,
        /// What was found instead.
        reason: String,
    },
    /// The MP4 holds no video track.
    #[error("{}: no video track (found {tracks} other track(s))", path.display())]
    NoVideoTrack {
        /// The file.
        path: PathBuf,
        /// How many non-video tracks there were.
        tracks: usize,
    },
    /// The video track uses a codec this build cannot decode.
    #[error("{}: video track is {codec}, which {hint}", path.display())]
    UnsupportedCodec {
        /// The file.
        path: PathBuf,
        /// Codec name and sample-entry four-character code, e.g. `HEVC/H.265 (hvc1)`.
        codec: String,
        /// What would be needed instead.
        hint: &'static str,
    },
    /// The container's own tables are inconsistent or damaged.
    #[error("{}: corrupt MP4: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Which box or table is wrong and how.
        reason: String,
    },
    /// A frame's data lies past the end of the file (an interrupted recording or copy).
    /// The frames before it were delivered.
    #[error(
        "{}: file is truncated: frame {frame} (decode order) needs bytes {offset}..{end} but the \
         file ends at byte {file_len}",
        path.display()
    )]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Sample number in decode order, from 0.
        frame: u64,
        /// Byte offset of the sample in the file.
        offset: u64,
        /// One past its last byte.
        end: u64,
        /// The file's actual length.
        file_len: u64,
    },
    /// The H.264 decoder rejected a sample. The frames before it were delivered.
    #[error(
        "{}: H.264 data is corrupt at frame {frame} (decode order, sample at byte {offset}): {message}",
        path.display()
    )]
    Decode {
        /// The file.
        path: PathBuf,
        /// Sample number in decode order, from 0.
        frame: u64,
        /// Byte offset of the sample in the file.
        offset: u64,
        /// The decoder's or the NAL parser's message.
        message: String,
    },
    /// FFmpeg could not open the file or find a decoder for its video stream (`ffmpeg` feature).
    #[error("{}: ffmpeg cannot read this file: {message}", path.display())]
    Ffmpeg {
        /// The file.
        path: PathBuf,
        /// FFmpeg's message and what it was doing.
        message: String,
    },
    /// The demuxer or decoder rejected the data of a frame (`ffmpeg` feature). The frames
    /// before it were delivered.
    #[error(
        "{}: {codec} data is corrupt at frame {frame} (decode order{}): {message}",
        path.display(),
        at_byte(*offset)
    )]
    Damaged {
        /// The file.
        path: PathBuf,
        /// The codec's name as FFmpeg gives it, e.g. `hevc`.
        codec: String,
        /// Packet number of the stream in decode order, from 0.
        frame: u64,
        /// Byte offset of the packet in the file, if the demuxer knows it.
        offset: Option<u64>,
        /// FFmpeg's message.
        message: String,
    },
    /// The data ends before the last frame the container promises (`ffmpeg` feature): its index
    /// lists more frames, or its header a longer duration. The frames before it were delivered.
    #[error(
        "{}: file is truncated: the data ends at frame {frame} (decode order), but {promised}; \
         the file is {file_len} bytes long",
        path.display()
    )]
    EndsEarly {
        /// The file.
        path: PathBuf,
        /// The first frame (decode order, from 0) whose data is missing or cut.
        frame: u64,
        /// What the container promised, e.g. `the index lists 20 frames`.
        promised: String,
        /// The file's length in bytes.
        file_len: u64,
    },
    /// A capture device could not be opened or read (`webcam` feature).
    #[error("{}: webcam: {message}", device.display())]
    Webcam {
        /// The device, e.g. `/dev/video0`.
        device: PathBuf,
        /// What failed.
        message: String,
    },
    /// The input needs a cargo feature this build does not have.
    #[error("{what} needs the `{feature}` feature: rebuild with `--features {feature}`")]
    FeatureDisabled {
        /// What was asked for, naming the input.
        what: String,
        /// The cargo feature (of `tagtrail-video`, and of the `tagtrail` CLI package).
        feature: &'static str,
    },
    /// An image file of a folder or list could not be decoded.
    #[error("{}: cannot decode image: {message}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// The codec's message.
        message: String,
    },
    /// A directory holds no PNG or JPEG file.
    #[error("{}: no .png, .jpg or .jpeg files in this directory", path.display())]
    EmptyFolder {
        /// The directory.
        path: PathBuf,
    },
    /// A frame has another size than the first one (image sequences and videos have one size).
    #[error(
        "{}: frame {frame} is {width}x{height} but the first frame was {expected_width}x{expected_height}",
        path.display()
    )]
    FrameSize {
        /// The image file, or the MP4 being written.
        path: PathBuf,
        /// Frame number, from 0.
        frame: u64,
        /// Width found.
        width: usize,
        /// Height found.
        height: usize,
        /// Width of the first frame.
        expected_width: usize,
        /// Height of the first frame.
        expected_height: usize,
    },
    /// The MP4 writer cannot encode frames of this size.
    #[error("{}: cannot encode {width}x{height} frames: {reason}", path.display())]
    InvalidSize {
        /// The MP4 being written.
        path: PathBuf,
        /// Requested width.
        width: usize,
        /// Requested height.
        height: usize,
        /// The rule broken.
        reason: &'static str,
    },
    /// A frame rate is not a positive finite number in the allowed range.
    #[error("frame rate must be in (0, {max}] frames per second, got {fps}")]
    InvalidFps {
        /// The rate given.
        fps: f64,
        /// The largest allowed.
        max: f64,
    },
    /// The H.264 encoder failed.
    #[error("{}: H.264 encoder failed at frame {frame}: {message}", path.display())]
    Encode {
        /// The MP4 being written.
        path: PathBuf,
        /// Frame number, from 0.
        frame: u64,
        /// The encoder's message.
        message: String,
    },
}

/// `, packet at byte N` when the offset is known.
fn at_byte(offset: Option<u64>) -> String {
    offset.map_or(String::new(), |o| format!(", packet at byte {o}"))
}

impl VideoError {
    /// Wraps an I/O error, turning "not found" into [`VideoError::NotFound`].
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        if source.kind() == std::io::ErrorKind::NotFound {
            VideoError::NotFound {
                path: path.to_path_buf(),
            }
        } else {
            VideoError::Io {
                path: path.to_path_buf(),
                source,
            }
        }
    }

    pub(crate) fn corrupt(path: &Path, reason: impl Into<String>) -> Self {
        VideoError::Corrupt {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }
}
