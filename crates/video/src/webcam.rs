//! V4L2 capture devices (webcams, capture cards) on Linux as a stream of gray frames.
//!
//! Frames are taken from memory-mapped driver buffers: gray, YUYV/UYVY (luma bytes), NV12/NV21
//! and planar YUV 4:2:0 (the luma plane) are copied without decoding; MJPEG frames are decoded
//! with the `image` crate and converted with OpenCV's gray weights. Timestamps are the driver's
//! capture times, relative to the first frame.

use std::io;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use tagtrail_image::{GrayImage, RgbImage};
use v4l::buffer::Type;
use v4l::capability::Flags as CapFlags;
use v4l::io::mmap::Stream;
use v4l::io::traits::CaptureStream;
use v4l::video::Capture;
use v4l::{Device, FourCC};

use crate::{Frame, FrameSource, VideoError};

/// Pixel formats read, in order of preference when the device's current one is not among them.
const FORMATS: [&[u8; 4]; 7] = [
    b"YUYV", b"UYVY", b"GREY", b"NV12", b"NV21", b"YU12", b"MJPG",
];

/// What to ask the device for. It may pick the nearest it supports; [`WebcamSource::format`]
/// tells what it chose.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WebcamConfig {
    /// Frame size `(width, height)`; `None` keeps the device's current size.
    pub size: Option<(u32, u32)>,
    /// Frames per second; `None` keeps the device's current rate.
    pub fps: Option<u32>,
    /// Driver buffers (more absorb stalls of the consumer, each costs one frame of memory).
    pub buffers: u32,
    /// How long to wait for a frame before reporting the device as stalled.
    pub timeout: Duration,
}

impl Default for WebcamConfig {
    fn default() -> Self {
        WebcamConfig {
            size: None,
            fps: None,
            buffers: 4,
            timeout: Duration::from_secs(5),
        }
    }
}

/// Frames from a V4L2 capture device such as `/dev/video0` (the `webcam` feature).
///
/// Endless: it yields frames until the device fails (then one error) or the caller stops.
pub struct WebcamSource {
    device: PathBuf,
    stream: Stream<'static>,
    width: usize,
    height: usize,
    stride: usize,
    fourcc: [u8; 4],
    first: Option<f64>,
    started: Instant,
    delivered: u64,
    failed: bool,
}

impl std::fmt::Debug for WebcamSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WebcamSource")
            .field("device", &self.device)
            .field("size", &(self.width, self.height))
            .field("format", &String::from_utf8_lossy(&self.fourcc))
            .finish_non_exhaustive()
    }
}

impl WebcamSource {
    /// Opens `/dev/video{index}`.
    pub fn open_index(index: usize, config: &WebcamConfig) -> Result<Self, VideoError> {
        Self::open(Path::new(&format!("/dev/video{index}")), config)
    }

    /// Opens a capture device and starts streaming. Fails with a message naming the device if
    /// it is missing, not a V4L2 capture device, or offers no pixel format read here.
    pub fn open(device: &Path, config: &WebcamConfig) -> Result<Self, VideoError> {
        let fail = |what: &str, e: io::Error| VideoError::Webcam {
            device: device.to_path_buf(),
            message: format!("{what}: {e}"),
        };
        if !device.exists() {
            return Err(VideoError::NotFound {
                path: device.to_path_buf(),
            });
        }
        let dev = Device::with_path(device).map_err(|e| fail("cannot open", e))?;
        let caps = dev
            .query_caps()
            .map_err(|e| fail("not a V4L2 device (VIDIOC_QUERYCAP failed)", e))?;
        if !caps.capabilities.contains(CapFlags::VIDEO_CAPTURE) {
            return Err(VideoError::Webcam {
                device: device.to_path_buf(),
                message: format!("'{}' is not a video capture device", caps.card),
            });
        }
        let format = negotiate(&dev, config).map_err(|e| fail("cannot set the format", e))?;
        let Some(fourcc) = format else {
            let offered = dev
                .enum_formats()
                .map(|f| f.iter().map(|d| d.fourcc.to_string()).collect::<Vec<_>>())
                .unwrap_or_default();
            return Err(VideoError::Webcam {
                device: device.to_path_buf(),
                message: format!(
                    "offers none of the pixel formats read here ({}); it offers {}",
                    FORMATS
                        .map(|f| String::from_utf8_lossy(f).into_owned())
                        .join(", "),
                    offered.join(", ")
                ),
            });
        };
        if let Some(fps) = config.fps {
            dev.set_params(&v4l::video::capture::Parameters::with_fps(fps))
                .map_err(|e| fail("cannot set the frame rate", e))?;
        }
        let current = dev
            .format()
            .map_err(|e| fail("cannot read the format", e))?;
        let mut stream = Stream::with_buffers(&dev, Type::VideoCapture, config.buffers.max(1))
            .map_err(|e| fail("cannot map the capture buffers", e))?;
        stream.set_timeout(config.timeout);
        Ok(WebcamSource {
            device: device.to_path_buf(),
            stream,
            width: current.width as usize,
            height: current.height as usize,
            stride: current.stride as usize,
            fourcc,
            first: None,
            started: Instant::now(),
            delivered: 0,
            failed: false,
        })
    }

