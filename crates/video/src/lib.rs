//! Frame sources and an H.264 MP4 writer for tagtrail, in pure cargo (no system libraries):
//! OpenH264 is compiled from its bundled source and the MP4 boxes are read and written here.
//! Optional features: `ffmpeg` (`FfmpegSource`: HEVC and every other codec, through the
//! system's FFmpeg) and `webcam` (`WebcamSource`: V4L2 capture devices on Linux).
//!
//! An edge crate: it opens files. Only the CLI, tests and benches use it; algorithm crates take
//! the [`Frame`]s' images. See `docs/video.md` for formats, limits and measured speed.
//!
//! ```
//! use tagtrail_image::GrayImage;
//! use tagtrail_video::{Mp4Source, Mp4Writer};
//!
//! let path = std::env::temp_dir().join(format!("tagtrail-doc-{}.mp4", std::process::id()));
//! let mut writer = Mp4Writer::create(&path, 64, 48, 25.0)?;
//! for i in 0..3u8 {
//!     writer.write(&GrayImage::filled(64, 48, 60 * i))?;
//! }
//! assert_eq!(writer.finish()?.frames, 3);
//!
//! let frames: Vec<_> = Mp4Source::open(&path)?.collect::<Result<_, _>>()?;
//! assert_eq!(frames.len(), 3);
//! assert_eq!(frames[2].pts_seconds, 2.0 / 25.0);
//! assert!(frames[2].image.get(10, 10).abs_diff(120) <= 2);
//! # std::fs::remove_file(&path)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

/// AVCC (length-prefixed) and Annex B (start code) framing of H.264 NAL units.
mod annexb;
/// The `avcC` decoder configuration record (SPS/PPS and NAL length size).
mod avcc;
/// ISO-BMFF box reading: bounds-checked reader, child boxes, top-level scan.
mod bmff;
/// The crate's error type.
mod error;
/// FFmpeg's pixel formats to gray images (the `ffmpeg` feature).
#[cfg(feature = "ffmpeg")]
mod ffmpeg_luma;
/// Any codec and container through the system's FFmpeg (the `ffmpeg` feature).
#[cfg(feature = "ffmpeg")]
mod ffmpeg_read;
/// Image sequences: explicit lists and naturally sorted folders.
mod folder;
/// Gray images to H.264 samples with OpenH264.
mod h264_encode;
/// Decoded luma planes to gray images, with the video-range stretch.
mod luma;
/// `moov` parsing: the video track, its codec, edit list and sample table.
mod moov;
/// H.264 MP4/MOV reading as a stream of frames.
mod mp4_read;
/// Gray frames to H.264 MP4.
mod mp4_write;
/// MP4 header (`ftyp` + `moov`) writing.
mod mux;
/// Natural ordering of file names.
mod natural;
/// Per-sample offsets and timestamps from the `stbl` boxes.
mod sample_table;
/// `Frame`, the `FrameSource` trait and opening a source by path.
mod source;
/// The SPS fields needed to know the luma range.
mod sps;
/// V4L2 capture devices (the `webcam` feature, Linux).
#[cfg(feature = "webcam")]
mod webcam;

pub use error::VideoError;
#[cfg(feature = "ffmpeg")]
pub use ffmpeg_read::{FfmpegConfig, FfmpegInfo, FfmpegSource};
pub use folder::{ImageFolder, ImageList};
pub use mp4_read::{Mp4Info, Mp4Source};
pub use mp4_write::{DEFAULT_BITRATE_1080P30, Mp4Writer, Mp4WriterConfig, WrittenVideo};
pub use natural::natural_cmp;
pub use source::{Frame, FrameSource, SourceOptions, VideoDecoder, open_source, open_source_with};
#[cfg(feature = "webcam")]
pub use webcam::{WebcamConfig, WebcamSource};
