//! Levenberg-Marquardt on the six pose parameters, minimising squared pixel reprojection error
//! through the full camera model (distortion included).
//!
//! The rotation is updated on the left, `R ← exp([δω]×) R`, so the Jacobian of a camera-frame
//! point is simply `[−[R p]×  I]` and no rotation-vector singularity appears at 0 or π.

use tagtrail_geometry::jacobian::project_with_jacobian;
use tagtrail_geometry::nalgebra::{
    Matrix3, Matrix6, Point2, Point3, SMatrix, Translation3, UnitQuaternion, Vector3, Vector6,
};
use tagtrail_geometry::{CameraModel, Pose};

use crate::PoseError;

/// Stopping rules of the refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineConfig {
    /// Most iterations (default 50; a good start converges in 3-6).
    pub max_iterations: usize,
    /// Stop when a step changes the cost by less than this fraction (default 1e-12).
    pub relative_tolerance: f64,
}

impl Default for RefineConfig {
    fn default() -> Self {
        RefineConfig {
            max_iterations: 50,
            relative_tolerance: 1e-12,
        }
    }
}

/// The refined pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    /// `T_camera_object`.
    pub pose: Pose,
    /// Sum of squared residuals, px².
    pub cost: f64,
    /// Iterations run.
    pub iterations: usize,
    /// True when a tolerance stopped the loop (not the iteration limit).
    pub converged: bool,
    /// `JᵀJ` at the solution, parameters `(δω, δt)`: with the pixel noise variance σ²,
    /// `σ² (JᵀJ)⁻¹` is the pose covariance.
    pub jtj: Matrix6<f64>,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Normal equations at `pose`; `None` when a point does not project.
fn normal_equations(
    camera: &CameraModel,
    pose: &Pose,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
) -> Option<(Matrix6<f64>, Vector6<f64>, f64)> {
    let mut h = Matrix6::zeros();
    let mut g = Vector6::zeros();
    let mut cost = 0.0;
    for (p, q) in object.iter().zip(image) {
        let rp = pose.rotation * p.coords;
        let pc = Point3::from(rp + pose.translation.vector);
        let j = project_with_jacobian(camera, &pc)?;
        let r = j.pixel - q;
        let mut dp = SMatrix::<f64, 3, 6>::zeros();
        dp.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-skew(&rp)));
        dp.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        let jr = j.d_point * dp;
        h += jr.transpose() * jr;
        g += jr.transpose() * r;
        cost += r.norm_squared();
    }
    Some((h, g, cost))
}

fn cost_of(
    camera: &CameraModel,
    pose: &Pose,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
) -> f64 {
    let mut cost = 0.0;
    for (p, q) in object.iter().zip(image) {
        match camera.project(&(pose * p)) {
            Some(qp) => cost += (qp - q).norm_squared(),
            None => return f64::INFINITY,
        }
    }
    cost
}

fn apply_step(pose: &Pose, step: &Vector6<f64>) -> Pose {
    let dw = Vector3::new(step[0], step[1], step[2]);
    let dt = Vector3::new(step[3], step[4], step[5]);
    let rotation = UnitQuaternion::from_scaled_axis(dw) * pose.rotation;
    Pose::from_parts(Translation3::from(pose.translation.vector + dt), rotation)
}

/// Refines `initial` so that the object points reproject onto the image points.
pub fn refine_pose(
    camera: &CameraModel,
    initial: &Pose,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
    config: &RefineConfig,
) -> Result<Refined, PoseError> {
    if object.len() != image.len() {
        return Err(PoseError::LengthMismatch {
            object: object.len(),
            image: image.len(),
        });
    }
    let mut pose = *initial;
    let (mut h, mut g, mut cost) =
        normal_equations(camera, &pose, object, image).ok_or(PoseError::Degenerate {
            reason: "the starting pose puts points behind the camera",
        })?;
    let mut lambda = 1e-3;
    let mut converged = false;
    let mut iterations = 0;
    while iterations < config.max_iterations {
        iterations += 1;
        if cost == 0.0 {
            converged = true;
            break;
        }
        let mut accepted = false;
        // Retry the step with more damping until the cost falls (or damping is hopeless).
        while lambda < 1e12 {
            let mut a = h;
            for i in 0..6 {
                a[(i, i)] += lambda * h[(i, i)].max(1e-12);
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&(-g))) else {
                lambda *= 10.0;
                continue;
            };
            let candidate = apply_step(&pose, &step);
            let new_cost = cost_of(camera, &candidate, object, image);
            if new_cost < cost {
                let small = cost - new_cost <= config.relative_tolerance * cost;
                pose = candidate;
                lambda = (lambda / 10.0).max(1e-12);
                if let Some(ne) = normal_equations(camera, &pose, object, image) {
                    (h, g, cost) = ne;
                }
                accepted = true;
                converged = small;
                break;
            }
            lambda *= 10.0;
        }
        if !accepted {
            // No descent direction left: the pose is at a minimum to numerical precision.
            converged = true;
            break;
        }
        if converged {
            break;
        }
    }
    Ok(Refined {
        pose,
        cost,
        iterations,
        converged,
        jtj: h,
    })
}
