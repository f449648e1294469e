//! Searching where things should be: once a fixed camera's pose is settled, a frame need not be
//! searched whole. The robot marker is looked for around its predicted position and the motion
//! check reads a few arena markers in small windows around where the pose projects them; only
//! when either is missing is the whole frame searched. The hint a frame gets is the state after
//! a fixed number of earlier batches, so the result does not depend on thread timing.

use tagtrail_geometry::nalgebra::{Point2, Point3, Vector2};
use tagtrail_geometry::{CameraModel, Pose};
use tagtrail_image::GrayImage;

/// What the frames of a batch may assume.
#[derive(Debug, Clone, PartialEq)]
pub struct Hint {
    /// The settled camera pose, `T_camera_world`.
    pub t_camera_world: Pose,
    /// Arena markers to read: while the pool fills, every agreeing one (their corners go
    /// into the pool, so they are refined as a detection would be); once the pose is
    /// settled, a few spread over them that only check it.
    pub markers: Vec<usize>,
    /// The pool of the period is still filling.
    pub pooling: bool,
    /// The robot marker's last centre (world, metres), velocity (m/s) and time (s).
    pub robot: Option<(Point2<f64>, Vector2<f64>, f64)>,
}

/// Arena markers the motion check reads, over two frames.
pub const CHECK_MARKERS: usize = 8;

impl Hint {
    /// The arena markers frame `frame` re-reads. While the pool fills, all of them. Once the
    /// pose is settled, every other check marker, alternating between frames, so that a frame
    /// reads four (16 corners check a 6-DoF pose well; each marker read costs about as much
    /// as finding the robot) and every marker is read every second frame.
    pub fn markers_to_read(&self, frame: u64) -> Vec<usize> {
        let (first, step) = if !self.pooling && self.markers.len() >= 6 {
            ((frame % 2) as usize, 2)
        } else {
            (0, 1)
        };
        self.markers
            .iter()
            .copied()
            .skip(first)
            .step_by(step)
            .collect()
    }
}

/// Every `n`-th of `ids` so that at most `k` remain, spread over the list.
pub fn spread(ids: &[usize], k: usize) -> Vec<usize> {
    if ids.len() <= k {
        return ids.to_vec();
    }
    (0..k).map(|i| ids[i * ids.len() / k]).collect()
}

/// A window of the image: `(x0, y0, width, height)`, pixels.
pub type Window = (usize, usize, usize, usize);

/// The bounding box of `points` grown by `margin` pixels, clipped to the image; `None` when
/// nothing of it is inside or it is degenerate.
pub fn window(points: &[Point2<f64>], margin: f64, width: usize, height: usize) -> Option<Window> {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in points {
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    let x0 = (x0 - margin).floor().max(0.0) as usize;
    let y0 = (y0 - margin).floor().max(0.0) as usize;
    let x1 = ((x1 + margin).ceil() as usize).min(width);
    let y1 = ((y1 + margin).ceil() as usize).min(height);
    (x1 > x0 + 16 && y1 > y0 + 16).then(|| (x0, y0, x1 - x0, y1 - y0))
}

/// Copies a window out of the image.
pub fn crop(image: &GrayImage, (x0, y0, w, h): Window) -> GrayImage {
    let mut data = Vec::with_capacity(w * h);
    for y in y0..y0 + h {
        data.extend_from_slice(&image.row(y)[x0..x0 + w]);
    }
    GrayImage::from_vec(w, h, data).expect("the window lies inside the image")
}

/// Where the square of half-size `half` centred at `center` on the plane z = `height` appears.
pub fn project_square(
    camera: &CameraModel,
    t_camera_world: &Pose,
    center: Point2<f64>,
    half: f64,
    height: f64,
) -> Option<Vec<Point2<f64>>> {
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|(u, v)| {
            let p = Point3::new(center.x + u * half, center.y + v * half, height);
            camera.project(&(t_camera_world * p))
        })
        .collect()
}
