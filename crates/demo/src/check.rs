//! The self-check: each stage's output against the renderer's exact truth.

use nalgebra::Point2;
use serde::Serialize;
use tagtrail_geometry::CameraModel;

use crate::RobotPose;

/// A calibrated camera against the true one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CameraError {
    /// Relative focal-length errors, (estimate - truth) / truth.
    pub fx_rel: f64,
    /// As `fx_rel` for fy.
    pub fy_rel: f64,
    /// Principal point errors, pixels.
    pub cx_px: f64,
    /// As `cx_px` for cy.
    pub cy_px: f64,
    /// Largest distance, over a grid covering the image, between where the true camera and
    /// the estimate put the same ray: the whole model's error, pixels.
    pub max_model_px: f64,
    /// Mean of the same, pixels.
    pub mean_model_px: f64,
}

/// Compares `est` with `truth` (same image size).
pub fn camera_error(truth: &CameraModel, est: &CameraModel) -> CameraError {
    let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    let steps = 16;
    for i in 0..=steps {
        for j in 0..=steps {
            let q = Point2::new(
                (truth.width as f64 - 1.0) * i as f64 / steps as f64,
                (truth.height as f64 - 1.0) * j as f64 / steps as f64,
            );
            let Some(ray) = truth.unproject(&q) else {
                continue;
            };
            let Some(p) = est.project(&nalgebra::Point3::from(ray)) else {
                continue;
            };
            let d = (p - q).norm();
            max = max.max(d);
            sum += d;
            n += 1;
        }
    }
    CameraError {
        fx_rel: est.fx / truth.fx - 1.0,
        fy_rel: est.fy / truth.fy - 1.0,
        cx_px: est.cx - truth.cx,
        cy_px: est.cy - truth.cy,
        max_model_px: max,
        mean_model_px: if n > 0 { sum / n as f64 } else { f64::NAN },
    }
}

/// A localised trace against the robot's truth, frame by frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceError {
    /// Frames in the video.
    pub frames: usize,
    /// Frames with a position.
    pub located: usize,
    /// Mean position error, metres.
    pub mean_m: f64,
    /// Largest position error, metres.
    pub max_m: f64,
    /// Mean absolute heading error, radians.
    pub heading_mean_rad: f64,
    /// Largest absolute heading error, radians.
    pub heading_max_rad: f64,
}

/// Compares the located frames `(frame, x, y, heading)` with the truth of the same frames.
pub fn trace_error(truth: &[RobotPose], located: &[(u64, f64, f64, f64)]) -> TraceError {
    let (mut sum, mut max, mut hsum, mut hmax, mut n) = (0.0, 0.0f64, 0.0, 0.0f64, 0usize);
    for &(frame, x, y, heading) in located {
        let Some(t) = truth.iter().find(|t| t.frame == frame) else {
            continue;
        };
        let d = (x - t.x).hypot(y - t.y);
        let dh = angle_diff(heading, t.heading).abs();
        sum += d;
        max = max.max(d);
        hsum += dh;
        hmax = hmax.max(dh);
        n += 1;
    }
    let mean = |s: f64| if n > 0 { s / n as f64 } else { f64::NAN };
    TraceError {
        frames: truth.len(),
        located: n,
        mean_m: mean(sum),
        max_m: if n > 0 { max } else { f64::NAN },
        heading_mean_rad: mean(hsum),
        heading_max_rad: if n > 0 { hmax } else { f64::NAN },
    }
}

/// `a - b` wrapped into (-π, π].
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tagtrail_geometry::Distortion;

    #[test]
    fn the_same_camera_has_no_error_and_a_shifted_one_does() {
        let c = CameraModel {
            width: 640,
            height: 480,
            fx: 500.0,
            fy: 500.0,
            cx: 319.5,
            cy: 239.5,
            distortion: Distortion::brown_conrady(0.1, -0.2, 0.0, 0.0, 0.05),
        };
        let e = camera_error(&c, &c);
        assert!(e.max_model_px < 1e-6 && e.fx_rel == 0.0, "{e:?}");
        let mut d = c;
        d.cx += 2.0;
        let e = camera_error(&c, &d);
        assert!(
            (e.max_model_px - 2.0).abs() < 1e-6 && (e.cx_px - 2.0).abs() < 1e-12,
            "{e:?}"
        );
    }

    #[test]
    fn trace_errors_match_frames_and_wrap_headings() {
        let truth: Vec<RobotPose> = (0..3)
            .map(|i| RobotPose {
                frame: i,
                t: i as f64,
                x: i as f64,
                y: 0.0,
                heading: std::f64::consts::PI - 0.01,
            })
            .collect();
        let located = [
            (0, 0.0, 0.003, -std::f64::consts::PI + 0.01),
            (2, 2.004, 0.0, std::f64::consts::PI - 0.01),
        ];
        let e = trace_error(&truth, &located);
        assert_eq!((e.frames, e.located), (3, 2));
        assert!((e.mean_m - 0.0035).abs() < 1e-12 && (e.max_m - 0.004).abs() < 1e-12);
        assert!((e.heading_max_rad - 0.02).abs() < 1e-9, "{e:?}");
    }
}
