//! IPPE: Infinitesimal Plane-based Pose Estimation (T. Collins and A. Bartoli, "Infinitesimal
//! Plane-Based Pose Estimation", IJCV 2014).
//!
//! A plane seen through a homography `H` (plane coordinates → normalised image coordinates)
//! has, to first order around one plane point, exactly two rotations that explain the local
//! affine part `J` of `H`: the true one and its reflection about the line of sight. Both are
//! returned, because for a small or distant square the two are nearly equally good and only
//! the reprojection error (after refinement) can tell them apart.
//!
//! With the plane origin at the point where `J` is taken (the centroid here), `v = H(0)` its
//! image, `Rv` the rotation taking the optical axis to the ray through `v`, and
//! `B = ([I | −v] Rv)[:, :2]`, the 2x2 block `A = B⁻¹ J` equals `γ R̃` with `R̃` the upper
//! block of the rotation in the rotated frame and `γ` its largest singular value. The third
//! row of `R̃`'s first two columns follows from orthonormality up to one sign: that sign is
//! the two-fold ambiguity.

use tagtrail_geometry::nalgebra::{
    Matrix2, Matrix3, Point2, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3,
};
use tagtrail_geometry::{Homography, Pose};

use crate::PoseError;

/// The two rotations IPPE gives for homography `h` (plane origin = the Jacobian point).
pub fn ippe_rotations(h: &Matrix3<f64>) -> Result<[Matrix3<f64>; 2], PoseError> {
    let degenerate = |reason| Err(PoseError::Degenerate { reason });
    if h[(2, 2)].abs() < 1e-300 || !h.iter().all(|v| v.is_finite()) {
        return degenerate("the homography maps the plane origin to infinity");
    }
    let h = h / h[(2, 2)];
    let (p, q) = (h[(0, 2)], h[(1, 2)]);
    let j = Matrix2::new(
        h[(0, 0)] - h[(2, 0)] * p,
        h[(0, 1)] - h[(2, 1)] * p,
        h[(1, 0)] - h[(2, 0)] * q,
        h[(1, 1)] - h[(2, 1)] * q,
    );
    let t = Vector3::new(p, q, 1.0).normalize();
    let rv = Rotation3::rotation_between(&Vector3::z(), &t)
        .map(|r| *r.matrix())
        .unwrap_or_else(Matrix3::identity);
    let b = Matrix2::new(
        rv[(0, 0)] - p * rv[(2, 0)],
        rv[(0, 1)] - p * rv[(2, 1)],
        rv[(1, 0)] - q * rv[(2, 0)],
        rv[(1, 1)] - q * rv[(2, 1)],
    );
    let Some(binv) = b.try_inverse() else {
        return degenerate("the plane origin is seen at 90° off axis");
    };
    let a = binv * j;
    let ata = a.transpose() * a;
    let tr = ata[(0, 0)] + ata[(1, 1)];
    let disc = ((ata[(0, 0)] - ata[(1, 1)]).powi(2) + 4.0 * ata[(0, 1)].powi(2)).sqrt();
    let gamma = (0.5 * (tr + disc)).sqrt();
    if !gamma.is_finite() || gamma < 1e-12 {
        return degenerate("the homography has no affine part (points coincide)");
    }
    let r = a / gamma;
    let b0 = (1.0 - r[(0, 0)].powi(2) - r[(1, 0)].powi(2))
        .max(0.0)
        .sqrt();
    let mut b1 = (1.0 - r[(0, 1)].powi(2) - r[(1, 1)].powi(2))
        .max(0.0)
        .sqrt();
    if -(r[(0, 0)] * r[(0, 1)] + r[(1, 0)] * r[(1, 1)]) < 0.0 {
        b1 = -b1;
    }
    let build = |s: f64| {
        let c1 = Vector3::new(r[(0, 0)], r[(1, 0)], s * b0);
        let c2 = Vector3::new(r[(0, 1)], r[(1, 1)], s * b1);
        let c3 = c1.cross(&c2);
        rv * Matrix3::from_columns(&[c1, c2, c3])
    };
    Ok([build(1.0), build(-1.0)])
}

/// Least-squares translation for a known rotation: each point gives two linear equations
/// `(R p + t) × (x, y, 1) = 0`.
pub fn translation_for_rotation(
    r: &Matrix3<f64>,
    plane: &[Point2<f64>],
    normalized: &[Point2<f64>],
) -> Option<Vector3<f64>> {
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for (p, x) in plane.iter().zip(normalized) {
        let rp = r * Vector3::new(p.x, p.y, 0.0);
        let rows = [
            (Vector3::new(1.0, 0.0, -x.x), x.x * rp.z - rp.x),
            (Vector3::new(0.0, 1.0, -x.y), x.y * rp.z - rp.y),
        ];
        for (a, b) in rows {
            ata += a * a.transpose();
            atb += a * b;
        }
    }
    ata.cholesky().map(|c| c.solve(&atb))
}

