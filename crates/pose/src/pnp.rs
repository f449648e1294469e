//! Pose of any point set: undistort the pixels, start from IPPE (coplanar points: both
//! solutions) or the DLT (3D points), refine each start with Levenberg-Marquardt on the pixel
//! error through the full lens model, keep the best.

use tagtrail_geometry::nalgebra::{
    Matrix3, Matrix6, Point2, Point3, Rotation3, Translation3, Vector3,
};
use tagtrail_geometry::{CameraModel, Pose};

use crate::PoseError;
use crate::dlt::dlt_pose;
use crate::ippe::planar_poses;
use crate::lm::{RefineConfig, refine_pose};
use crate::reprojection::{reprojection_errors, rms};

/// A refined pose with its residuals.
#[derive(Debug, Clone, PartialEq)]
pub struct PnpSolution {
    /// `T_camera_object`.
    pub t_camera_object: Pose,
    /// Reprojection error of each point, pixels.
    pub errors: Vec<f64>,
    /// RMS of `errors`, pixels.
    pub rms: f64,
    /// Refinement iterations.
    pub iterations: usize,
    /// Pose covariance `σ̂² (JᵀJ)⁻¹` over `(δω, δt)` (left rotation perturbation in the camera
    /// frame, radians; translation, object units), with `σ̂²` from the residuals; `None` when
    /// there are no spare degrees of freedom (fewer than 4 points) or `JᵀJ` is singular.
    pub covariance: Option<Matrix6<f64>>,
}

/// Object points whose spread normal to their best plane is below this fraction of their size
/// are treated as coplanar.
const PLANARITY: f64 = 1e-6;

pub(crate) fn check_inputs(
    camera: &CameraModel,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
) -> Result<Vec<Point2<f64>>, PoseError> {
    if object.len() != image.len() {
        return Err(PoseError::LengthMismatch {
            object: object.len(),
            image: image.len(),
        });
    }
    for (index, (p, q)) in object.iter().zip(image).enumerate() {
        if !(p.iter().all(|v| v.is_finite()) && q.iter().all(|v| v.is_finite())) {
            return Err(PoseError::NotFinite { index });
        }
    }
    image
        .iter()
        .enumerate()
        .map(|(index, q)| {
            camera
                .undistort(&camera.pixel_to_normalized(q))
                .ok_or(PoseError::Undistort {
                    index,
                    x: q.x,
                    y: q.y,
                })
        })
        .collect()
}

/// The best plane through the points: `T_object_plane` and the largest out-of-plane distance
/// relative to the spread, or `None` for coincident points.
fn best_plane(object: &[Point3<f64>]) -> Option<(Pose, f64)> {
    let n = object.len() as f64;
    let c = object.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut cov = Matrix3::zeros();
    for p in object {
        let d = p.coords - c;
        cov += d * d.transpose();
    }
    let eig = cov.symmetric_eigen();
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let spread = eig.eigenvalues[idx[0]].max(0.0).sqrt();
    if !(spread.is_finite() && spread > 1e-300) {
        return None;
    }
    let u1 = eig.eigenvectors.column(idx[0]).into_owned();
    let u2 = eig.eigenvectors.column(idx[1]).into_owned();
    let nrm = u1.cross(&u2);
    let r = Rotation3::from_basis_unchecked(&[u1, u2, nrm]);
    let flatness = object
        .iter()
        .map(|p| (p.coords - c).dot(&nrm).abs())
        .fold(0.0, f64::max)
        / spread;
    Some((Pose::from_parts(Translation3::from(c), r.into()), flatness))
}

pub(crate) fn finish(
    camera: &CameraModel,
    start: &Pose,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
) -> Result<PnpSolution, PoseError> {
    let refined = refine_pose(camera, start, object, image, &RefineConfig::default())?;
    let errors = reprojection_errors(camera, &refined.pose, object, image);
    let dof = 2 * object.len() as i64 - 6;
    let covariance = if dof > 0 {
        let s2 = refined.cost / dof as f64;
        refined.jtj.try_inverse().map(|inv| inv * s2)
    } else {
        None
    };
    Ok(PnpSolution {
        t_camera_object: refined.pose,
        rms: rms(&errors),
        errors,
        iterations: refined.iterations,
        covariance,
    })
}

