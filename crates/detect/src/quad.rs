//! From a closed contour to a convex quadrilateral: Douglas-Peucker approximation, then the
//! shape filters. Corners come out clockwise on screen (y down), starting anywhere.

use nalgebra::Point2;

use crate::config::QuadConfig;

/// Douglas-Peucker simplification of a closed contour with tolerance `eps` (px). Returns the
/// indices of the kept vertices in contour order.
pub fn approx_closed(contour: &[Point2<f64>], eps: f64) -> Vec<usize> {
    let n = contour.len();
    if n < 4 {
        return (0..n).collect();
    }
    // Split at the point farthest from the first, and at the point farthest from that one:
    // both are surely vertices of the simplified polygon.
    let a = farthest(contour, 0);
    let b = farthest(contour, a);
    let (i0, i1) = if a < b { (a, b) } else { (b, a) };
    let mut keep = vec![i0];
    simplify(contour, i0, i1, eps, &mut keep);
    keep.push(i1);
    simplify_wrap(contour, i1, i0, eps, &mut keep);
    keep
}

/// Recursive DP between indices `a < b` (exclusive), pushing kept indices in order.
fn simplify(c: &[Point2<f64>], a: usize, b: usize, eps: f64, keep: &mut Vec<usize>) {
    if b <= a + 1 {
        return;
    }
    let chord = Chord::new(c[a], c[b]);
    let (mut best, mut cmax) = (a, 0.0);
    for (i, p) in c.iter().enumerate().take(b).skip(a + 1) {
        let d = chord.measure(*p);
        if d > cmax {
            cmax = d;
            best = i;
        }
    }
    if chord.distance(cmax) > eps {
        simplify(c, a, best, eps, keep);
        keep.push(best);
        simplify(c, best, b, eps, keep);
    }
}

/// DP on the wrapped chain from `a` through the end of the contour back to `b`.
fn simplify_wrap(c: &[Point2<f64>], a: usize, b: usize, eps: f64, keep: &mut Vec<usize>) {
    let n = c.len();
    let chain: Vec<Point2<f64>> = (a..n).chain(0..=b).map(|i| c[i]).collect();
    let mut sub = Vec::new();
    simplify(&chain, 0, chain.len() - 1, eps, &mut sub);
    keep.extend(sub.into_iter().map(|k| (a + k) % n));
}

/// The line through `a` and `b`, for finding the point farthest from it. Its length is the same
/// for every point, so points are compared by a measure that grows with their distance (the
/// cross product; the distance to `a` for a degenerate chord) and only the largest is scaled:
/// no root and division per point.
struct Chord {
    a: Point2<f64>,
    ab: nalgebra::Vector2<f64>,
    len: f64,
}

impl Chord {
    fn new(a: Point2<f64>, b: Point2<f64>) -> Self {
        let ab = b - a;
        Chord {
            a,
            ab,
            len: ab.norm(),
        }
    }

    fn degenerate(&self) -> bool {
        self.len < 1e-12
    }

    #[inline]
    fn measure(&self, p: Point2<f64>) -> f64 {
        if self.degenerate() {
            (p - self.a).norm()
        } else {
            (self.ab.x * (p.y - self.a.y) - self.ab.y * (p.x - self.a.x)).abs()
        }
    }

    /// The distance of a point whose [`Chord::measure`] is `m`.
    fn distance(&self, m: f64) -> f64 {
        if self.degenerate() { m } else { m / self.len }
    }
}

/// The index of the point of `c` farthest from `c[from]` (the last of equals).
fn farthest(c: &[Point2<f64>], from: usize) -> usize {
    let o = c[from];
    let (mut best, mut dmax) = (0, f64::MIN);
    for (i, p) in c.iter().enumerate() {
        let d = (p - o).norm_squared();
        if d >= dmax {
            dmax = d;
            best = i;
        }
    }
    best
}