/// Orthonormalises a nearly-rotation matrix (closest rotation in Frobenius norm).
pub fn nearest_rotation(m: &Matrix3<f64>) -> Option<UnitQuaternion<f64>> {
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut r = u * vt;
    if r.determinant() < 0.0 {
        let mut u2 = u;
        u2.column_mut(2).neg_mut();
        r = u2 * vt;
    }
    Some(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(r),
    ))
}

/// Both IPPE poses of a plane: `T_camera_plane` for points `plane` (z = 0, any origin) seen at
/// the ideal normalised image points `normalized` (`X/Z, Y/Z`). Needs 4 or more points, no
/// three of them collinear when there are exactly 4.
pub fn planar_poses(
    plane: &[Point2<f64>],
    normalized: &[Point2<f64>],
) -> Result<[Pose; 2], PoseError> {
    let n = plane.len();
    if n < 4 {
        return Err(PoseError::TooFewPoints {
            method: "planar pose (IPPE)",
            needed: 4,
            got: n,
        });
    }
    let mean = plane.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / n as f64;
    let centred: Vec<Point2<f64>> = plane.iter().map(|p| p - mean).collect();
    let h = if n == 4 {
        let s = [centred[0], centred[1], centred[2], centred[3]];
        let d = [normalized[0], normalized[1], normalized[2], normalized[3]];
        Homography::from_4_points(&s, &d)
    } else {
        Homography::estimate(&centred, normalized)
    }
    .map_err(|_| PoseError::Degenerate {
        reason: "the plane points are collinear",
    })?;
    let rotations = ippe_rotations(&h.0)?;
    let mut out = [Pose::identity(); 2];
    for (slot, r) in out.iter_mut().zip(rotations) {
        let t =
            translation_for_rotation(&r, &centred, normalized).ok_or(PoseError::Degenerate {
                reason: "translation is not determined",
            })?;
        let q = nearest_rotation(&r).ok_or(PoseError::Degenerate {
            reason: "IPPE rotation is not finite",
        })?;
        // Back from the centred plane frame: R (p − m) + t = R p + (t − R m).
        let t = t - q * Vector3::new(mean.x, mean.y, 0.0);
        *slot = Pose::from_parts(Translation3::from(t), q);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tagtrail_geometry::nalgebra::Point3;
    use tagtrail_geometry::pose::from_rvec_tvec;

    #[test]
    fn one_of_the_two_poses_is_exact() {
        let plane = [
            Point2::new(-0.05, 0.05),
            Point2::new(0.05, 0.05),
            Point2::new(0.05, -0.05),
            Point2::new(-0.05, -0.05),
            Point2::new(0.01, 0.03),
        ];
        for (rvec, tvec) in [
            (Vector3::new(2.9, 0.3, -0.2), Vector3::new(0.1, -0.05, 0.8)),
            (Vector3::new(0.4, -0.5, 0.1), Vector3::new(-0.2, 0.1, 1.5)),
            (Vector3::new(3.1, 0.0, 0.0), Vector3::new(0.0, 0.0, 0.5)),
        ] {
            let truth = from_rvec_tvec(&rvec, &tvec);
            let normalized: Vec<Point2<f64>> = plane
                .iter()
                .map(|p| {
                    let c = truth * Point3::new(p.x, p.y, 0.0);
                    Point2::new(c.x / c.z, c.y / c.z)
                })
                .collect();
            for pts in [&plane[..4], &plane[..]] {
                let poses = planar_poses(pts, &normalized[..pts.len()]).unwrap();
                let best = poses
                    .iter()
                    .map(|p| (p.translation.vector - truth.translation.vector).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(best < 1e-9, "translation error {best}");
            }
        }
    }

    #[test]
    fn collinear_points_are_degenerate() {
        let plane: Vec<Point2<f64>> = (0..5).map(|i| Point2::new(i as f64, 0.0)).collect();
        let img: Vec<Point2<f64>> = (0..5).map(|i| Point2::new(i as f64 * 0.1, 0.2)).collect();
        assert!(matches!(
            planar_poses(&plane, &img),
            Err(PoseError::Degenerate { .. })
        ));
    }
}
