//! A route along a layout's track: a chain of branches driven end to end, as one polyline
//! parameterised by distance. The heading at a point is the direction of the chord over
//! ±[`HEADING_WINDOW`], so a robot turns smoothly through the polyline's vertices.

use nalgebra::Point2;
use tagtrail_markers::layout::Track;

use crate::error::RenderError;

/// Spacing of the polyline along arcs, metres.
const SAMPLE_STEP: f64 = 0.002;
/// Half-length of the chord that gives the heading, metres.
pub const HEADING_WINDOW: f64 = 0.01;

/// A route as a polyline with its cumulative length.
#[derive(Debug, Clone)]
pub struct Route {
    points: Vec<Point2<f64>>,
    cumulative: Vec<f64>,
}

impl Route {
    /// Chains the branches `branches` (indices into `track.paths`). Each branch is driven from
    /// the node where the previous one ended (its `from`, or its `to` when it is driven
    /// backwards); the first is driven forwards unless only its `from` meets the second.
    pub fn from_track(track: &Track, branches: &[usize]) -> Result<Route, RenderError> {
        if branches.is_empty() {
            return Err(RenderError::Sequence("the route names no branch".into()));
        }
        let path = |k: usize| {
            track.paths.get(k).ok_or_else(|| {
                RenderError::Sequence(format!(
                    "branch {k} does not exist (the track has {} branches)",
                    track.paths.len()
                ))
            })
        };
        let mut points: Vec<Point2<f64>> = Vec::new();
        let mut node: Option<u32> = None;
        for (n, &k) in branches.iter().enumerate() {
            let b = path(k)?;
            let reversed = match node {
                None => match branches.get(1) {
                    Some(&next) => {
                        let nb = path(next)?;
                        let meets = |x: u32| nb.from == x || nb.to == x;
                        !meets(b.to) && meets(b.from)
                    }
                    None => false,
                },
                Some(at) if b.from == at => false,
                Some(at) if b.to == at => true,
                Some(at) => {
                    return Err(RenderError::Sequence(format!(
                        "route step {n}: branch {k} ({} -> {}) does not start or end at node {at}",
                        b.from, b.to
                    )));
                }
            };
            let mut pts = b.polyline(SAMPLE_STEP);
            if reversed {
                pts.reverse();
            }
            node = Some(if reversed { b.from } else { b.to });
            for p in pts {
                if points.last().is_none_or(|q| (q - p).norm() > 1e-12) {
                    points.push(p);
                }
            }
        }
        Self::from_polyline(points)
    }

    /// A route through explicit points (layout plane, metres), driven in order.
    pub fn from_points(points: &[[f64; 2]]) -> Result<Route, RenderError> {
        let mut pts: Vec<Point2<f64>> = Vec::with_capacity(points.len());
        for (i, p) in points.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(RenderError::Sequence(format!(
                    "motion.path point {i} is not finite: {p:?}"
                )));
            }
            let p = Point2::new(p[0], p[1]);
            if pts.last().is_none_or(|q| (q - p).norm() > 1e-12) {
                pts.push(p);
            }
        }
        Self::from_polyline(pts)
    }

    fn from_polyline(points: Vec<Point2<f64>>) -> Result<Route, RenderError> {
        if points.len() < 2 {
            return Err(RenderError::Sequence("the route has no length".into()));
        }
        let mut cumulative = Vec::with_capacity(points.len());
        let mut s = 0.0;
        cumulative.push(0.0);
        for w in points.windows(2) {
            s += (w[1] - w[0]).norm();
            cumulative.push(s);
        }
        Ok(Route { points, cumulative })
    }

    /// Total length, metres.
    pub fn length(&self) -> f64 {
        *self.cumulative.last().unwrap_or(&0.0)
    }

    /// The point at distance `s` (clamped to the route).
    pub fn point_at(&self, s: f64) -> Point2<f64> {
        let s = s.clamp(0.0, self.length());
        let i = self
            .cumulative
            .partition_point(|&c| c <= s)
            .clamp(1, self.points.len() - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let span = self.cumulative[i] - self.cumulative[i - 1];
        let t = if span > 0.0 {
            (s - self.cumulative[i - 1]) / span
        } else {
            0.0
        };
        a + (b - a) * t
    }

    /// The point at `s` and the heading there (radians from +x, counter-clockwise).
    pub fn pose_at(&self, s: f64) -> (Point2<f64>, f64) {
        let d = self.point_at(s + HEADING_WINDOW) - self.point_at(s - HEADING_WINDOW);
        (self.point_at(s), d.y.atan2(d.x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tagtrail_markers::builtin::builtin_arena;

    #[test]
    fn explicit_points_make_a_route() {
        let r = Route::from_points(&[[0.0, 0.0], [0.3, 0.0], [0.3, 0.4]]).unwrap();
        assert!((r.length() - 0.7).abs() < 1e-12);
        assert!((r.point_at(0.5) - Point2::new(0.3, 0.2)).norm() < 1e-12);
        let (_, h) = r.pose_at(0.6);
        assert!((h - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert!(Route::from_points(&[[0.0, 0.0]]).is_err());
        assert!(Route::from_points(&[[0.0, 0.0], [f64::NAN, 1.0]]).is_err());
    }

    #[test]
    fn branches_chain_and_reverse_where_needed() {
        let track = builtin_arena().track.unwrap();
        // 1→2, 2→3, right half of the loop 3→4, then the left half driven back 4→3.
        let r = Route::from_track(&track, &[0, 1, 2, 3]).unwrap();
        assert!((r.point_at(0.0) - Point2::new(0.30, 0.25)).norm() < 1e-12);
        let end = r.point_at(r.length());
        assert!(
            (end - Point2::new(1.50, 0.95)).norm() < 1e-9,
            "back at node 3: {end}"
        );
        // Along the first straight the heading is +x.
        let (p, h) = r.pose_at(0.5);
        assert!((p - Point2::new(0.80, 0.25)).norm() < 1e-12 && h.abs() < 1e-12);
        // The first straight is 0.9 m and the quarter arc π·0.3/2.
        let s = 0.9 + std::f64::consts::PI * 0.3 / 2.0 + 0.2;
        let (_, h) = r.pose_at(s);
        assert!(
            (h - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
            "going up: {h}"
        );
        assert!(Route::from_track(&track, &[0, 5]).is_err());
        assert!(Route::from_track(&track, &[]).is_err());
        assert!(Route::from_track(&track, &[99]).is_err());
    }
}