/// The quad of four extreme contour points: the farthest pair, then on each of the two
/// chains between them the point farthest from their chord. `None` unless every contour
/// point lies within `tol` of the quad's sides.
fn extreme_quad(c: &[Point2<f64>], tol: f64) -> Option<Vec<usize>> {
    let n = c.len();
    if n < 8 {
        return None;
    }
    let a = farthest(c, 0);
    let b = farthest(c, a);
    let (i0, i1) = if a < b { (a, b) } else { (b, a) };
    // Farthest from the chord (the last of equals).
    let chord = Chord::new(c[i0], c[i1]);
    let farthest_on = |range: &mut dyn Iterator<Item = usize>| -> Option<usize> {
        let mut best = None;
        let mut dmax = f64::MIN;
        for i in range {
            let d = chord.measure(c[i]);
            if d >= dmax {
                dmax = d;
                best = Some(i);
            }
        }
        best
    };
    let j = farthest_on(&mut (i0 + 1..i1))?;
    let k = farthest_on(&mut (i1 + 1..n).chain(0..i0))?;
    let mut idx = vec![i0, j, i1, k];
    idx.sort_unstable();
    let q = [c[idx[0]], c[idx[1]], c[idx[2]], c[idx[3]]];
    near_quad(c, &q, tol).then_some(idx)
}

/// A polygon of more than four vertices reduced to a quad: vertices where it hardly turns
/// are dropped, then the shortest side is replaced by the meeting point of its neighbours.
fn sides_quad(mut p: Vec<Point2<f64>>) -> Option<[Point2<f64>; 4]> {
    // Nearly straight through a vertex (a notch in a side): drop it.
    let straight = 20f64.to_radians().cos();
    let mut i = 0;
    while p.len() > 4 && i < p.len() {
        let n = p.len();
        let (a, b, c) = (p[(i + n - 1) % n], p[i], p[(i + 1) % n]);
        let (u, v) = (b - a, c - b);
        if u.dot(&v) > straight * u.norm() * v.norm() {
            p.remove(i);
        } else {
            i += 1;
        }
    }
    while p.len() > 4 {
        let n = p.len();
        let k = (0..n)
            .min_by(|&a, &b| {
                (p[(a + 1) % n] - p[a])
                    .norm()
                    .total_cmp(&(p[(b + 1) % n] - p[b]).norm())
            })
            .expect("a side");
        // Side k runs p[k] → p[k+1]; its neighbours run p[k-1] → p[k] and p[k+1] → p[k+2].
        let x = intersect(p[(k + n - 1) % n], p[k], p[(k + 1) % n], p[(k + 2) % n])?;
        let short = (p[(k + 1) % n] - p[k]).norm();
        if (x - p[k]).norm() > 3.0 * short.max(2.0) {
            return None;
        }
        p[k] = x;
        p.remove((k + 1) % n);
    }
    (p.len() == 4).then(|| [p[0], p[1], p[2], p[3]])
}

/// Opposite sides within a factor 2 of each other: a printed square seen by a camera of
/// ordinary field of view (the rendered suite's most foreshortened marker has 0.53). Only
/// the rebuilt quads are held to it: extending sides can make a trapezoid of any blob.
fn opposite_sides_alike(q: &[Point2<f64>; 4]) -> bool {
    let l: Vec<f64> = (0..4).map(|i| (q[(i + 1) % 4] - q[i]).norm()).collect();
    let alike = |a: f64, b: f64| a.min(b) >= 0.5 * a.max(b);
    alike(l[0], l[2]) && alike(l[1], l[3])
}

/// Where the line through `a, b` meets the line through `c, d`.
fn intersect(
    a: Point2<f64>,
    b: Point2<f64>,
    c: Point2<f64>,
    d: Point2<f64>,
) -> Option<Point2<f64>> {
    let (r, s) = (b - a, d - c);
    let den = r.x * s.y - r.y * s.x;
    if den.abs() < 1e-9 * r.norm() * s.norm() {
        return None;
    }
    let t = ((c - a).x * s.y - (c - a).y * s.x) / den;
    Some(a + r * t)
}

