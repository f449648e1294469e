//! What every frame source yields, and opening one from a path.

use std::path::Path;

use tagtrail_image::GrayImage;

use crate::{ImageFolder, ImageList, Mp4Source, VideoError};

/// One picture of a sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Position in the sequence, from 0, in the order the source delivers frames (the trace
    /// convention). For a video this is the decoder's output order, which equals decode order
    /// for streams without B-frames (all phone H.264 recordings we have seen, and our writer's).
    pub index: u64,
    /// Presentation time in seconds: from the container's timestamps for a video (time-to-sample
    /// table, composition offsets and edit list), `index / fps` for an image sequence.
    pub pts_seconds: f64,
    /// The picture as 8-bit gray, full range (0 = black, 255 = white), what the detector reads.
    pub image: GrayImage,
}

/// A stream of frames: an iterator of `Result<Frame, VideoError>`.
///
/// After an error the source may still yield the frames it could decode before the damage
/// (a truncated video yields its readable frames first, then the error) and then ends.
pub trait FrameSource: Iterator<Item = Result<Frame, VideoError>> {
    /// How many frames the source expects to deliver, if the container or folder says so. For
    /// a video this is its sample count: an upper bound when an edit list trims the video.
    fn frame_count(&self) -> Option<u64>;

    /// The frame size `(width, height)` in pixels, if known before decoding.
    fn dimensions(&self) -> Option<(usize, usize)>;
}

impl<S: FrameSource + ?Sized> FrameSource for Box<S> {
    fn frame_count(&self) -> Option<u64> {
        (**self).frame_count()
    }

    fn dimensions(&self) -> Option<(usize, usize)> {
        (**self).dimensions()
    }
}

/// Which decoder reads a video file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VideoDecoder {
    /// OpenH264 ([`Mp4Source`]) for H.264 in MP4/MOV; with the `ffmpeg` feature, FFmpeg for
    /// everything else (other codecs such as HEVC, other containers, fragmented MP4).
    #[default]
    Auto,
    /// Always OpenH264 (H.264 in MP4/MOV only).
    OpenH264,
    /// Always FFmpeg (`FfmpegSource`); an error naming the feature in builds without `ffmpeg`.
    Ffmpeg,
}

/// How [`open_source_with`] opens a path.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceOptions {
    /// Frame rate that sets the timestamps of image sequences (`index / image_fps`); videos
    /// and webcams carry their own.
    pub image_fps: f64,
    /// The decoder for video files.
    pub decoder: VideoDecoder,
    /// FFmpeg decoder threads (0: FFmpeg chooses, one per core). OpenH264 always uses one.
    pub ffmpeg_threads: usize,
}

impl Default for SourceOptions {
    fn default() -> Self {
        SourceOptions {
            image_fps: 30.0,
            decoder: VideoDecoder::Auto,
            ffmpeg_threads: 1,
        }
    }
}

/// Opens a frame source by looking at the path: a directory becomes an [`ImageFolder`], a PNG or
/// JPEG file a one-frame [`ImageList`], anything else is opened as a video (see
/// [`VideoDecoder::Auto`]). `image_fps` sets the timestamps of image sequences; videos carry
/// their own. [`open_source_with`] chooses the decoder and more.
pub fn open_source(path: &Path, image_fps: f64) -> Result<Box<dyn FrameSource>, VideoError> {
    open_source_with(
        path,
        &SourceOptions {
            image_fps,
            ..SourceOptions::default()
        },
    )
}

/// [`open_source`] with options. A character device (such as `/dev/video0`) is opened as a
/// webcam with the `webcam` feature.
pub fn open_source_with(
    path: &Path,
    options: &SourceOptions,
) -> Result<Box<dyn FrameSource>, VideoError> {
    let meta = std::fs::metadata(path).map_err(|e| VideoError::io(path, e))?;
    if meta.is_dir() {
        return Ok(Box::new(ImageFolder::open(path, options.image_fps)?));
    }
    if crate::folder::is_image_path(path) {
        return Ok(Box::new(ImageList::new(
            vec![path.to_path_buf()],
            options.image_fps,
        )?));
    }
    if is_char_device(&meta) {
        return open_webcam(path);
    }
    match options.decoder {
        VideoDecoder::OpenH264 => Ok(Box::new(Mp4Source::open(path)?)),
        VideoDecoder::Ffmpeg => open_ffmpeg(path, options),
        VideoDecoder::Auto => match Mp4Source::open(path) {
            Ok(source) => Ok(Box::new(source)),
            Err(native) => fall_back_to_ffmpeg(path, options, native),
        },
    }
}

/// After OpenH264's reader refused a file: FFmpeg gets a try when it is built in and the
/// refusal was about the format (another codec or container, fragmented MP4), not a missing
/// or unreadable file. If FFmpeg fails too, the more telling error is returned: FFmpeg's for
/// a codec only it could have read, ours otherwise.
fn fall_back_to_ffmpeg(
    path: &Path,
    options: &SourceOptions,
    native: VideoError,
) -> Result<Box<dyn FrameSource>, VideoError> {
    if !cfg!(feature = "ffmpeg") {
        // Say how another container could be read.
        return Err(match native {
            VideoError::NotMp4 { path, reason } => VideoError::NotMp4 {
                path,
                reason: format!(
                    "{reason} (other containers such as MKV need the ffmpeg feature: \
                     build with --features ffmpeg)"
                ),
            },
            other => other,
        });
    }
    if !matches!(
        native,
        VideoError::UnsupportedCodec { .. }
            | VideoError::NotMp4 { .. }
            | VideoError::Corrupt { .. }
    ) {
        return Err(native);
    }
    match open_ffmpeg(path, options) {
        Ok(source) => Ok(source),
        Err(ffmpeg) if matches!(native, VideoError::UnsupportedCodec { .. }) => Err(ffmpeg),
        Err(_) => Err(native),
    }
}

#[cfg(feature = "ffmpeg")]
fn open_ffmpeg(path: &Path, options: &SourceOptions) -> Result<Box<dyn FrameSource>, VideoError> {
    let config = crate::FfmpegConfig {
        threads: options.ffmpeg_threads,
    };
    Ok(Box::new(crate::FfmpegSource::open_with(path, config)?))
}

#[cfg(not(feature = "ffmpeg"))]
fn open_ffmpeg(path: &Path, _: &SourceOptions) -> Result<Box<dyn FrameSource>, VideoError> {
    Err(VideoError::FeatureDisabled {
        what: format!("decoding {} with FFmpeg", path.display()),
        feature: "ffmpeg",
    })
}

#[cfg(feature = "webcam")]
fn open_webcam(path: &Path) -> Result<Box<dyn FrameSource>, VideoError> {
    Ok(Box::new(crate::WebcamSource::open(
        path,
        &crate::WebcamConfig::default(),
    )?))
}

#[cfg(not(feature = "webcam"))]
fn open_webcam(path: &Path) -> Result<Box<dyn FrameSource>, VideoError> {
    Err(VideoError::FeatureDisabled {
        what: format!("reading the capture device {}", path.display()),
        feature: "webcam",
    })
}

#[cfg(unix)]
fn is_char_device(meta: &std::fs::Metadata) -> bool {
    std::os::unix::fs::FileTypeExt::is_char_device(&meta.file_type())
}

#[cfg(not(unix))]
fn is_char_device(_: &std::fs::Metadata) -> bool {
    false
}