    /// The pixel format the device delivers, e.g. `YUYV`.
    pub fn format(&self) -> String {
        String::from_utf8_lossy(&self.fourcc).into_owned()
    }

    fn read(&mut self) -> Result<Frame, VideoError> {
        let (data, meta) =
            CaptureStream::next(&mut self.stream).map_err(|e| VideoError::Webcam {
                device: self.device.clone(),
                message: format!("capture failed at frame {}: {e}", self.delivered),
            })?;
        let used = (meta.bytesused as usize).min(data.len());
        let image = to_gray(
            &self.fourcc,
            &data[..used],
            self.width,
            self.height,
            self.stride,
        )
        .map_err(|message| VideoError::Webcam {
            device: self.device.clone(),
            message: format!("frame {}: {message}", self.delivered),
        })?;
        // Drivers stamp buffers with CLOCK_MONOTONIC; some leave it zero, then our clock is used.
        let stamp = meta.timestamp.sec as f64 + meta.timestamp.usec as f64 * 1e-6;
        let now = if stamp > 0.0 {
            stamp
        } else {
            self.started.elapsed().as_secs_f64()
        };
        let first = *self.first.get_or_insert(now);
        let frame = Frame {
            index: self.delivered,
            pts_seconds: now - first,
            image,
        };
        self.delivered += 1;
        Ok(frame)
    }
}

/// Chooses a pixel format: the current one if it is read here, else the first of [`FORMATS`]
/// the device accepts (at the requested size). `None` if it accepts none.
fn negotiate(dev: &Device, config: &WebcamConfig) -> io::Result<Option<[u8; 4]>> {
    let mut format = dev.format()?;
    if let Some((w, h)) = config.size {
        format.width = w;
        format.height = h;
    }
    let mut wanted: Vec<[u8; 4]> = vec![format.fourcc.repr];
    wanted.extend(FORMATS.iter().map(|f| **f));
    for code in wanted {
        if !FORMATS.contains(&&code) {
            continue;
        }
        format.fourcc = FourCC::new(&code);
        let got = dev.set_format(&format)?;
        if got.fourcc.repr == code {
            return Ok(Some(code));
        }
    }
    Ok(None)
}

/// One captured buffer to a gray image. Pure, so every format is unit-tested without a device.
pub(crate) fn to_gray(
    fourcc: &[u8; 4],
    data: &[u8],
    width: usize,
    height: usize,
    stride: usize,
) -> Result<GrayImage, String> {
    let (step, offset, min_stride) = match fourcc {
        b"GREY" | b"NV12" | b"NV21" | b"YU12" => (1, 0, width),
        b"YUYV" => (2, 0, 2 * width),
        b"UYVY" => (2, 1, 2 * width),
        b"MJPG" => return jpeg_to_gray(data, width, height),
        other => {
            return Err(format!(
                "pixel format {} is not read",
                String::from_utf8_lossy(other)
            ));
        }
    };
    let stride = stride.max(min_stride);
    if width == 0 || height == 0 || data.len() < (height - 1) * stride + min_stride {
        return Err(format!(
            "buffer of {} bytes is too small for {width}x{height} {}",
            data.len(),
            String::from_utf8_lossy(fourcc)
        ));
    }
    let mut out = Vec::with_capacity(width * height);
    for row in data.chunks(stride).take(height) {
        out.extend(row[offset..min_stride].iter().step_by(step));
    }
    GrayImage::from_vec(width, height, out).map_err(|e| e.to_string())
}

