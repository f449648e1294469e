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

/// Opens a frame source by looking at the path: a directory becomes an [`ImageFolder`], a PNG or
/// JPEG file a one-frame [`ImageList`], anything else is opened as an MP4/MOV [`Mp4Source`].
/// `image_fps` sets the timestamps of image sequences; videos carry their own.
pub fn open_source(path: &Path, image_fps: f64) -> Result<Box<dyn FrameSource>, VideoError> {
    let meta = std::fs::metadata(path).map_err(|e| VideoError::io(path, e))?;
    if meta.is_dir() {
        return Ok(Box::new(ImageFolder::open(path, image_fps)?));
    }
    if crate::folder::is_image_path(path) {
        return Ok(Box::new(ImageList::new(
            vec![path.to_path_buf()],
            image_fps,
        )?));
    }
    Ok(Box::new(Mp4Source::open(path)?))
}
