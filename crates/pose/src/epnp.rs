//! EPnP (Lepetit, Moreno-Noguer & Fua, "EPnP: An Accurate O(n) Solution to the PnP Problem",
//! IJCV 2009) for a non-planar point set of four or more points: each object point is a
//! barycentric combination of four control points (the centroid and one step along each
//! principal axis), so the camera-frame control points lie in the null space of a 12x12
//! system. The 1-, 2-, 3- and 4-vector null-space solutions (the last by the paper's
//! relinearisation, which four points need, and by OpenCV's cheaper linearisation) are each
//! refined by Gauss-Newton on the control points' distances, and the one that reprojects best
//! wins. Exact on exact data; with noise it is a start for [`lm`](crate::lm).

use tagtrail_geometry::Pose;
use tagtrail_geometry::nalgebra::{
    DMatrix, DVector, Matrix3, Point2, Point3, SMatrix, SVector, Translation3, Vector3, Vector4,
    Vector6,
};

use crate::PoseError;
use crate::ippe::nearest_rotation;

type Matrix12 = SMatrix<f64, 12, 12>;
type Vector12 = SVector<f64, 12>;
/// `L`: the squared control-point distances as linear functions of the ten beta products
/// `[b11 b12 b22 b13 b23 b33 b14 b24 b34 b44]`, one row per control-point pair.
type Matrix6x10 = SMatrix<f64, 6, 10>;

/// The four control points (object frame) and each object point's barycentric coordinates.
type ControlPoints = ([Vector3<f64>; 4], Vec<Vector4<f64>>);

/// Control-point pairs, in the order of the rows of `L` and `rho`.
const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// Below this ratio of the thinnest to the widest principal extent the points are coplanar
/// for EPnP's four control points (the barycentric coordinates would be 0/0).
const MIN_THICKNESS: f64 = 1e-10;

/// `T_camera_object` from ≥ 4 non-coplanar points and their ideal normalised image points.
pub fn epnp_pose(object: &[Point3<f64>], normalized: &[Point2<f64>]) -> Result<Pose, PoseError> {
    let n = object.len();
    if normalized.len() != n {
        return Err(PoseError::LengthMismatch {
            object: n,
            image: normalized.len(),
        });
    }
    if n < 4 {
        return Err(PoseError::TooFewPoints {
            method: "non-planar pose (EPnP)",
            needed: 4,
            got: n,
        });
    }
    for (index, (p, x)) in object.iter().zip(normalized).enumerate() {
        if !(p.iter().chain(x.iter()).all(|v| v.is_finite())) {
            return Err(PoseError::NotFinite { index });
        }
    }
    let (control, alphas) = control_points(object)?;
    let null = null_space(&alphas, normalized)?;
    let l = distance_system(&null);
    let rho = Vector6::from_fn(|k, _| {
        let (a, b) = PAIRS[k];
        (control[a] - control[b]).norm_squared()
    });
    let mut best: Option<(f64, Pose)> = None;
    for start in beta_starts(&l, &rho) {
        let betas = refine_betas(&l, &rho, start);
        let Some(pose) = pose_from_betas(&null, &betas, &alphas, object) else {
            continue;
        };
        let err = reprojection_cost(&pose, object, normalized);
        if err.is_finite() && best.as_ref().is_none_or(|(e, _)| err < *e) {
            best = Some((err, pose));
        }
    }
    best.map(|(_, pose)| pose).ok_or(PoseError::Degenerate {
        reason: "EPnP found no pose with the points in front of the camera",
    })
}

