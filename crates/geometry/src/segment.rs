//! Point-to-segment queries, shared by the layout painter, the quad fitter and the judge's
//! map matching.

use nalgebra::Point2;

/// Distance from `p` to the segment `a`–`b`, and the fraction `t ∈ [0, 1]` of the closest
/// point `a + t·(b − a)` (0 for a degenerate segment).
pub fn closest_on_segment(p: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> (f64, f64) {
    let d = b - a;
    let l2 = d.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a + d * t - p).norm(), t)
}

/// Distance from `p` to the segment `a`–`b`.
pub fn segment_distance(p: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> f64 {
    closest_on_segment(p, a, b).0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_beyond_and_degenerate() {
        let (a, b) = (Point2::new(0.0, 0.0), Point2::new(2.0, 0.0));
        assert_eq!(closest_on_segment(Point2::new(1.0, 1.0), a, b), (1.0, 0.5));
        assert_eq!(closest_on_segment(Point2::new(5.0, 4.0), a, b), (5.0, 1.0));
        assert_eq!(closest_on_segment(Point2::new(0.0, 3.0), a, a), (3.0, 0.0));
    }
}
