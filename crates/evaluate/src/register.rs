//! Registration: the similarity transform (scale, rotation, shift) that best lays the trace
//! onto the line, so a judge can tell a robot that ran beside the line from an ideal file
//! drawn in another frame.
//!
//! Robust point-to-line ICP. With `a = s cos θ`, `b = s sin θ`, the transform
//! `p' = [a -b; b a] p + t` is linear in `(a, b, tx, ty)`, and so is the distance of `p'` to
//! the tangent line at its nearest track point `q` (normal `n`):
//! `r = n · (p' - q)`. Each iteration finds the nearest points for the current transform and
//! solves the weighted linear least squares exactly (Tukey weights on the distance; samples
//! farther than the fit radius are left out). Where the nearest point is a corner of the
//! polyline the residual is the full 2-D difference instead.

use nalgebra::{Matrix4, Point2, Vector2, Vector4};
use serde::Serialize;

use crate::config::RegistrationConfig;
use crate::graph::TrackGraph;
use crate::index::SegmentIndex;

/// `p' = scale · R(rotation) · p + translation`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Similarity {
    /// Scale factor.
    pub scale: f64,
    /// Rotation, radians counter-clockwise.
    pub rotation: f64,
    /// Shift, metres.
    pub translation: [f64; 2],
}

/// The result of a fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RegistrationFit {
    /// Trace frame to track frame.
    pub transform: Similarity,
    /// Samples that entered the last iteration with non-zero weight.
    pub samples_used: usize,
    /// Mean distance of the used samples to the line before the fit, metres.
    pub mean_before_m: f64,
    /// The same after the fit, metres.
    pub mean_after_m: f64,
    /// The largest displacement the transform makes over the track's bounding box, metres.
    pub max_shift_m: f64,
    /// True when `max_shift_m` exceeds the warning threshold.
    pub warn: bool,
}

impl Similarity {
    /// The identity.
    pub fn identity() -> Self {
        Similarity {
            scale: 1.0,
            rotation: 0.0,
            translation: [0.0, 0.0],
        }
    }

