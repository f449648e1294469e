//! An annotated picture of a frame: arena markers the pose rests on (green) or rejected
//! (red), the robot marker and heading (orange), the arena axes at the origin, and the trail.

use tagtrail_geometry::nalgebra::{Point2, Point3};
use tagtrail_geometry::{CameraModel, Pose};
use tagtrail_image::{GrayImage, RgbImage, draw};

use crate::{ArenaMap, FrameObservation, FrameRecord};

const GREEN: [u8; 3] = [40, 220, 60];
const RED: [u8; 3] = [230, 40, 40];
const ORANGE: [u8; 3] = [255, 150, 0];
const BLUE: [u8; 3] = [40, 120, 255];
const YELLOW: [u8; 3] = [250, 230, 40];

fn quad(img: &mut RgbImage, c: &[Point2<f64>; 4], color: [u8; 3]) {
    for k in 0..4 {
        let (a, b) = (c[k], c[(k + 1) % 4]);
        draw::line(img, (a.x, a.y), (b.x, b.y), 2.0, color);
    }
}

fn project(camera: &CameraModel, pose: &Pose, p: &Point3<f64>) -> Option<(f64, f64)> {
    camera.project(&(pose * p)).map(|q| (q.x, q.y))
}

/// Draws one frame. `trail` holds earlier robot positions (world, at the marker height).
pub fn draw_frame(
    image: &GrayImage,
    camera: &CameraModel,
    map: &ArenaMap,
    obs: &FrameObservation,
    record: &FrameRecord,
    trail: &[Point3<f64>],
) -> RgbImage {
    let mut img = image.to_rgb();
    let pose = obs.pose.as_ref();
    for s in &obs.arena {
        let used = pose.is_some_and(|p| p.inliers.contains(&s.id));
        quad(&mut img, &s.corners, if used { GREEN } else { RED });
    }
    if let Some(p) = pose {
        let t = &p.t_camera_world;
        let o = Point3::origin();
        let axes = [
            (Point3::new(0.3, 0.0, 0.0), RED),
            (Point3::new(0.0, 0.3, 0.0), GREEN),
            (Point3::new(0.0, 0.0, 0.3), BLUE),
        ];
        if let Some(qo) = project(camera, t, &o) {
            for (end, color) in axes {
                if let Some(qe) = project(camera, t, &end) {
                    draw::line(&mut img, qo, qe, 3.0, color);
                }
            }
        }
        let mut prev: Option<(f64, f64)> = None;
        for w in trail {
            let q = project(camera, t, w);
            if let (Some(a), Some(b)) = (prev, q) {
                draw::line(&mut img, a, b, 2.0, YELLOW);
            }
            prev = q;
        }
        if let (Some(e), Some(_)) = (record.raw, obs.robot) {
            let h = map.robot.height;
            let base = Point3::new(e.x, e.y, h);
            let tip = Point3::new(e.x + 0.1 * e.heading.cos(), e.y + 0.1 * e.heading.sin(), h);
            if let (Some(a), Some(b)) = (project(camera, t, &base), project(camera, t, &tip)) {
                draw::line(&mut img, a, b, 3.0, ORANGE);
                draw::dot(&mut img, a, 4.0, ORANGE);
            }
        }
    }
    if let Some(c) = &obs.robot {
        quad(&mut img, c, ORANGE);
    }
    let label = format!("frame {}  {}", record.frame, record.status.as_str());
    draw::text(&mut img, 10.0, 10.0, 3, &label, YELLOW);
    img
}
