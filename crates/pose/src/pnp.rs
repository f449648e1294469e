//! Pose of any point set: undistort the pixels, start from IPPE (coplanar points: both
//! solutions) or EPnP (3D points), refine each start with Levenberg-Marquardt on the pixel
//! error through the full lens model, keep the best.

use tagtrail_geometry::nalgebra::{
    Matrix3, Matrix6, Point2, Point3, Rotation3, Translation3, Vector3,
};
use tagtrail_geometry::{CameraModel, Pose};

use crate::PoseError;
use crate::epnp::epnp_pose;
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

/// Below this flatness a non-planar set is also refined from the two poses of its best plane.
const NEAR_PLANAR: f64 = 0.5;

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

/// The pose of `object` seen at pixels `image` (distortion included), from 4 or more points.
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
    // No DLT start: refined, it never reached a lower minimum than EPnP's in 1200 noisy sets
    // of 6-30 points, and fell into worse ones or behind the camera on flattish sets
    // (tests::noisy_sets_refine_at_least_as_well_as_from_the_dlt).
    let mut best = finish(camera, &epnp_pose(object, &normalized)?, object, image)?;
    // A flattish set keeps, under noise, some of a plane's two-fold ambiguity, and EPnP may
    // start in the wrong basin: with 5 points, σ 1 px, ±1 cm over 0.6 m, the two IPPE poses of
    // the best-fit plane refined to a lower minimum in 22 of 400 sets (1 of 400 at ±10 cm).
    if flatness < NEAR_PLANAR
        && let Ok([planar, _]) = solve_planar_both(camera, object, image)
        && planar.rms < best.rms
    {
        best = planar;
    }
    Ok(best)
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

    /// A camera 1-3 m in front of the object, turned up to 0.6 rad about x and y.
    fn random_pose(rng: &mut Rng) -> Pose {
        from_rvec_tvec(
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
        )
    }

    fn project_all(c: &CameraModel, t: &Pose, obj: &[Point3<f64>]) -> Vec<Point2<f64>> {
        obj.iter().map(|p| c.project(&(t * p)).unwrap()).collect()
    }

    #[test]
    fn recovers_exact_poses_planar_and_3d() {
        let cam = camera();
        let mut rng = Rng::new(5);
        for trial in 0..40 {
            let truth = random_pose(&mut rng);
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

    /// A random pose and cloud (`depth`: the cloud's half thickness, metres, across a
    /// 0.6 m square) seen inside the image, pixels with Gaussian noise `sigma`.
    fn noisy_scene(
        rng: &mut Rng,
        cam: &CameraModel,
        n: usize,
        depth: f64,
        sigma: f64,
    ) -> (Pose, Vec<Point3<f64>>, Vec<Point2<f64>>) {
        loop {
            let truth = random_pose(rng);
            let obj: Vec<Point3<f64>> = (0..n)
                .map(|_| {
                    Point3::new(
                        rng.range(-0.3, 0.3),
                        rng.range(-0.3, 0.3),
                        rng.range(-depth, depth),
                    )
                })
                .collect();
            let img: Option<Vec<Point2<f64>>> = obj
                .iter()
                .map(|p| {
                    let q = cam.project(&(truth * p))?;
                    let inside = q.x > 0.0 && q.y > 0.0 && q.x < 1280.0 && q.y < 720.0;
                    inside.then(|| {
                        Point2::new(q.x + sigma * rng.normal(), q.y + sigma * rng.normal())
                    })
                })
                .collect();
            if let Some(img) = img {
                return (truth, obj, img);
            }
        }
    }

    #[test]
    fn four_and_five_non_planar_points_are_enough() {
        let cam = camera();
        let mut rng = Rng::new(21);
        for n in [4usize, 5] {
            for trial in 0..100 {
                let (truth, obj, img) = noisy_scene(&mut rng, &cam, n, 0.2, 0.0);
                let sol = solve_pnp(&cam, &obj, &img).unwrap();
                let dt = (sol.t_camera_object.translation.vector - truth.translation.vector).norm();
                let dr = sol.t_camera_object.rotation.angle_to(&truth.rotation);
                assert!(
                    dt < 1e-8 && dr < 1e-8,
                    "n {n} trial {trial}: dt {dt} dr {dr}"
                );
            }
        }
    }

    #[test]
    fn noisy_sets_refine_at_least_as_well_as_from_the_dlt() {
        use crate::dlt::dlt_pose;
        let cam = camera();
        let mut rng = Rng::new(99);
        // (points, half thickness m, pixel noise σ)
        for (n, depth, sigma) in [
            (6usize, 0.3, 0.5),
            (10, 0.3, 0.5),
            (30, 0.3, 1.0),
            (6, 0.02, 0.5),
            (12, 0.003, 0.5),
            (12, 3e-4, 0.5),
        ] {
            let trials = 200;
            let (mut sum_sol, mut worst_sol, mut sum_e, mut sum_d) = (0.0, 0.0f64, 0.0, 0.0);
            let (mut dlt_failed, mut dlt_worse) = (0, 0);
            for _ in 0..trials {
                let (truth, obj, img) = noisy_scene(&mut rng, &cam, n, depth, sigma);
                let err = |s: &PnpSolution| s.t_camera_object.rotation.angle_to(&truth.rotation);
                let sol = solve_pnp(&cam, &obj, &img).unwrap();
                // Never worse than refining from the truth itself (so a large error is the
                // data's own ambiguity: a flattish noisy set can prefer the mirror pose).
                let oracle = finish(&cam, &truth, &obj, &img).unwrap();
                assert!(
                    sol.rms <= oracle.rms * (1.0 + 1e-6),
                    "n {n} depth {depth}: {} > {}",
                    sol.rms,
                    oracle.rms
                );
                sum_sol += err(&sol);
                worst_sol = worst_sol.max(err(&sol));
                let normalized = check_inputs(&cam, &obj, &img).unwrap();
                let e = finish(&cam, &epnp_pose(&obj, &normalized).unwrap(), &obj, &img).unwrap();
                let Ok(d) = dlt_pose(&obj, &normalized).and_then(|s| finish(&cam, &s, &obj, &img))
                else {
                    dlt_failed += 1;
                    continue;
                };
                // The same cost from both starts: EPnP's minimum is never the worse one.
                assert!(
                    e.rms <= d.rms * (1.0 + 1e-6),
                    "n {n} depth {depth}: {} > {}",
                    e.rms,
                    d.rms
                );
                if d.rms > e.rms * (1.0 + 1e-6) {
                    dlt_worse += 1;
                }
                sum_e += err(&e);
                sum_d += err(&d);
            }
            let ok = trials - dlt_failed;
            eprintln!(
                "n {n}, depth ±{depth} m, σ {sigma} px, {trials} poses: solve_pnp mean rotation error {:.2e} rad (worst {worst_sol:.2e}); over the {ok} the DLT start refined: from EPnP {:.2e}, from the DLT {:.2e} ({dlt_worse} worse minima)",
                sum_sol / trials as f64,
                sum_e / ok as f64,
                sum_d / ok as f64,
            );
        }
    }

    #[test]
    fn near_planar_noisy_sets_do_not_blow_up() {
        // As good as treating the points as a plane (both IPPE starts, same refinement) and as
        // refining from the truth: a large error is then the flat set's mirror ambiguity.
        let cam = camera();
        let mut rng = Rng::new(7);
        for depth in [1e-3, 1e-4, 1e-5] {
            let (mut mirrored, mut sum) = (0, 0.0);
            for _ in 0..200 {
                let (truth, obj, img) = noisy_scene(&mut rng, &cam, 8, depth, 1.0);
                let e = solve_pnp(&cam, &obj, &img).unwrap();
                let [p, _] = solve_planar_both(&cam, &obj, &img).unwrap();
                let oracle = finish(&cam, &truth, &obj, &img).unwrap();
                let best = p.rms.min(oracle.rms);
                assert!(
                    e.rms <= best * (1.0 + 1e-6),
                    "depth {depth}: {} > {best}",
                    e.rms
                );
                let err = e.t_camera_object.rotation.angle_to(&truth.rotation);
                if err > 0.05 {
                    mirrored += 1;
                } else {
                    sum += err;
                }
            }
            eprintln!(
                "near-planar n 8, depth ±{depth} m, σ 1 px, 200 poses: mean rotation error {:.2e} rad, {mirrored} mirror poses (lower cost than the truth's)",
                sum / (200 - mirrored) as f64
            );
        }
    }
}