/// Every contour point within `tol` of one of the quad's sides.
fn near_quad(c: &[Point2<f64>], q: &[Point2<f64>; 4], tol: f64) -> bool {
    // Squared distances to each side, the side's terms computed once: most contour points
    // are near the first side tried (their own).
    let sides: [(Point2<f64>, nalgebra::Vector2<f64>, f64); 4] = std::array::from_fn(|s| {
        let d = q[(s + 1) % 4] - q[s];
        let l2 = d.norm_squared();
        (q[s], d, if l2 > 0.0 { 1.0 / l2 } else { 0.0 })
    });
    let tol2 = tol * tol;
    let mut last = 0;
    c.iter().all(|p| {
        (0..4).any(|k| {
            let s = (last + k) % 4;
            let (a, d, inv) = sides[s];
            let t = ((p - a).dot(&d) * inv).clamp(0.0, 1.0);
            let near = (a + d * t - p).norm_squared() <= tol2;
            if near {
                last = s;
            }
            near
        })
    })
}

/// Signed area with y down: positive when the polygon runs clockwise on screen.
pub fn signed_area(q: &[Point2<f64>]) -> f64 {
    let n = q.len();
    (0..n)
        .map(|i| q[i].x * q[(i + 1) % n].y - q[(i + 1) % n].x * q[i].y)
        .sum::<f64>()
        / 2.0
}

/// The mean of a quad's four corners.
pub(crate) fn centroid(q: &[Point2<f64>; 4]) -> Point2<f64> {
    Point2::from((q[0].coords + q[1].coords + q[2].coords + q[3].coords) / 4.0)
}