/// Both refined IPPE solutions for coplanar object points, best first.
pub fn solve_planar_both(
    camera: &CameraModel,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
) -> Result<[PnpSolution; 2], PoseError> {
    let normalized = check_inputs(camera, object, image)?;
    let (t_object_plane, _) = best_plane(object).ok_or(PoseError::Degenerate {
        reason: "the object points coincide",
    })?;
    let t_plane_object = t_object_plane.inverse();
    let plane: Vec<Point2<f64>> = object
        .iter()
        .map(|p| {
            let q = t_plane_object * p;
            Point2::new(q.x, q.y)
        })
        .collect();
    let starts = planar_poses(&plane, &normalized)?;
    let mut sols = Vec::with_capacity(2);
    for t_camera_plane in starts {
        sols.push(finish(
            camera,
            &(t_camera_plane * t_plane_object),
            object,
            image,
        )?);
    }
    sols.sort_by(|a, b| a.rms.total_cmp(&b.rms));
    let second = sols.pop().expect("two solutions");
    let first = sols.pop().expect("two solutions");
    Ok([first, second])
}

/// The pose of `object` seen at pixels `image` (distortion included): coplanar sets need 4
/// points, others 6.
pub fn solve_pnp(
    camera: &CameraModel,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
) -> Result<PnpSolution, PoseError> {
    let normalized = check_inputs(camera, object, image)?;
    if object.len() < 4 {
        return Err(PoseError::TooFewPoints {
            method: "PnP",
            needed: 4,
            got: object.len(),
        });
    }
    let (_, flatness) = best_plane(object).ok_or(PoseError::Degenerate {
        reason: "the object points coincide",
    })?;
    if flatness <= PLANARITY {
        let [best, _] = solve_planar_both(camera, object, image)?;
        return Ok(best);
    }
    let start = dlt_pose(object, &normalized)?;
    finish(camera, &start, object, image)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tagtrail_geometry::Distortion;
    use tagtrail_geometry::Rng;
    use tagtrail_geometry::pose::from_rvec_tvec;

    fn camera() -> CameraModel {
        CameraModel::new(
            1280,
            720,
            980.0,
            982.0,
            641.3,
            359.2,
            Distortion::brown_conrady(0.11, -0.28, 0.0007, -0.0004, 0.12),
        )
        .unwrap()
    }

    fn project_all(c: &CameraModel, t: &Pose, obj: &[Point3<f64>]) -> Vec<Point2<f64>> {
        obj.iter().map(|p| c.project(&(t * p)).unwrap()).collect()
    }

    #[test]
    fn recovers_exact_poses_planar_and_3d() {
        let cam = camera();
        let mut rng = Rng::new(5);
        for trial in 0..40 {
            let truth = from_rvec_tvec(
                &Vector3::new(
                    rng.range(-0.6, 0.6),
                    rng.range(-0.6, 0.6),
                    rng.range(-3.0, 3.0),
                ),
                &Vector3::new(
                    rng.range(-0.3, 0.3),
                    rng.range(-0.2, 0.2),
                    rng.range(1.0, 3.0),
                ),
            );
            let planar = trial % 2 == 0;
            let obj: Vec<Point3<f64>> = (0..12)
                .map(|_| {
                    Point3::new(
                        rng.range(-0.3, 0.3),
                        rng.range(-0.3, 0.3),
                        if planar { 0.0 } else { rng.range(-0.2, 0.2) },
                    )
                })
                .collect();
            let img = project_all(&cam, &truth, &obj);
            let sol = solve_pnp(&cam, &obj, &img).unwrap();
            let dt = (sol.t_camera_object.translation.vector - truth.translation.vector).norm();
            let dr = sol.t_camera_object.rotation.angle_to(&truth.rotation);
            assert!(dt < 1e-8 && dr < 1e-8, "trial {trial}: dt {dt} dr {dr}");
            assert!(sol.rms < 1e-6);
        }
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let cam = camera();
        let obj = vec![Point3::origin(); 3];
        let img = vec![Point2::new(1.0, 1.0); 3];
        assert!(matches!(
            solve_pnp(&cam, &obj, &img),
            Err(PoseError::TooFewPoints { .. })
        ));
        assert!(matches!(
            solve_pnp(&cam, &obj, &img[..2]),
            Err(PoseError::LengthMismatch { .. })
        ));
        let mut img4 = vec![Point2::new(1.0, 1.0); 4];
        img4[2].x = f64::NAN;
        let obj4 = vec![Point3::origin(); 4];
        assert!(matches!(
            solve_pnp(&cam, &obj4, &img4),
            Err(PoseError::NotFinite { index: 2 })
        ));
        assert!(solve_pnp(&cam, &obj4, &[Point2::new(1.0, 1.0); 4]).is_err());
    }
}