/// The four control points (centroid, then one RMS extent along each principal axis, widest
/// first) and each point's barycentric coordinates in them.
fn control_points(object: &[Point3<f64>]) -> Result<ControlPoints, PoseError> {
    let n = object.len() as f64;
    let c0 = object.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut cov = Matrix3::zeros();
    for p in object {
        let d = p.coords - c0;
        cov += d * d.transpose();
    }
    let eig = cov.symmetric_eigen();
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let axes: [Vector3<f64>; 3] = idx.map(|i| eig.eigenvectors.column(i).into_owned());
    let extent: [f64; 3] = idx.map(|i| (eig.eigenvalues[i].max(0.0) / n).sqrt());
    if !(extent[0].is_finite() && extent[2] > MIN_THICKNESS * extent[0]) {
        return Err(PoseError::Degenerate {
            reason: "EPnP needs non-coplanar points (use the planar solver)",
        });
    }
    let control = [
        c0,
        c0 + axes[0] * extent[0],
        c0 + axes[1] * extent[1],
        c0 + axes[2] * extent[2],
    ];
    // The axes are orthonormal, so the barycentric coordinates are plain projections.
    let alphas = object
        .iter()
        .map(|p| {
            let d = p.coords - c0;
            let a = [0, 1, 2].map(|k| axes[k].dot(&d) / extent[k]);
            Vector4::new(1.0 - a[0] - a[1] - a[2], a[0], a[1], a[2])
        })
        .collect();
    Ok((control, alphas))
}

/// The four eigenvectors of `MᵀM` with the smallest eigenvalues, smallest first: the
/// camera-frame control points `(x0 y0 z0 x1 ... z3)` are a combination of them.
fn null_space(
    alphas: &[Vector4<f64>],
    normalized: &[Point2<f64>],
) -> Result<[Vector12; 4], PoseError> {
    let mut mtm = Matrix12::zeros();
    for (a, x) in alphas.iter().zip(normalized) {
        // The two rows of M of this point: Σ_j a_j (X_j − u Z_j) = 0 and Σ_j a_j (Y_j − v Z_j) = 0.
        let mut r1 = Vector12::zeros();
        let mut r2 = Vector12::zeros();
        for j in 0..4 {
            r1[3 * j] = a[j];
            r1[3 * j + 2] = -a[j] * x.x;
            r2[3 * j + 1] = a[j];
            r2[3 * j + 2] = -a[j] * x.y;
        }
        mtm += r1 * r1.transpose() + r2 * r2.transpose();
    }
    if !mtm.iter().all(|v| v.is_finite()) {
        return Err(PoseError::Degenerate {
            reason: "EPnP system is not finite",
        });
    }
    let eig = mtm.symmetric_eigen();
    let mut idx: [usize; 12] = std::array::from_fn(|i| i);
    idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    Ok([0, 1, 2, 3].map(|k| eig.eigenvectors.column(idx[k]).into_owned()))
}

fn segment(v: &Vector12, j: usize) -> Vector3<f64> {
    Vector3::new(v[3 * j], v[3 * j + 1], v[3 * j + 2])
}

/// `L` of [`Matrix6x10`] for the null-space vectors.
fn distance_system(null: &[Vector12; 4]) -> Matrix6x10 {
    let mut l = Matrix6x10::zeros();
    for (row, &(a, b)) in PAIRS.iter().enumerate() {
        let d: [Vector3<f64>; 4] = null.map(|v| segment(&v, a) - segment(&v, b));
        let products = [
            d[0].dot(&d[0]),
            2.0 * d[0].dot(&d[1]),
            d[1].dot(&d[1]),
            2.0 * d[0].dot(&d[2]),
            2.0 * d[1].dot(&d[2]),
            d[2].dot(&d[2]),
            2.0 * d[0].dot(&d[3]),
            2.0 * d[1].dot(&d[3]),
            2.0 * d[2].dot(&d[3]),
            d[3].dot(&d[3]),
        ];
        for (k, v) in products.into_iter().enumerate() {
            l[(row, k)] = v;
        }
    }
    l
}

/// Least squares `L[:, cols] x = rho`.
fn solve_columns(l: &Matrix6x10, rho: &Vector6<f64>, cols: &[usize]) -> Option<Vec<f64>> {
    let a = DMatrix::from_fn(6, cols.len(), |r, c| l[(r, cols[c])]);
    let b = DVector::from_column_slice(rho.as_slice());
    let x = a.svd(true, true).solve(&b, 1e-14).ok()?;
    x.iter()
        .all(|v| v.is_finite())
        .then(|| x.iter().copied().collect())
}

