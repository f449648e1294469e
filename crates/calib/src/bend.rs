//! How a lens bends straight lines near one pixel, to second order.
//!
//! A sub-pixel corner fit models the board's edges as straight lines across its window, but
//! under radial distortion they are arcs that bend towards the image centre: a line fitted to
//! an arc over a window of radius `r` sits `κr²/6` to its concave side, so every corner is
//! pulled inwards, more so far from the centre (−0.003 px at 500-650 px on the 20-view renders
//! of `tests/synthetic.rs`, a radial error the distortion coefficients absorb and extrapolate
//! into the image corners). With a camera estimate the fit can measure in coordinates where
//! those arcs are straight again: with `d` the pixel offset from the corner and `g` the
//! undistortion (pixel → ideal pixel),
//!
//! ```text
//! w = J⁻¹·(g(c + d) − g(c)) ≈ d + ½·[dᵀQ₀d, dᵀQ₁d],   J = ∂g/∂d at c,  Qₘ = Σₖ (J⁻¹)ₘₖ ∂²gₖ
//! ```
//!
//! is an affine image of the ideal pixels (so straight lines stay straight) that agrees with
//! the pixels to first order (so the blur and the window are still in pixel units).

use nalgebra::{Matrix2, Point2, Vector2};
use tagtrail_geometry::CameraModel;

/// The second-order term of the straightening map at one pixel (see the module note).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bend {
    /// `Qₘ` as (xx, xy, yy) for the two output components.
    q: [[f64; 3]; 2],
}

/// Finite-difference step, pixels: large enough that the Newton undistortion's 1e-13
/// tolerance is negligible against the second differences, small against the lens's scale.
const STEP: f64 = 4.0;

impl Bend {
    /// The bend of `camera`'s lens at pixel `at`, or `None` where its undistortion fails (off
    /// the invertible region) or the map is singular.
    pub fn of_lens(camera: &CameraModel, at: Point2<f64>) -> Option<Bend> {
        let g = |dx: f64, dy: f64| {
            camera
                .undistort_pixel(&Point2::new(at.x + dx, at.y + dy))
                .map(|p| p.coords)
        };
        let e = STEP;
        let (c, xp, xm, yp, ym) = (
            g(0.0, 0.0)?,
            g(e, 0.0)?,
            g(-e, 0.0)?,
            g(0.0, e)?,
            g(0.0, -e)?,
        );
        let (pp, pm, mp, mm) = (g(e, e)?, g(e, -e)?, g(-e, e)?, g(-e, -e)?);
        let j = Matrix2::from_columns(&[(xp - xm) / (2.0 * e), (yp - ym) / (2.0 * e)]);
        let ji = j.try_inverse()?;
        let hxx: Vector2<f64> = (xp - 2.0 * c + xm) / (e * e);
        let hyy: Vector2<f64> = (yp - 2.0 * c + ym) / (e * e);
        let hxy: Vector2<f64> = (pp - pm - mp + mm) / (4.0 * e * e);
        let (qxx, qxy, qyy) = (ji * hxx, ji * hxy, ji * hyy);
        let bend = Bend {
            q: [[qxx.x, qxy.x, qyy.x], [qxx.y, qxy.y, qyy.y]],
        };
        bend.q
            .iter()
            .flatten()
            .all(|v| v.is_finite())
            .then_some(bend)
    }

    /// The straightened offset `w` of the pixel offset `d`.
    #[inline]
    pub fn straighten(&self, d: Vector2<f64>) -> Vector2<f64> {
        let quad = |q: &[f64; 3]| q[0] * d.x * d.x + 2.0 * q[1] * d.x * d.y + q[2] * d.y * d.y;
        d + 0.5 * Vector2::new(quad(&self.q[0]), quad(&self.q[1]))
    }

    /// The pixel offset whose straightened offset is `w` (fixed-point iteration: the
    /// quadratic term is ~1e-4·|w|², so each step gains three or more digits at the offsets of
    /// a fitted corner, under a pixel).
    pub fn unstraighten(&self, w: Vector2<f64>) -> Vector2<f64> {
        let mut d = w;
        for _ in 0..8 {
            let next = w - (self.straighten(d) - d);
            let done = (next - d).norm() < 1e-15;
            d = next;
            if done {
                break;
            }
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tagtrail_geometry::Distortion;

    fn lens() -> CameraModel {
        CameraModel::new(
            1280,
            960,
            1000.0,
            1000.0,
            640.0,
            480.0,
            Distortion::brown_conrady(-0.18, 0.09, 0.0006, -0.0004, -0.02),
        )
        .unwrap()
    }

    /// The image of a straight world line through the pixel `at`: points of the ideal line
    /// through `g(at)` with direction `dir`, distorted back to pixels.
    fn arc(cam: &CameraModel, at: Point2<f64>, dir: Vector2<f64>, t: f64) -> Point2<f64> {
        let u = cam.undistort_pixel(&at).unwrap().coords + t * dir;
        let xn = cam.pixel_to_normalized(&Point2::from(u));
        cam.normalized_to_pixel(&cam.distort(&xn))
    }

    #[test]
    fn straightens_the_image_of_a_line_near_the_image_corner() {
        let cam = lens();
        let at = Point2::new(1150.0, 860.0);
        let bend = Bend::of_lens(&cam, at).unwrap();
        let dir = Vector2::new(0.6, -0.8);
        // Points of the arc 20 px either side, and its midpoint, straightened.
        let pts: Vec<Vector2<f64>> = [-20.0, 0.0, 20.0]
            .iter()
            .map(|&t| arc(&cam, at, dir, t) - at)
            .collect();
        let sag = |p: &[Vector2<f64>]| {
            let chord = (p[2] - p[0]).normalize();
            let off = p[1] - p[0];
            (off.x * chord.y - off.y * chord.x).abs()
        };
        let raw = sag(&pts);
        let straight: Vec<_> = pts.iter().map(|d| bend.straighten(*d)).collect();
        assert!(raw > 0.02, "the arc bends by {raw} px");
        assert!(sag(&straight) < 0.02 * raw, "{} of {raw}", sag(&straight));
    }

    #[test]
    fn unstraighten_inverts_and_a_pinhole_does_not_bend() {
        let cam = lens();
        let bend = Bend::of_lens(&cam, Point2::new(100.0, 80.0)).unwrap();
        let d = Vector2::new(3.0, -2.0);
        assert!((bend.unstraighten(bend.straighten(d)) - d).norm() < 1e-12);
        let pinhole =
            CameraModel::new(1280, 960, 1000.0, 1000.0, 640.0, 480.0, Distortion::None).unwrap();
        let flat = Bend::of_lens(&pinhole, Point2::new(100.0, 80.0)).unwrap();
        assert!((flat.straighten(d) - d).norm() < 1e-9);
    }
}
