//! Levenberg-Marquardt over the free intrinsics, distortion and every view's pose.
//!
//! State: the free intrinsic parameters of [`IntrinsicLayout`] then six per view
//! `(δω, δt)`, rotations perturbed on the left (`R ← exp([δω]×) R`). Each residual touches
//! the intrinsics and one pose, so the normal equations are solved by eliminating the 6x6
//! pose blocks (Schur complement): the cost per iteration grows linearly with the views. The
//! reduced intrinsic matrix at the solution is what the covariance needs.

use nalgebra::{
    DMatrix, DVector, Matrix3, Matrix6, Point3, SMatrix, Translation3, UnitQuaternion, Vector3,
    Vector6,
};
use serde::{Deserialize, Serialize};
use tagtrail_geometry::jacobian::project_with_jacobian;
use tagtrail_geometry::{CameraModel, Pose};

use crate::CalibError;
use crate::model::IntrinsicLayout;
use crate::observation::View;
use crate::residuals::cost;

/// Stopping rules.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolveConfig {
    /// Most iterations (default 200).
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction (default 1e-13).
    pub relative_tolerance: f64,
}

impl Default for SolveConfig {
    fn default() -> Self {
        SolveConfig {
            max_iterations: 200,
            relative_tolerance: 1e-13,
        }
    }
}

/// The solver's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The camera.
    pub camera: CameraModel,
    /// `T_camera_target` of each view.
    pub poses: Vec<Pose>,
    /// Sum of squared residual lengths over the active points, px².
    pub cost: f64,
    /// Active points.
    pub points: usize,
    /// Iterations run.
    pub iterations: usize,
    /// True when a tolerance stopped the solve (not the iteration limit).
    pub converged: bool,
    /// The intrinsic block of `(JᵀJ)⁻¹` (poses eliminated), free intrinsics in layout order;
    /// `None` when singular.
    pub intrinsic_information_inverse: Option<DMatrix<f64>>,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

struct Normal {
    u: DMatrix<f64>,
    w: Vec<DMatrix<f64>>,
    v: Vec<Matrix6<f64>>,
    gi: DVector<f64>,
    gp: Vec<Vector6<f64>>,
    cost: f64,
}

fn intrinsic_row(
    layout: &IntrinsicLayout,
    j: &tagtrail_geometry::jacobian::ProjectionJacobian,
    out: &mut DMatrix<f64>,
) {
    let mut k = 0;
    if layout.flags.fix_aspect_ratio {
        for r in 0..2 {
            out[(r, 0)] =
                layout.flags.aspect_ratio * j.d_intrinsics[(r, 0)] + j.d_intrinsics[(r, 1)];
        }
        k += 1;
    } else {
        for r in 0..2 {
            out[(r, 0)] = j.d_intrinsics[(r, 0)];
            out[(r, 1)] = j.d_intrinsics[(r, 1)];
        }
        k += 2;
    }
    if !layout.flags.fix_principal_point {
        for r in 0..2 {
            out[(r, k)] = j.d_intrinsics[(r, 2)];
            out[(r, k + 1)] = j.d_intrinsics[(r, 3)];
        }
        k += 2;
    }
    for &d in &layout.free_distortion {
        for r in 0..2 {
            out[(r, k)] = j.d_distortion[(r, d)];
        }
        k += 1;
    }
}

fn normal_equations(
    layout: &IntrinsicLayout,
    camera: &CameraModel,
    poses: &[Pose],
    views: &[View],
    active: &[Vec<bool>],
) -> Option<Normal> {
    let ni = layout.len();
    let mut n = Normal {
        u: DMatrix::zeros(ni, ni),
        w: vec![DMatrix::zeros(ni, 6); views.len()],
        v: vec![Matrix6::zeros(); views.len()],
        gi: DVector::zeros(ni),
        gp: vec![Vector6::zeros(); views.len()],
        cost: 0.0,
    };
    let mut ji = DMatrix::<f64>::zeros(2, ni);
    for (vi, ((view, pose), act)) in views.iter().zip(poses).zip(active).enumerate() {
        for (c, &a) in view.points.iter().zip(act) {
            if !a {
                continue;
            }
            let rp = pose.rotation * c.object.coords;
            let pc = Point3::from(rp + pose.translation.vector);
            let j = project_with_jacobian(camera, &pc)?;
            let r = j.pixel - c.image;
            intrinsic_row(layout, &j, &mut ji);
            let mut dp = SMatrix::<f64, 3, 6>::zeros();
            dp.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-skew(&rp)));
            dp.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&Matrix3::identity());
            let jp = j.d_point * dp;
            let jit = ji.transpose();
            n.u += &jit * &ji;
            n.w[vi] += &jit * DMatrix::from_column_slice(2, 6, jp.as_slice());
            n.v[vi] += jp.transpose() * jp;
            n.gi += &jit * DVector::from_column_slice(r.as_slice());
            n.gp[vi] += jp.transpose() * r;
            n.cost += r.norm_squared();
        }
    }
    Some(n)
}