/// The starting betas for N = 1, 2, 3 and 4 null-space vectors (the paper's linearisations:
/// products of betas of the first N vectors, the others taken as 0; for N = 4 both the
/// relinearisation and OpenCV's products with β1 only).
fn beta_starts(l: &Matrix6x10, rho: &Vector6<f64>) -> Vec<Vector4<f64>> {
    let mut starts = Vec::with_capacity(5);
    // N = 1: rho = β1² L[:, 0].
    let l0 = l.column(0);
    if l0.norm_squared() > 0.0 {
        let b11 = l0.dot(rho) / l0.norm_squared();
        starts.push(Vector4::new(b11.abs().sqrt(), 0.0, 0.0, 0.0));
    }
    // N = 2: [b11 b12 b22].
    if let Some(x) = solve_columns(l, rho, &[0, 1, 2]) {
        let b1 = x[0].abs().sqrt();
        let b2 = if x[0] * x[2] > 0.0 {
            x[2].abs().sqrt()
        } else {
            0.0
        };
        starts.push(Vector4::new(
            b1,
            b2.copysign(x[1] * x[0].signum()),
            0.0,
            0.0,
        ));
    }
    // N = 3: [b11 b12 b22 b13 b23].
    if let Some(x) = solve_columns(l, rho, &[0, 1, 2, 3, 4]) {
        let b1 = x[0].abs().sqrt();
        let b2 = if x[0] * x[2] > 0.0 {
            x[2].abs().sqrt()
        } else {
            0.0
        };
        let sign = x[0].signum();
        let b2 = b2.copysign(x[1] * sign);
        let b3 = if b1 > 0.0 { x[3] * sign / b1 } else { 0.0 };
        starts.push(Vector4::new(b1, b2, b3, 0.0));
    }
    // N = 4, relinearised: exact where four vectors are truly needed (four points).
    if let Some(b) = relinearized_start(l, rho) {
        starts.push(b);
    }
    // N = 4, OpenCV's cheaper linearisation [b11 b12 b13 b14].
    if let Some(x) = solve_columns(l, rho, &[0, 1, 3, 6]) {
        let b1 = x[0].abs().sqrt();
        if b1 > 0.0 {
            let sign = x[0].signum();
            starts.push(Vector4::new(
                b1,
                x[1] * sign / b1,
                x[2] * sign / b1,
                x[3] * sign / b1,
            ));
        }
    }
    starts
}

/// Index of the product `βa βb` in the ten products of [`Matrix6x10`].
fn product(a: usize, b: usize) -> usize {
    let (a, b) = (a.min(b), a.max(b));
    b * (b + 1) / 2 + a
}

