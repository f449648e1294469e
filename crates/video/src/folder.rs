//! Image sequences: an explicit list of PNG/JPEG files, or every such file of a directory in
//! natural order. Each image is decoded only when its frame is requested.

use std::path::{Path, PathBuf};

use tagtrail_image::{GrayImage, RgbImage};

use crate::natural::natural_cmp;
use crate::{Frame, FrameSource, VideoError};

/// Highest frame rate accepted for image sequences and the writer; beyond it the rate is
/// almost certainly a unit mistake (milliseconds for seconds).
pub(crate) const MAX_FPS: f64 = 1000.0;

/// File extensions read as images, compared case-insensitively.
const IMAGE_EXTENSIONS: [&str; 3] = ["png", "jpg", "jpeg"];

pub(crate) fn is_image_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| IMAGE_EXTENSIONS.iter().any(|x| e.eq_ignore_ascii_case(x)))
}

pub(crate) fn check_fps(fps: f64) -> Result<(), VideoError> {
    if fps.is_finite() && fps > 0.0 && fps <= MAX_FPS {
        Ok(())
    } else {
        Err(VideoError::InvalidFps { fps, max: MAX_FPS })
    }
}

/// Frames from explicit image paths, in the order given; frame `i` has `pts = i / fps`.
///
/// All images must have the size of the first one.
#[derive(Debug)]
pub struct ImageList {
    paths: Vec<PathBuf>,
    fps: f64,
    next: usize,
    size: Option<(usize, usize)>,
    failed: bool,
}

impl ImageList {
    /// A sequence over `paths` at `fps` frames per second. The files are opened lazily, so a
    /// missing file is reported when its frame is reached.
    pub fn new(paths: Vec<PathBuf>, fps: f64) -> Result<Self, VideoError> {
        check_fps(fps)?;
        Ok(ImageList {
            paths,
            fps,
            next: 0,
            size: None,
            failed: false,
        })
    }

    /// The files, in frame order.
    pub fn paths(&self) -> &[PathBuf] {
        &self.paths
    }

    fn load(&mut self, i: usize) -> Result<Frame, VideoError> {
        let path = &self.paths[i];
        let image = load_gray(path)?;
        let got = (image.width(), image.height());
        match self.size {
            None => self.size = Some(got),
            Some(want) if want != got => {
                return Err(VideoError::FrameSize {
                    path: path.clone(),
                    frame: i as u64,
                    width: got.0,
                    height: got.1,
                    expected_width: want.0,
                    expected_height: want.1,
                });
            }
            Some(_) => {}
        }
        Ok(Frame {
            index: i as u64,
            pts_seconds: i as f64 / self.fps,
            image,
        })
    }
}

impl Iterator for ImageList {
    type Item = Result<Frame, VideoError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.next >= self.paths.len() {
            return None;
        }
        let i = self.next;
        self.next += 1;
        let frame = self.load(i);
        // A broken sequence ends at the first bad file, like a broken video.
        self.failed = frame.is_err();
        Some(frame)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = if self.failed {
            0
        } else {
            self.paths.len() - self.next
        };
        (0, Some(left))
    }
}

impl FrameSource for ImageList {
    fn frame_count(&self) -> Option<u64> {
        Some(self.paths.len() as u64)
    }

    fn dimensions(&self) -> Option<(usize, usize)> {
        self.size
    }
}

/// Every `.png`, `.jpg` and `.jpeg` file of one directory (not recursive), sorted naturally by
/// file name (`frame_2.png` before `frame_10.png`); frame `i` has `pts = i / fps`.
#[derive(Debug)]
pub struct ImageFolder {
    list: ImageList,
}

impl ImageFolder {
    /// Lists `dir` now; fails if it cannot be read or holds no image file.
    pub fn open(dir: &Path, fps: f64) -> Result<Self, VideoError> {
        check_fps(fps)?;
        let entries = std::fs::read_dir(dir).map_err(|e| VideoError::io(dir, e))?;
        let mut paths = Vec::new();
        for entry in entries {
            let entry = entry.map_err(|e| VideoError::io(dir, e))?;
            let path = entry.path();
            if is_image_path(&path) && path.is_file() {
                paths.push(path);
            }
        }
        if paths.is_empty() {
            return Err(VideoError::EmptyFolder {
                path: dir.to_path_buf(),
            });
        }
        paths.sort_by(|a, b| natural_cmp(&file_name(a), &file_name(b)));
        Ok(ImageFolder {
            list: ImageList::new(paths, fps)?,
        })
    }

    /// The files found, in frame order.
    pub fn paths(&self) -> &[PathBuf] {
        self.list.paths()
    }
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

impl Iterator for ImageFolder {
    type Item = Result<Frame, VideoError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.list.next()
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        self.list.size_hint()
    }
}

impl FrameSource for ImageFolder {
    fn frame_count(&self) -> Option<u64> {
        self.list.frame_count()
    }

    fn dimensions(&self) -> Option<(usize, usize)> {
        self.list.dimensions()
    }
}

/// Decodes PNG or JPEG (detected from the content) to gray. Colour images are converted with
/// OpenCV's weights ([`RgbImage::to_gray`]) so frames match `cv2.cvtColor(.., COLOR_BGR2GRAY)`.
fn load_gray(path: &Path) -> Result<GrayImage, VideoError> {
    let bytes = std::fs::read(path).map_err(|e| VideoError::io(path, e))?;
    let img = image::load_from_memory(&bytes).map_err(|e| VideoError::Image {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let wrap = |e: tagtrail_image::ImageError| VideoError::Image {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    match img {
        image::DynamicImage::ImageLuma8(gray) => {
            GrayImage::from_vec(w, h, gray.into_raw()).map_err(wrap)
        }
        other => Ok(RgbImage::from_vec(w, h, other.into_rgb8().into_raw())
            .map_err(wrap)?
            .to_gray()),
    }
}
