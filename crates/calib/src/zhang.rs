//! The starting camera: Zhang's closed form (Z. Zhang, "A flexible new technique for camera
//! calibration", PAMI 2000) from one plane homography per view, with zero skew imposed, and
//! no distortion.
//!
//! Each homography `H = [h1 h2 h3]` of a plane gives two linear constraints on the image of
//! the absolute conic `B = K⁻ᵀK⁻¹`: `h1ᵀBh2 = 0` and `h1ᵀBh1 = h2ᵀBh2`. With zero skew `B` has
//! five unknowns up to scale, so two views in general position suffice. When the closed form
//! is not usable (the principal point is fixed, `B` is not positive definite or puts the
//! principal point off the image), the principal point is put at the image centre and only
//! `1/fx²`, `1/fy²` are solved from the same constraints (what OpenCV's
//! `initIntrinsicParams2D` does).

use nalgebra::{DMatrix, Matrix3, Point2, Vector3};
use tagtrail_geometry::{CameraModel, Homography};

use crate::CalibError;
use crate::model::IntrinsicLayout;
use crate::observation::View;

/// The plane-to-pixel homography of each view (object `x, y` → pixels).
pub fn view_homographies(views: &[View]) -> Result<Vec<Matrix3<f64>>, CalibError> {
    views
        .iter()
        .map(|v| {
            let src: Vec<Point2<f64>> = v
                .points
                .iter()
                .map(|c| Point2::new(c.object.x, c.object.y))
                .collect();
            let dst: Vec<Point2<f64>> = v.points.iter().map(|c| c.image).collect();
            Homography::estimate(&src, &dst)
                .map(|h| h.0)
                .map_err(|e| CalibError::BadView {
                    view: v.name.clone(),
                    reason: format!("no homography from the target to the image ({e})"),
                })
        })
        .collect()
}

/// Zhang's constraint row `v_ij` over `b = (B11, B22, B13, B23, B33)` (B12 = 0).
fn v_row(h: &Matrix3<f64>, i: usize, j: usize) -> [f64; 5] {
    let (hi, hj) = (h.column(i), h.column(j));
    [
        hi[0] * hj[0],
        hi[1] * hj[1],
        hi[2] * hj[0] + hi[0] * hj[2],
        hi[2] * hj[1] + hi[1] * hj[2],
        hi[2] * hj[2],
    ]
}

/// Zhang's closed form with zero skew; `None` when the result is not a camera.
fn closed_form(hs: &[Matrix3<f64>], width: u32, height: u32) -> Option<(f64, f64, f64, f64)> {
    if hs.len() < 2 {
        return None;
    }
    let mut a = DMatrix::<f64>::zeros(2 * hs.len(), 5);
    for (k, h) in hs.iter().enumerate() {
        // Scale each homography to unit norm so every view weighs the same.
        let h = h / h.norm();
        let v12 = v_row(&h, 0, 1);
        let v11 = v_row(&h, 0, 0);
        let v22 = v_row(&h, 1, 1);
        for c in 0..5 {
            a[(2 * k, c)] = v12[c];
            a[(2 * k + 1, c)] = v11[c] - v22[c];
        }
    }
    let svd = a.svd(false, true);
    let vt = svd.v_t?;
    let (imin, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))?;
    let mut b: Vec<f64> = vt.row(imin).iter().copied().collect();
    if b[0] < 0.0 {
        b.iter_mut().for_each(|x| *x = -*x);
    }
    let (b11, b22, b13, b23, b33) = (b[0], b[1], b[2], b[3], b[4]);
    if b11 <= 0.0 || b22 <= 0.0 {
        return None;
    }
    let v0 = -b23 / b22;
    let lambda = b33 - b13 * b13 / b11 + v0 * b23;
    if lambda <= 0.0 {
        return None;
    }
    let fx = (lambda / b11).sqrt();
    let fy = (lambda / b22).sqrt();
    let u0 = -b13 * fx * fx / lambda;
    let (w, h) = (width as f64, height as f64);
    let sane = fx.is_finite()
        && fy.is_finite()
        && (0.2..5.0).contains(&(fx / fy))
        && (0.0..w).contains(&u0)
        && (0.0..h).contains(&v0);
    sane.then_some((fx, fy, u0, v0))
}

/// Focal lengths with the principal point fixed at `(cx, cy)`.
fn focal_only(hs: &[Matrix3<f64>], cx: f64, cy: f64) -> Option<(f64, f64)> {
    let t = Matrix3::new(1.0, 0.0, -cx, 0.0, 1.0, -cy, 0.0, 0.0, 1.0);
    let mut a = DMatrix::<f64>::zeros(2 * hs.len(), 2);
    let mut rhs = nalgebra::DVector::<f64>::zeros(2 * hs.len());
    for (k, h) in hs.iter().enumerate() {
        let hc = t * h;
        let h1: Vector3<f64> = hc.column(0).into_owned();
        let h2: Vector3<f64> = hc.column(1).into_owned();
        let (p, q) = (h1.normalize(), h2.normalize());
        let (d1, d2) = (((h1 + h2) * 0.5).normalize(), ((h1 - h2) * 0.5).normalize());
        a[(2 * k, 0)] = p.x * q.x;
        a[(2 * k, 1)] = p.y * q.y;
        rhs[2 * k] = -p.z * q.z;
        a[(2 * k + 1, 0)] = d1.x * d2.x;
        a[(2 * k + 1, 1)] = d1.y * d2.y;
        rhs[2 * k + 1] = -d1.z * d2.z;
    }
    let f = a.svd(true, true).solve(&rhs, 1e-12).ok()?;
    let fx = (1.0 / f[0].abs()).sqrt();
    let fy = (1.0 / f[1].abs()).sqrt();
    (fx.is_finite() && fy.is_finite() && fx > 0.0 && fy > 0.0).then_some((fx, fy))
}

/// The starting cameras for `views` of a `width × height` image, without distortion: the
/// centred-principal-point start, then Zhang's closed form when it is usable and the
/// principal point is free.
pub fn initial_cameras(
    views: &[View],
    width: u32,
    height: u32,
    layout: &IntrinsicLayout,
) -> Result<Vec<CameraModel>, CalibError> {
    let hs = view_homographies(views)?;
    let centre = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
    let mut starts = vec![];
    if let Some((fx, fy)) = focal_only(&hs, centre.0, centre.1) {
        starts.push((fx, fy, centre.0, centre.1));
    }
    if !layout.flags.fix_principal_point
        && let Some(k) = closed_form(&hs, width, height)
    {
        starts.push(k);
    }
    let mut out = vec![];
    for (mut fx, mut fy, cx, cy) in starts {
        if layout.flags.fix_aspect_ratio {
            let a = layout.flags.aspect_ratio;
            let f = 0.5 * (fx / a + fy);
            fy = f;
            fx = a * f;
        }
        if let Ok(c) = CameraModel::new(width, height, fx, fy, cx, cy, layout.zero_distortion()) {
            out.push(c);
        }
    }
    if out.is_empty() {
        return Err(CalibError::Degenerate {
            reason: "the board homographies do not determine a focal length (are all views fronto-parallel?)".into(),
        });
    }
    Ok(out)
}