/// N = 4 by the paper's relinearisation. `L p = rho` fixes the ten products `p` up to the
/// 4-dimensional null space of `L`: `p = p0 + Σ λi ni`. The products of one set of betas obey
/// `p_ab p_cd = p_ac p_bd`, quadratic in `μ = (1, λ1..λ4)`; taking the 15 monomials `μm μm'`
/// as unknowns makes that a linear homogeneous system, whose null vector gives `λ`.
fn relinearized_start(l: &Matrix6x10, rho: &Vector6<f64>) -> Option<Vector4<f64>> {
    let mut padded = SMatrix::<f64, 10, 10>::zeros();
    padded.fixed_view_mut::<6, 10>(0, 0).copy_from(l);
    let svd = padded.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut order: [usize; 10] = std::array::from_fn(|i| i);
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let smax = svd.singular_values[order[0]];
    if !(smax.is_finite() && smax > 0.0) {
        return None;
    }
    // p0: the least-squares solution in the row space of L; c[k][m]: p_k = Σ_m c[k][m] μ_m.
    let mut rho10 = SVector::<f64, 10>::zeros();
    rho10.fixed_rows_mut::<6>(0).copy_from(rho);
    let mut p0 = SVector::<f64, 10>::zeros();
    for &i in &order[..6] {
        let s = svd.singular_values[i];
        if s > 1e-14 * smax {
            p0 += vt.row(i).transpose() * (u.column(i).dot(&rho10) / s);
        }
    }
    let c: [[f64; 5]; 10] = std::array::from_fn(|k| {
        std::array::from_fn(|m| if m == 0 { p0[k] } else { vt[(order[5 + m], k)] })
    });
    // Monomial index of μm μm' (m ≤ m').
    let mono = |m: usize, n: usize| product(m, n);
    let mut rows: Vec<[f64; 15]> = Vec::new();
    let mut seen: Vec<[usize; 4]> = Vec::new();
    for a in 0..4 {
        for b in 0..4 {
            for cc in 0..4 {
                for d in 0..4 {
                    // p_ab p_cd − p_ac p_bd = 0, once per distinct identity.
                    let (x, y) = (product(a, b), product(cc, d));
                    let (z, w) = (product(a, cc), product(b, d));
                    let lhs = [x.min(y), x.max(y)];
                    let rhs = [z.min(w), z.max(w)];
                    if lhs == rhs {
                        continue;
                    }
                    let key = if lhs < rhs {
                        [lhs[0], lhs[1], rhs[0], rhs[1]]
                    } else {
                        [rhs[0], rhs[1], lhs[0], lhs[1]]
                    };
                    if seen.contains(&key) {
                        continue;
                    }
                    seen.push(key);
                    let mut row = [0.0; 15];
                    for m in 0..5 {
                        for n in 0..5 {
                            row[mono(m, n)] += c[x][m] * c[y][n] - c[z][m] * c[w][n];
                        }
                    }
                    rows.push(row);
                }
            }
        }
    }
    let k = rows.len();
    let a = DMatrix::from_fn(
        k.max(15),
        15,
        |r, col| {
            if r < k { rows[r][col] } else { 0.0 }
        },
    );
    let svd = a.svd(false, true);
    let vt = svd.v_t?;
    let imin =
        (0..15).min_by(|&x, &y| svd.singular_values[x].total_cmp(&svd.singular_values[y]))?;
    let w = vt.row(imin);
    let w00 = w[mono(0, 0)];
    if !(w00.is_finite() && w00.abs() > 1e-300) {
        return None;
    }
    let lambda = Vector4::from_fn(|i, _| w[mono(0, i + 1)] / w00);
    let p: [f64; 10] =
        std::array::from_fn(|k| c[k][0] + (0..4).map(|i| c[k][i + 1] * lambda[i]).sum::<f64>());
    // The betas from the products, divided by the largest one for accuracy.
    let top = (0..4).max_by(|&x, &y| p[product(x, x)].abs().total_cmp(&p[product(y, y)].abs()))?;
    let bt = p[product(top, top)].abs().sqrt();
    if !(bt.is_finite() && bt > 0.0) {
        return None;
    }
    let sign = p[product(top, top)].signum();
    let b = Vector4::from_fn(|i, _| {
        if i == top {
            bt
        } else {
            sign * p[product(top, i)] / bt
        }
    });
    b.iter().all(|v| v.is_finite()).then_some(b)
}