/// `S`, its right-hand side and the damped `V⁻¹` of each view.
type Reduced = (DMatrix<f64>, DVector<f64>, Vec<Matrix6<f64>>);

/// Reduced intrinsic system `S = U − Σ W V⁻¹ Wᵀ` and its right-hand side, with damping `λ`
/// on the diagonals; also returns the damped `V⁻¹` per view.
fn reduce(n: &Normal, lambda: f64) -> Option<Reduced> {
    let mut s = n.u.clone();
    for i in 0..s.nrows() {
        s[(i, i)] += lambda * n.u[(i, i)].max(1e-12);
    }
    let mut rhs = -&n.gi;
    let mut vinv = Vec::with_capacity(n.v.len());
    for ((w, v), gp) in n.w.iter().zip(&n.v).zip(&n.gp) {
        let mut vd = *v;
        for i in 0..6 {
            vd[(i, i)] += lambda * v[(i, i)].max(1e-12);
        }
        let inv = vd.cholesky()?.inverse();
        let winv = w * DMatrix::from_column_slice(6, 6, inv.as_slice());
        s -= &winv * w.transpose();
        rhs += &winv * DVector::from_column_slice(gp.as_slice());
        vinv.push(inv);
    }
    Some((s, rhs, vinv))
}

fn apply(
    layout: &IntrinsicLayout,
    camera: &CameraModel,
    poses: &[Pose],
    n: &Normal,
    di: &DVector<f64>,
    vinv: &[Matrix6<f64>],
) -> (CameraModel, Vec<Pose>) {
    let mut params = layout.pack(camera);
    for (p, d) in params.iter_mut().zip(di.iter()) {
        *p += d;
    }
    let cam = layout.unpack(camera, &params);
    let new_poses = poses
        .iter()
        .enumerate()
        .map(|(k, pose)| {
            let wt = n.w[k].transpose() * di;
            let wt6 = Vector6::from_column_slice(wt.as_slice());
            let dp = vinv[k] * (-n.gp[k] - wt6);
            let rotation =
                UnitQuaternion::from_scaled_axis(Vector3::new(dp[0], dp[1], dp[2])) * pose.rotation;
            Pose::from_parts(
                Translation3::from(pose.translation.vector + Vector3::new(dp[3], dp[4], dp[5])),
                rotation,
            )
        })
        .collect();
    (cam, new_poses)
}

/// Minimises the squared reprojection error of the active points from the given start.
pub fn solve(
    layout: &IntrinsicLayout,
    views: &[View],
    active: &[Vec<bool>],
    camera0: &CameraModel,
    poses0: &[Pose],
    config: &SolveConfig,
) -> Result<Solution, CalibError> {
    let mut camera = *camera0;
    let mut poses = poses0.to_vec();
    let fail = |reason: &str| CalibError::Failed {
        reason: reason.to_string(),
    };
    let mut n = normal_equations(layout, &camera, &poses, views, active)
        .ok_or_else(|| fail("a starting pose puts the target behind the camera"))?;
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < config.max_iterations {
        iterations += 1;
        let mut accepted = false;
        while lambda < 1e16 {
            let Some((s, rhs, vinv)) = reduce(&n, lambda) else {
                lambda *= 10.0;
                continue;
            };
            let Some(di) = s.cholesky().map(|c| c.solve(&rhs)) else {
                lambda *= 10.0;
                continue;
            };
            let (cam2, poses2) = apply(layout, &camera, &poses, &n, &di, &vinv);
            let (c2, _) = cost(&cam2, &poses2, views, active);
            if c2.is_finite() && c2 < n.cost && cam2.validate().is_ok() {
                let small = n.cost - c2 <= config.relative_tolerance * n.cost;
                camera = cam2;
                poses = poses2;
                lambda = (lambda * 0.1).max(1e-15);
                n = normal_equations(layout, &camera, &poses, views, active)
                    .ok_or_else(|| fail("a pose moved a target behind the camera"))?;
                accepted = true;
                converged = small;
                break;
            }
            lambda *= 10.0;
        }
        if !accepted {
            // No step lowers the cost: a minimum to numerical precision.
            converged = true;
            break;
        }
        if converged {
            break;
        }
    }
    let points = active.iter().flatten().filter(|&&a| a).count();
    let intrinsic_information_inverse = reduce(&n, 0.0).and_then(|(s, _, _)| s.try_inverse());
    Ok(Solution {
        camera,
        poses,
        cost: n.cost,
        points,
        iterations,
        converged,
        intrinsic_information_inverse,
    })
}
