//! Direct linear transform for a non-planar point set: the 3x4 matrix `[R | t]` (up to
//! scale) from six or more points, projected back onto a rotation. It is only a start; the
//! refinement in [`lm`](crate::lm) makes it exact. [`solve_pnp`](crate::solve_pnp) starts from
//! [`epnp`](crate::epnp) instead: four points suffice, and refined, the DLT start never reached
//! a lower minimum and on flattish noisy sets often a worse one (the pnp tests measure both).

use tagtrail_geometry::Pose;
use tagtrail_geometry::nalgebra::{DMatrix, Matrix3, Point2, Point3, Translation3, Vector3};

use crate::PoseError;
use crate::ippe::nearest_rotation;

/// `T_camera_object` from ≥ 6 non-coplanar points and their ideal normalised image points.
pub fn dlt_pose(object: &[Point3<f64>], normalized: &[Point2<f64>]) -> Result<Pose, PoseError> {
    let n = object.len();
    if n < 6 {
        return Err(PoseError::TooFewPoints {
            method: "non-planar pose (DLT)",
            needed: 6,
            got: n,
        });
    }
    // Centre and scale the object points so the system is well conditioned.
    let c = object.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n as f64;
    let s = (object.iter().map(|p| (p.coords - c).norm()).sum::<f64>() / n as f64).max(1e-300);
    let mut a = DMatrix::<f64>::zeros(2 * n, 12);
    for (i, (p, x)) in object.iter().zip(normalized).enumerate() {
        let q = (p.coords - c) / s;
        let row = [q.x, q.y, q.z, 1.0];
        for k in 0..4 {
            a[(2 * i, k)] = row[k];
            a[(2 * i, 8 + k)] = -x.x * row[k];
            a[(2 * i + 1, 4 + k)] = row[k];
            a[(2 * i + 1, 8 + k)] = -x.y * row[k];
        }
    }
    let ata = a.transpose() * &a;
    let eig = ata.symmetric_eigen();
    let imin = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))
        .map(|(i, _)| i)
        .ok_or(PoseError::Degenerate {
            reason: "empty DLT system",
        })?;
    let v = eig.eigenvectors.column(imin);
    let mut m = Matrix3::new(v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10]);
    let mut t = Vector3::new(v[3], v[7], v[11]);
    // Sign: the points must lie in front of the camera (positive depth of the centroid).
    if t.z < 0.0 {
        m = -m;
        t = -t;
    }
    let scale = m.svd(false, false).singular_values.mean();
    if !(scale.is_finite() && scale > 1e-300) {
        return Err(PoseError::Degenerate {
            reason: "the DLT system has no unique solution (coplanar or too few points)",
        });
    }
    let q = nearest_rotation(&(m / scale)).ok_or(PoseError::Degenerate {
        reason: "DLT rotation is not finite",
    })?;
    // p_c = R (p − c)/s · s + t/scale ... in object units: R p + (t·s/scale − R c).
    let t = t * s / scale - q * c;
    Ok(Pose::from_parts(Translation3::from(t), q))
}