/// Decodes an MJPEG frame and converts it to gray with OpenCV's weights.
fn jpeg_to_gray(data: &[u8], width: usize, height: usize) -> Result<GrayImage, String> {
    let img = image::load_from_memory_with_format(data, image::ImageFormat::Jpeg)
        .map_err(|e| format!("MJPEG frame does not decode: {e}"))?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    if (w, h) != (width, height) {
        return Err(format!(
            "MJPEG frame is {w}x{h}, the device said {width}x{height}"
        ));
    }
    let gray = match img {
        image::DynamicImage::ImageLuma8(g) => GrayImage::from_vec(w, h, g.into_raw()),
        other => RgbImage::from_vec(w, h, other.into_rgb8().into_raw()).map(|c| c.to_gray()),
    };
    gray.map_err(|e| e.to_string())
}

impl Iterator for WebcamSource {
    type Item = Result<Frame, VideoError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        let item = self.read();
        self.failed = item.is_err();
        Some(item)
    }
}

impl FrameSource for WebcamSource {
    /// A live device has no length.
    fn frame_count(&self) -> Option<u64> {
        None
    }

    fn dimensions(&self) -> Option<(usize, usize)> {
        Some((self.width, self.height))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn luma_of_packed_and_planar_formats() {
        // 2x2 YUYV with a padded stride of 6 bytes: Y0 U Y1 V | pad pad.
        let yuyv = [10, 1, 20, 2, 0, 0, 30, 3, 40, 4, 0, 0];
        assert_eq!(
            to_gray(b"YUYV", &yuyv, 2, 2, 6).unwrap().as_bytes(),
            &[10, 20, 30, 40]
        );
        let uyvy = [1, 10, 2, 20, 3, 30, 4, 40];
        assert_eq!(
            to_gray(b"UYVY", &uyvy, 2, 2, 4).unwrap().as_bytes(),
            &[10, 20, 30, 40]
        );
        // NV12: the luma plane comes first; chroma after it is ignored.
        let nv12 = [5, 6, 7, 8, 128, 128];
        assert_eq!(
            to_gray(b"NV12", &nv12, 2, 2, 2).unwrap().as_bytes(),
            &[5, 6, 7, 8]
        );
        // A stride of 0 (some drivers) means tightly packed.
        assert_eq!(
            to_gray(b"GREY", &[1, 2, 3, 4], 2, 2, 0).unwrap().as_bytes(),
            &[1, 2, 3, 4]
        );
    }

    #[test]
    fn short_buffers_and_unknown_formats_are_errors() {
        let err = to_gray(b"YUYV", &[0; 6], 2, 2, 4).unwrap_err();
        assert!(err.contains("too small"), "{err}");
        let err = to_gray(b"H264", &[0; 64], 2, 2, 4).unwrap_err();
        assert!(err.contains("H264"), "{err}");
        let err = to_gray(b"MJPG", &[0xff, 0xd8, 0], 2, 2, 0).unwrap_err();
        assert!(err.contains("MJPEG"), "{err}");
    }

    #[test]
    fn mjpeg_frames_decode_to_opencv_gray() {
        let mut rgb = image::RgbImage::new(16, 8);
        for p in rgb.pixels_mut() {
            *p = image::Rgb([200, 100, 50]);
        }
        let mut jpeg = Vec::new();
        image::DynamicImage::ImageRgb8(rgb)
            .write_to(
                &mut std::io::Cursor::new(&mut jpeg),
                image::ImageFormat::Jpeg,
            )
            .unwrap();
        let gray = to_gray(b"MJPG", &jpeg, 16, 8, 0).unwrap();
        // 0.299 * 200 + 0.587 * 100 + 0.114 * 50 = 124.2, within JPEG's rounding.
        assert!(
            gray.as_bytes().iter().all(|&g| g.abs_diff(124) <= 3),
            "{:?}",
            gray.as_bytes()
        );
        let err = to_gray(b"MJPG", &jpeg, 32, 8, 0).unwrap_err();
        assert!(err.contains("16x8"), "{err}");
    }
}