    /// Maps a point.
    pub fn apply(&self, p: Point2<f64>) -> Point2<f64> {
        let (s, c) = self.rotation.sin_cos();
        let (a, b) = (self.scale * c, self.scale * s);
        Point2::new(
            a * p.x - b * p.y + self.translation[0],
            b * p.x + a * p.y + self.translation[1],
        )
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Self {
        let inv = Similarity {
            scale: 1.0 / self.scale,
            rotation: -self.rotation,
            translation: [0.0, 0.0],
        };
        let t = inv.apply(Point2::new(self.translation[0], self.translation[1]));
        Similarity {
            translation: [-t.x, -t.y],
            ..inv
        }
    }

    /// Largest displacement `|T(p) - p|` over the box `lo..hi` (attained at a corner, since
    /// the displacement is affine in `p`).
    pub fn max_shift(&self, lo: Point2<f64>, hi: Point2<f64>) -> f64 {
        [lo, hi, Point2::new(lo.x, hi.y), Point2::new(hi.x, lo.y)]
            .iter()
            .map(|p| (self.apply(*p) - p).norm())
            .fold(0.0, f64::max)
    }
}

/// Fits the similarity that lays `positions` (except `ignore`d ones) onto the track.
/// `None` when fewer than 10 samples lie within the fit radius.
pub fn fit_similarity(
    graph: &TrackGraph,
    index: &SegmentIndex,
    positions: &[Point2<f64>],
    ignore: &[bool],
    cfg: &RegistrationConfig,
) -> Option<RegistrationFit> {
    let usable: Vec<Point2<f64>> = positions
        .iter()
        .zip(ignore)
        .filter(|(_, ig)| !**ig)
        .map(|(p, _)| *p)
        .collect();
    let step = usable.len().div_ceil(cfg.max_samples).max(1);
    let pts: Vec<Point2<f64>> = usable.iter().step_by(step).copied().collect();
    if pts.len() < 10 {
        return None;
    }
    // Work around the centroid so the normal equations are well conditioned.
    let c = pts.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / pts.len() as f64;
    let u: Vec<Vector2<f64>> = pts.iter().map(|p| p.coords - c).collect();
    let mut x = Vector4::new(1.0, 0.0, c.x, c.y); // (a, b, t'x, t'y) with p' = A u + t'
    let mut before: Option<f64> = None;
    let mut used = 0;
    let mut mean_after = 0.0;
    let r2 = cfg.fit_radius_m.powi(2);
    for _ in 0..cfg.iterations.max(1) {
        let mut ata = Matrix4::<f64>::zeros();
        let mut atb = Vector4::<f64>::zeros();
        let (mut sum_d, mut n_d) = (0.0, 0usize);
        used = 0;
        for ui in &u {
            let p = Point2::new(
                x[0] * ui.x - x[1] * ui.y + x[2],
                x[1] * ui.x + x[0] * ui.y + x[3],
            );
            let Some(q) = index.nearest_within(p) else {
                continue;
            };
            let q = &q;
            if q.distance * q.distance > r2 {
                continue;
            }
            sum_d += q.distance;
            n_d += 1;
            let w = tukey(q.distance, cfg.robust_m);
            if w == 0.0 {
                continue;
            }
            used += 1;
            let (n, corner) = index.normal_at(graph, q);
            let rows: Vec<(Vector4<f64>, f64)> = if corner {
                vec![
                    (Vector4::new(ui.x, -ui.y, 1.0, 0.0), q.point.x),
                    (Vector4::new(ui.y, ui.x, 0.0, 1.0), q.point.y),
                ]
            } else {
                vec![(
                    Vector4::new(n.x * ui.x + n.y * ui.y, n.y * ui.x - n.x * ui.y, n.x, n.y),
                    n.dot(&q.point.coords),
                )]
            };
            for (j, rhs) in rows {
                ata += j * j.transpose() * w;
                atb += j * (rhs * w);
            }
        }
        let mean = if n_d > 0 { sum_d / n_d as f64 } else { 0.0 };
        before.get_or_insert(mean);
        mean_after = mean;
        if used < 10 {
            return None;
        }
        // A tiny ridge keeps a straight-line-only trace (sliding along is free) solvable.
        let ridge = 1e-9 * ata.trace().max(1e-12);
        let lhs = ata + Matrix4::identity() * ridge;
        let rhs = atb + x * ridge;
        let next = lhs.cholesky().map(|ch| ch.solve(&rhs))?;
        let change = (next - x).abs().max();
        x = next;
        if change < 1e-6 {
            break;
        }
    }
    let scale = (x[0] * x[0] + x[1] * x[1]).sqrt();
    let rotation = x[1].atan2(x[0]);
    // t = t' - A c
    let t = Vector2::new(
        x[2] - (x[0] * c.x - x[1] * c.y),
        x[3] - (x[1] * c.x + x[0] * c.y),
    );
    let transform = Similarity {
        scale,
        rotation,
        translation: [t.x, t.y],
    };
    let (lo, hi) = graph.bounds();
    let max_shift_m = transform.max_shift(lo, hi);
    Some(RegistrationFit {
        transform,
        samples_used: used,
        mean_before_m: before.unwrap_or(0.0),
        mean_after_m: mean_after,
        max_shift_m,
        warn: max_shift_m > cfg.warn_m,
    })
}

/// Tukey's biweight.
fn tukey(r: f64, c: f64) -> f64 {
    let u = r / c;
    if u.abs() >= 1.0 {
        0.0
    } else {
        (1.0 - u * u).powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::GraphOptions;
    use crate::graph::tests::square;

    #[test]
    fn a_known_similarity_is_recovered() {
        let g = TrackGraph::from_track(&square(), None, GraphOptions::default()).unwrap();
        let idx = SegmentIndex::new(&g, 0.08);
        // Points on the track, then moved into a "trace frame" by the inverse of the truth.
        let truth = Similarity {
            scale: 1.005,
            rotation: 0.004,
            translation: [0.012, -0.02],
        };
        let inv = truth.inverse();
        let mut pts = Vec::new();
        for b in g.branches() {
            let n = (b.length() / 0.01) as usize;
            for i in 0..=n {
                pts.push(inv.apply(b.point_at(b.length() * i as f64 / n as f64)));
            }
        }
        let ig = vec![false; pts.len()];
        let cfg = RegistrationConfig {
            max_samples: 10_000,
            iterations: 30,
            ..Default::default()
        };
        let fit = fit_similarity(&g, &idx, &pts, &ig, &cfg).unwrap();
        let f = fit.transform;
        assert!((f.scale - truth.scale).abs() < 1e-5, "{f:?}");
        assert!((f.rotation - truth.rotation).abs() < 1e-5, "{f:?}");
        assert!(
            (f.translation[0] - truth.translation[0]).abs() < 1e-4,
            "{f:?}"
        );
        assert!(
            (f.translation[1] - truth.translation[1]).abs() < 1e-4,
            "{f:?}"
        );
        assert!(fit.warn && fit.mean_after_m < 1e-4, "{fit:?}");
        let p = Point2::new(0.3, 0.7);
        assert!((inv.apply(truth.apply(p)) - p).norm() < 1e-12);
    }
}