/// Gauss-Newton on the four betas, minimising `|rho − L·products(β)|²`.
fn refine_betas(l: &Matrix6x10, rho: &Vector6<f64>, mut b: Vector4<f64>) -> Vector4<f64> {
    let residual = |b: &Vector4<f64>| {
        let p = SVector::<f64, 10>::from([
            b[0] * b[0],
            b[0] * b[1],
            b[1] * b[1],
            b[0] * b[2],
            b[1] * b[2],
            b[2] * b[2],
            b[0] * b[3],
            b[1] * b[3],
            b[2] * b[3],
            b[3] * b[3],
        ]);
        rho - l * p
    };
    let mut r = residual(&b);
    for _ in 0..20 {
        let mut j = SMatrix::<f64, 6, 4>::zeros();
        for row in 0..6 {
            let c = |k: usize| l[(row, k)];
            j[(row, 0)] = 2.0 * c(0) * b[0] + c(1) * b[1] + c(3) * b[2] + c(6) * b[3];
            j[(row, 1)] = c(1) * b[0] + 2.0 * c(2) * b[1] + c(4) * b[2] + c(7) * b[3];
            j[(row, 2)] = c(3) * b[0] + c(4) * b[1] + 2.0 * c(5) * b[2] + c(8) * b[3];
            j[(row, 3)] = c(6) * b[0] + c(7) * b[1] + c(8) * b[2] + 2.0 * c(9) * b[3];
        }
        let Ok(step) = j.svd(true, true).solve(&r, 1e-14) else {
            break;
        };
        let candidate = b + step;
        let rc = residual(&candidate);
        // Plain Gauss-Newton, stopped as soon as a step no longer helps.
        if rc.norm_squared().is_nan() || rc.norm_squared() >= r.norm_squared() {
            break;
        }
        b = candidate;
        r = rc;
        if step.norm() <= 1e-15 * b.norm() {
            break;
        }
    }
    b
}

/// The pose whose camera-frame control points are `Σ βk vk`: the object points rebuilt from
/// their barycentric coordinates, then the rigid motion onto them (absolute orientation).
fn pose_from_betas(
    null: &[Vector12; 4],
    betas: &Vector4<f64>,
    alphas: &[Vector4<f64>],
    object: &[Point3<f64>],
) -> Option<Pose> {
    let x: Vector12 = (0..4).map(|k| null[k] * betas[k]).sum();
    let cc: [Vector3<f64>; 4] = [0, 1, 2, 3].map(|j| segment(&x, j));
    let mut pc: Vec<Vector3<f64>> = alphas
        .iter()
        .map(|a| cc[0] * a[0] + cc[1] * a[1] + cc[2] * a[2] + cc[3] * a[3])
        .collect();
    // The null space has no sign: the points must be in front of the camera.
    if pc.iter().map(|p| p.z).sum::<f64>() < 0.0 {
        pc.iter_mut().for_each(|p| *p = -*p);
    }
    let n = object.len() as f64;
    let mc = pc.iter().sum::<Vector3<f64>>() / n;
    let mw = object.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut h = Matrix3::zeros();
    for (c, w) in pc.iter().zip(object) {
        h += (c - mc) * (w.coords - mw).transpose();
    }
    let q = nearest_rotation(&h)?;
    let t = mc - q * mw;
    t.iter()
        .all(|v| v.is_finite())
        .then(|| Pose::from_parts(Translation3::from(t), q))
}

/// Sum of squared normalised reprojection errors; infinite when a point is not in front.
fn reprojection_cost(pose: &Pose, object: &[Point3<f64>], normalized: &[Point2<f64>]) -> f64 {
    let mut cost = 0.0;
    for (p, x) in object.iter().zip(normalized) {
        let pc = pose * p;
        if pc.z.is_nan() || pc.z <= 0.0 {
            return f64::INFINITY;
        }
        cost += (pc.x / pc.z - x.x).powi(2) + (pc.y / pc.z - x.y).powi(2);
    }
    cost
}

#[cfg(test)]
mod tests {
    use super::*;
    use tagtrail_geometry::Rng;
    use tagtrail_geometry::pose::from_rvec_tvec;

    fn random_pose(rng: &mut Rng) -> Pose {
        from_rvec_tvec(
            &Vector3::new(
                rng.range(-1.5, 1.5),
                rng.range(-1.5, 1.5),
                rng.range(-3.0, 3.0),
            ),
            &Vector3::new(
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(1.0, 4.0),
            ),
        )
    }

    fn cloud(rng: &mut Rng, n: usize, depth: f64) -> Vec<Point3<f64>> {
        (0..n)
            .map(|_| {
                Point3::new(
                    rng.range(-0.4, 0.4),
                    rng.range(-0.3, 0.3),
                    rng.range(-depth, depth),
                )
            })
            .collect()
    }