/// The contour's quad, if it is one: four DP vertices, convex, sides long enough and away
/// from the image border. `width`/`height` are the image size.
pub fn fit_quad(
    contour: &[Point2<f64>],
    cfg: &QuadConfig,
    scale: f64,
    width: usize,
    height: usize,
) -> Option<[Point2<f64>; 4]> {
    let perimeter = contour.len() as f64;
    let eps = (perimeter * cfg.approx_rate).max(1.0);
    let idx = approx_closed(contour, eps);
    let tol = (perimeter * cfg.approx_rate * 1.5).max(1.5);
    let mut q = if idx.len() == 4 {
        [
            contour[idx[0]],
            contour[idx[1]],
            contour[idx[2]],
            contour[idx[3]],
        ]
    } else {
        // Blur rounds the corners of small contours into extra vertices, and a white cell
        // next to the border notches a side: fall back to the four extreme points, or to the
        // polygon's sides merged and extended, when every contour point stays near that quad.
        match extreme_quad(contour, tol) {
            Some(e) => [contour[e[0]], contour[e[1]], contour[e[2]], contour[e[3]]],
            None if (5..=8).contains(&idx.len()) => {
                let poly: Vec<Point2<f64>> = idx.iter().map(|&i| contour[i]).collect();
                let q = sides_quad(poly)?;
                (near_quad(contour, &q, tol) && opposite_sides_alike(&q)).then_some(q)?
            }
            None => return None,
        }
    };
    let area = signed_area(&q);
    if area < 0.0 {
        q.reverse();
    }
    // Convex: every turn has the same sign.
    for i in 0..4 {
        let (a, b, c) = (q[i], q[(i + 1) % 4], q[(i + 2) % 4]);
        let cross = (b - a).x * (c - b).y - (b - a).y * (c - b).x;
        if cross <= 0.0 {
            return None;
        }
    }
    // The contour runs through pixel centres half a pixel inside the true edge.
    let min_side = (cfg.min_side_px / scale - 1.0).max(2.0) * 0.5;
    let sides: Vec<f64> = (0..4).map(|i| (q[(i + 1) % 4] - q[i]).norm()).collect();
    if sides.iter().any(|&s| s < min_side) {
        return None;
    }
    let b = cfg.min_border_distance_px / scale;
    if q.iter().any(|p| {
        p.x < b || p.y < b || p.x > width as f64 - 1.0 - b || p.y > height as f64 - 1.0 - b
    }) {
        return None;
    }
    Some(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_contour(x0: f64, y0: f64, s: usize) -> Vec<Point2<f64>> {
        let mut c = Vec::new();
        for i in 0..s {
            c.push(Point2::new(x0 + i as f64, y0));
        }
        for i in 0..s {
            c.push(Point2::new(x0 + s as f64, y0 + i as f64));
        }
        for i in 0..s {
            c.push(Point2::new(x0 + (s - i) as f64, y0 + s as f64));
        }
        for i in 0..s {
            c.push(Point2::new(x0, y0 + (s - i) as f64));
        }
        c
    }

    #[test]
    fn square_contour_gives_its_four_corners_clockwise() {
        let c = square_contour(10.0, 20.0, 30);
        let q = fit_quad(&c, &QuadConfig::default(), 1.0, 100, 100).unwrap();
        assert!(signed_area(&q) > 0.0);
        let mut xs: Vec<(f64, f64)> = q.iter().map(|p| (p.x, p.y)).collect();
        xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(
            xs,
            vec![(10.0, 20.0), (10.0, 50.0), (40.0, 20.0), (40.0, 50.0)]
        );
    }

    #[test]
    fn polygon_sides_rebuild_a_cut_corner_and_a_bent_side() {
        let p = |x: f64, y: f64| Point2::new(x, y);
        // A 40 px square with its TR corner cut off by a 4 px chamfer and a vertex on its
        // left side where the side bends by 3° (a notch the polygon approximation kept).
        let poly = vec![
            p(10.0, 10.0),
            p(46.0, 10.0),
            p(50.0, 14.0),
            p(50.0, 50.0),
            p(10.0, 50.0),
            p(9.0, 30.0),
        ];
        let q = sides_quad(poly).expect("a quad");
        let want = [p(10.0, 10.0), p(50.0, 10.0), p(50.0, 50.0), p(10.0, 50.0)];
        for w in want {
            assert!(
                q.iter().any(|c| (c - w).norm() < 1e-9),
                "corner {w:?} not in {q:?}"
            );
        }
        assert!(opposite_sides_alike(&q));
        // Extending sides makes a trapezoid of a blob: held to the square-seen-by-a-camera rule.
        let trapezoid = [p(0.0, 0.0), p(60.0, 0.0), p(40.0, 20.0), p(20.0, 20.0)];
        assert!(!opposite_sides_alike(&trapezoid));
    }

    #[test]
    fn non_quads_and_border_quads_are_rejected() {
        // A triangle.
        let mut tri = Vec::new();
        for i in 0..40 {
            tri.push(Point2::new(i as f64, 0.0));
        }
        for i in 0..40 {
            tri.push(Point2::new(40.0 - i as f64, i as f64));
        }
        for i in 0..40 {
            tri.push(Point2::new(0.0, 40.0 - i as f64));
        }
        let shifted: Vec<_> = tri
            .iter()
            .map(|p| p + nalgebra::Vector2::new(5.0, 5.0))
            .collect();
        assert!(fit_quad(&shifted, &QuadConfig::default(), 1.0, 100, 100).is_none());
        let c = square_contour(0.0, 20.0, 30);
        assert!(
            fit_quad(&c, &QuadConfig::default(), 1.0, 100, 100).is_none(),
            "touches the border"
        );
        let small = square_contour(10.0, 10.0, 3);
        assert!(
            fit_quad(&small, &QuadConfig::default(), 1.0, 100, 100).is_none(),
            "too small"
        );
    }
}
