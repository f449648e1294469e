//! Homographies `q ~ H p` between two planes (e.g. a marker's square and the image).

use nalgebra::{DMatrix, Matrix3, Point2, Vector3};

use crate::GeometryError;

/// A plane-to-plane projective map, normalised so that `H[(2,2)] = 1` when possible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Homography(pub Matrix3<f64>);

impl Homography {
    /// Least-squares DLT estimate from at least four pairs `src[i] → dst[i]`, with Hartley
    /// normalisation of both point sets. Errors on fewer than four pairs or collinear points.
    pub fn estimate(src: &[Point2<f64>], dst: &[Point2<f64>]) -> Result<Self, GeometryError> {
        if src.len() != dst.len() || src.len() < 4 {
            return Err(GeometryError::Degenerate(
                "a homography needs at least 4 point pairs",
            ));
        }
        let (ts, s) = normalize(src)?;
        let (td, d) = normalize(dst)?;
        let n = src.len();
        let mut a = DMatrix::<f64>::zeros(2 * n.max(5), 9);
        for i in 0..n {
            let (x, y) = (s[i].x, s[i].y);
            let (u, v) = (d[i].x, d[i].y);
            a.row_mut(2 * i)
                .copy_from_slice(&[-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u]);
            a.row_mut(2 * i + 1)
                .copy_from_slice(&[0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v]);
        }
        // The null vector of A is the eigenvector of AᵀA with the smallest eigenvalue.
        let ata = a.transpose() * &a;
        let eig = ata.symmetric_eigen();
        let (imin, _) = eig
            .eigenvalues
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .ok_or(GeometryError::Degenerate("empty system"))?;
        let h = eig.eigenvectors.column(imin);
        let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
        let inv_td = td
            .try_inverse()
            .ok_or(GeometryError::Degenerate("degenerate destination points"))?;
        let m = inv_td * hn * ts;
        if !m.iter().all(|v| v.is_finite()) || m.determinant().abs() < 1e-300 {
            return Err(GeometryError::Degenerate("points are collinear"));
        }
        let scale = if m[(2, 2)].abs() > 1e-12 {
            m[(2, 2)]
        } else {
            m.norm()
        };
        Ok(Homography(m / scale))
    }

    /// The exact homography through four point pairs (an 8x8 linear solve: much cheaper than
    /// [`estimate`](Self::estimate) in hot loops). Errors when three points are collinear.
    pub fn from_4_points(
        src: &[Point2<f64>; 4],
        dst: &[Point2<f64>; 4],
    ) -> Result<Self, GeometryError> {
        let mut a = nalgebra::SMatrix::<f64, 8, 8>::zeros();
        let mut b = nalgebra::SVector::<f64, 8>::zeros();
        for i in 0..4 {
            let (x, y, u, v) = (src[i].x, src[i].y, dst[i].x, dst[i].y);
            let r = 2 * i;
            a.row_mut(r)
                .copy_from_slice(&[x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y]);
            a.row_mut(r + 1)
                .copy_from_slice(&[0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y]);
            b[r] = u;
            b[r + 1] = v;
        }
        let h = a.lu().solve(&b).ok_or(GeometryError::Degenerate(
            "three of the four points are collinear",
        ))?;
        let m = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0);
        if !m.iter().all(|v| v.is_finite()) || m.determinant().abs() < 1e-12 * m.norm().powi(3) {
            return Err(GeometryError::Degenerate(
                "three of the four points are collinear",
            ));
        }
        Ok(Homography(m))
    }

    /// Maps a point; `None` if it goes to infinity.
    pub fn apply(&self, p: &Point2<f64>) -> Option<Point2<f64>> {
        let v = self.0 * Vector3::new(p.x, p.y, 1.0);
        (v.z.abs() > 1e-300).then(|| Point2::new(v.x / v.z, v.y / v.z))
    }

    /// The inverse map.
    pub fn inverse(&self) -> Option<Self> {
        self.0.try_inverse().map(Homography)
    }
}

/// Hartley normalisation: centroid to the origin, mean distance √2.
fn normalize(p: &[Point2<f64>]) -> Result<(Matrix3<f64>, Vec<Point2<f64>>), GeometryError> {
    let n = p.len() as f64;
    let c = p
        .iter()
        .fold(nalgebra::Vector2::zeros(), |a, q| a + q.coords)
        / n;
    let mean = p.iter().map(|q| (q.coords - c).norm()).sum::<f64>() / n;
    if !mean.is_finite() || mean <= 1e-300 {
        return Err(GeometryError::Degenerate(
            "points coincide or are not finite",
        ));
    }
    // Collinear points: the scatter matrix has a (near) zero eigenvalue.
    let (sxx, sxy, syy) = p.iter().fold((0.0, 0.0, 0.0), |(a, b, d), q| {
        let v = q.coords - c;
        (a + v.x * v.x, b + v.x * v.y, d + v.y * v.y)
    });
    let det = sxx * syy - sxy * sxy;
    if det <= 1e-12 * (sxx + syy).powi(2) {
        return Err(GeometryError::Degenerate("points are collinear"));
    }
    let s = std::f64::consts::SQRT_2 / mean;
    let t = Matrix3::new(s, 0.0, -s * c.x, 0.0, s, -s * c.y, 0.0, 0.0, 1.0);
    let out = p
        .iter()
        .map(|q| Point2::new(s * (q.x - c.x), s * (q.y - c.y)))
        .collect();
    Ok((t, out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn reproduces_its_four_points(
            a in -50.0..50.0f64, b in -50.0..50.0f64, c in -0.001..0.001f64, d in -0.001..0.001f64,
        ) {
            let truth = Homography(Matrix3::new(1.2, 0.1, a, -0.05, 0.9, b, c, d, 1.0));
            let src = [Point2::new(0.0, 0.0), Point2::new(100.0, 0.0), Point2::new(100.0, 100.0), Point2::new(0.0, 100.0)];
            let dst: Vec<_> = src.iter().map(|p| truth.apply(p).unwrap()).collect();
            let h = Homography::estimate(&src, &dst).unwrap();
            for (s, t) in src.iter().zip(&dst) {
                prop_assert!((h.apply(s).unwrap() - t).norm() < 1e-8);
            }
        }
    }

    #[test]
    fn four_point_solve_matches_the_dlt() {
        let src = [
            Point2::new(0.0, 0.0),
            Point2::new(8.0, 0.0),
            Point2::new(8.0, 8.0),
            Point2::new(0.0, 8.0),
        ];
        let dst = [
            Point2::new(10.3, 20.1),
            Point2::new(52.0, 18.7),
            Point2::new(55.2, 61.9),
            Point2::new(8.8, 58.0),
        ];
        let a = Homography::from_4_points(&src, &dst).unwrap();
        let b = Homography::estimate(&src, &dst).unwrap();
        for p in [Point2::new(4.0, 4.0), Point2::new(1.5, 7.0)] {
            assert!((a.apply(&p).unwrap() - b.apply(&p).unwrap()).norm() < 1e-9);
        }
        let line = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(2.0, 2.0),
            Point2::new(0.0, 5.0),
        ];
        assert!(Homography::from_4_points(&line, &dst).is_err());
    }

    #[test]
    fn collinear_points_are_rejected() {
        let src: Vec<_> = (0..4)
            .map(|i| Point2::new(i as f64, 2.0 * i as f64))
            .collect();
        assert!(Homography::estimate(&src, &src).is_err());
        let same = vec![Point2::new(1.0, 1.0); 4];
        assert!(Homography::estimate(&same, &same).is_err());
    }
}