    fn errors(a: &Pose, b: &Pose) -> (f64, f64) {
        (
            a.rotation.angle_to(&b.rotation),
            (a.translation.vector - b.translation.vector).norm() / b.translation.vector.norm(),
        )
    }

    /// A random pose with the whole cloud well in front of the camera, and the ideal image.
    fn scene(rng: &mut Rng, n: usize, depth: f64) -> (Pose, Vec<Point3<f64>>, Vec<Point2<f64>>) {
        loop {
            let truth = random_pose(rng);
            let obj = cloud(rng, n, depth);
            if obj.iter().all(|p| (truth * p).z > 0.2) {
                let img = obj
                    .iter()
                    .map(|p| {
                        let c = truth * p;
                        Point2::new(c.x / c.z, c.y / c.z)
                    })
                    .collect();
                return (truth, obj, img);
            }
        }
    }

    #[test]
    fn exact_on_exact_data_from_four_points_up() {
        let mut rng = Rng::new(11);
        for n in [4usize, 5, 6, 7, 10, 50] {
            let (mut worst_r, mut worst_t) = (0.0f64, 0.0f64);
            for _ in 0..300 {
                let (truth, obj, img) = scene(&mut rng, n, 0.3);
                let (r, t) = errors(&epnp_pose(&obj, &img).unwrap(), &truth);
                worst_r = worst_r.max(r);
                worst_t = worst_t.max(t);
            }
            eprintln!(
                "EPnP n = {n}, exact data, 300 poses: worst rotation {worst_r:.1e} rad, translation {worst_t:.1e} relative"
            );
            assert!(
                worst_r < 1e-9 && worst_t < 1e-9,
                "n {n}: {worst_r} {worst_t}"
            );
        }
    }

    #[test]
    fn near_planar_clouds_stay_exact() {
        // Down to a thickness of 1e-6 of the width, where `solve_pnp` still calls EPnP (the
        // whitened barycentric coordinates keep the system well conditioned).
        let mut rng = Rng::new(12);
        for depth in [1e-2, 1e-4, 1e-6] {
            for n in [4usize, 6, 20] {
                let (mut worst_r, mut worst_t) = (0.0f64, 0.0f64);
                for _ in 0..200 {
                    let (truth, obj, img) = scene(&mut rng, n, depth);
                    let (r, t) = errors(&epnp_pose(&obj, &img).unwrap(), &truth);
                    worst_r = worst_r.max(r);
                    worst_t = worst_t.max(t);
                }
                eprintln!(
                    "EPnP n = {n}, depth ±{depth:.0e} m over 0.8 x 0.6 m, exact data: worst rotation {worst_r:.1e} rad, translation {worst_t:.1e} relative"
                );
                assert!(
                    worst_r < 1e-9 && worst_t < 1e-9,
                    "depth {depth} n {n}: {worst_r} {worst_t}"
                );
            }
        }
    }

    #[test]
    fn too_few_or_coplanar_points_are_errors() {
        let mut rng = Rng::new(13);
        let (_, obj, img) = scene(&mut rng, 6, 0.3);
        assert!(matches!(
            epnp_pose(&obj[..3], &img[..3]),
            Err(PoseError::TooFewPoints {
                needed: 4,
                got: 3,
                ..
            })
        ));
        let flat: Vec<Point3<f64>> = obj.iter().map(|p| Point3::new(p.x, p.y, 0.5)).collect();
        assert!(matches!(
            epnp_pose(&flat, &img),
            Err(PoseError::Degenerate { .. })
        ));
        let same = vec![Point3::new(0.1, 0.2, 0.3); 5];
        assert!(epnp_pose(&same, &img[..5]).is_err());
        let mut nan = obj.clone();
        nan[2].x = f64::NAN;
        assert_eq!(
            epnp_pose(&nan, &img),
            Err(PoseError::NotFinite { index: 2 })
        );
    }
}
