//! Step 6: sub-pixel centre-line on the full-resolution image. Each point of a branch is
//! moved to the midpoint of the line's two edges, found on a profile across the line
//! (bilinear samples, edges where the gray level crosses halfway between ink and paper).
//! Junctions go to the least-squares intersection of their branches' centre-lines, free ends
//! to the end of the ink, and ends at a blob (a bar) to where the line starts to widen.

use nalgebra::{Matrix2, Point2, Vector2};
use tagtrail_image::GrayImage;

/// How profiles are read.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Profiler<'a> {
    pub img: &'a GrayImage,
    /// Gray level of the edge (halfway between ink and paper).
    pub level: f64,
    /// Expected half-width of the line, full-resolution pixels.
    pub half: f64,
}

/// The two edges across the line at `p` (full-resolution pixels) along unit normal `n`:
/// their offsets `(minus, plus)` from `p`, or `None` when `p` is not on ink or an edge is
/// farther than `reach`.
impl Profiler<'_> {
    pub(crate) fn edges(&self, p: Point2<f64>, n: Vector2<f64>, reach: f64) -> Option<(f64, f64)> {
        let v = |t: f64| {
            let q = p + n * t;
            self.img.sample_bilinear(q.x, q.y)
        };
        if v(0.0) >= self.level {
            return None;
        }
        let step = 0.5;
        let find = |sign: f64| -> Option<f64> {
            let mut prev = v(0.0);
            let mut t = 0.0;
            while t < reach {
                let tn = t + step;
                let cur = v(sign * tn);
                if cur >= self.level {
                    let f = (self.level - prev) / (cur - prev).max(1e-9);
                    return Some(sign * (t + f * step));
                }
                prev = cur;
                t = tn;
            }
            None
        };
        Some((find(-1.0)?, find(1.0)?))
    }

    /// The centre of the line near `p` across `n`, and the line's width there.
    pub(crate) fn centre(&self, p: Point2<f64>, n: Vector2<f64>) -> Option<(Point2<f64>, f64)> {
        let (a, b) = self.edges(p, n, 3.0 * self.half)?;
        Some((p + n * ((a + b) / 2.0), b - a))
    }
}

/// A centre-line point with the line's width there.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Refined {
    pub p: Point2<f64>,
    pub width: f64,
    /// Distance along the branch from its first node, full pixels.
    pub s: f64,
}

/// Resamples a polyline every `step` and refines each point (full-resolution pixels).
/// Points within `clear_a` of the first node or `clear_b` of the last are left out (profiles
/// there cross the other branches of a junction), as are points whose width is not within
/// 30 % of `2 · half`.
pub(crate) fn refine_branch(
    prof: &Profiler,
    pts: &[Point2<f64>],
    step: f64,
    clear_a: f64,
    clear_b: f64,
) -> (Vec<Refined>, usize) {
    let cum = crate::graph::cumulative(pts);
    let total = *cum.last().unwrap_or(&0.0);
    let at = |s: f64| -> (Point2<f64>, Vector2<f64>) {
        let s = s.clamp(0.0, total);
        let i = cum.partition_point(|&c| c <= s).clamp(1, pts.len() - 1) - 1;
        let d = pts[i + 1] - pts[i];
        let l = d.norm().max(1e-12);
        (pts[i] + d * ((s - cum[i]) / l), d / l)
    };
    let mut out = Vec::new();
    let mut rejected = 0;
    let mut s = clear_a.max(step / 2.0);
    let tan_span = 4.0 * prof.half;
    while s < total - clear_b {
        let (p, _) = at(s);
        // Tangent over a span of about two line widths, for a stable normal.
        let (a, _) = at(s - tan_span / 2.0);
        let (b, _) = at(s + tan_span / 2.0);
        let t = (b - a).try_normalize(1e-12).unwrap_or_else(|| at(s).1);
        let n = Vector2::new(-t.y, t.x);
        match prof.centre(p, n) {
            Some((c, w)) if (w - 2.0 * prof.half).abs() <= 0.3 * 2.0 * prof.half => {
                // Once more from the corrected point: the profile is then centred.
                let (c, w) = prof.centre(c, n).unwrap_or((c, w));
                out.push(Refined { p: c, width: w, s });
            }
            _ => rejected += 1,
        }
        s += step;
    }
    (out, rejected)
}

/// Restores sharp corners: where profiles were rejected inside a branch (at the apex of a
/// V or a cusp the profile across one leg runs into the other), the centre-lines of the two
/// legs, fitted over `fit` on each side of the gap, meet at the corner's centre-line vertex.
/// The vertex is inserted when the legs turn by more than 20° and it lies within reach of
/// the gap; otherwise the gap stays a chord. The line width next to the gap is left out of
/// the fits (the outer edge of the corner disturbs those profiles).
pub(crate) fn fill_corners(rf: &mut Vec<Refined>, step: f64, fit: f64, width: f64) -> usize {
    let mut out: Vec<Refined> = Vec::with_capacity(rf.len());
    let mut filled = 0;
    for i in 0..rf.len() {
        out.push(rf[i]);
        if i + 1 == rf.len() || rf[i + 1].s - rf[i].s <= 1.5 * step {
            continue;
        }
        let (s0, s1) = (rf[i].s, rf[i + 1].s);
        let before: Vec<Point2<f64>> = rf[..=i]
            .iter()
            .filter(|r| r.s >= s0 - fit && r.s <= s0 - width / 2.0)
            .map(|r| r.p)
            .collect();
        let after: Vec<Point2<f64>> = rf[i + 1..]
            .iter()
            .filter(|r| r.s <= s1 + fit && r.s >= s1 + width / 2.0)
            .map(|r| r.p)
            .collect();
        let (Some(a), Some(b)) = (fit_line(&before), fit_line(&after)) else {
            continue;
        };
        if before.len() < 3 || after.len() < 3 || a.1.dot(&b.1) > 20f64.to_radians().cos() {
            continue;
        }
        if let Some(v) = intersect(&[a, b]) {
            let reach = (s1 - s0) + fit;
            if (v - rf[i].p).norm() <= reach && (v - rf[i + 1].p).norm() <= reach {
                out.push(Refined {
                    p: v,
                    width: f64::NAN,
                    s: (s0 + s1) / 2.0,
                });
                filled += 1;
            }
        }
    }
    *rf = out;
    filled
}

/// Least-squares intersection of lines `(point, unit direction)`; `None` when they are
/// (nearly) parallel.
pub(crate) fn intersect(lines: &[(Point2<f64>, Vector2<f64>)]) -> Option<Point2<f64>> {
    let mut a = Matrix2::zeros();
    let mut b = Vector2::zeros();
    for (p, d) in lines {
        let n = Vector2::new(-d.y, d.x);
        let nn = n * n.transpose();
        a += nn;
        b += nn * p.coords;
    }
    let det = a.determinant();
    if lines.len() < 2 || det.abs() < 0.05 * (a.trace() * a.trace() / 4.0) {
        return None;
    }
    a.try_inverse().map(|inv| Point2::from(inv * b))
}

/// A line through points (principal direction), oriented from the first to the last.
pub(crate) fn fit_line(pts: &[Point2<f64>]) -> Option<(Point2<f64>, Vector2<f64>)> {
    if pts.len() < 2 {
        return None;
    }
    let c = pts.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / pts.len() as f64;
    let mut m = Matrix2::zeros();
    for p in pts {
        let d = p.coords - c;
        m += d * d.transpose();
    }
    let e = m.symmetric_eigen();
    let k = if e.eigenvalues[0] > e.eigenvalues[1] {
        0
    } else {
        1
    };
    let mut d: Vector2<f64> = e.eigenvectors.column(k).into();
    if d.dot(&(pts[pts.len() - 1] - pts[0])) < 0.0 {
        d = -d;
    }
    Some((Point2::from(c), d))
}

/// A branch's centre-line near a junction, as a parabola in a local frame:
/// `C(u) = o + u·t + (a + b·u + c·u²)·n`, so a curved branch (a circle meeting a line) is
/// extrapolated to the junction along its curvature, not along a chord.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Curve {
    o: Point2<f64>,
    t: Vector2<f64>,
    n: Vector2<f64>,
    k: [f64; 3],
}

impl Curve {
    /// Least-squares parabola through points (at least 5; a line through fewer).
    pub(crate) fn fit(pts: &[Point2<f64>]) -> Option<Self> {
        let (o, t) = fit_line(pts)?;
        let n = Vector2::new(-t.y, t.x);
        let mut k = [0.0; 3];
        if pts.len() >= 5 {
            let mut a = nalgebra::Matrix3::<f64>::zeros();
            let mut b = nalgebra::Vector3::<f64>::zeros();
            for p in pts {
                let u = (p - o).dot(&t);
                let v = (p - o).dot(&n);
                let r = nalgebra::Vector3::new(1.0, u, u * u);
                a += r * r.transpose();
                b += r * v;
            }
            if let Some(x) = a.try_inverse().map(|inv| inv * b) {
                k = [x[0], x[1], x[2]];
            }
        }
        Some(Curve { o, t, n, k })
    }

    fn at(&self, u: f64) -> Point2<f64> {
        self.o + self.t * u + self.n * (self.k[0] + self.k[1] * u + self.k[2] * u * u)
    }

    fn d(&self, u: f64) -> Vector2<f64> {
        self.t + self.n * (self.k[1] + 2.0 * self.k[2] * u)
    }

    /// The tangent line at the curve's point nearest to `x`.
    fn tangent_near(&self, x: Point2<f64>) -> (Point2<f64>, Vector2<f64>) {
        let mut u = (x - self.o).dot(&self.t);
        for _ in 0..6 {
            let (c, d) = (self.at(u), self.d(u));
            let dd = self.n * (2.0 * self.k[2]);
            let g = (c - x).dot(&d);
            let h = d.dot(&d) + (c - x).dot(&dd);
            if h.abs() < 1e-12 {
                break;
            }
            u -= g / h;
        }
        (self.at(u), self.d(u).normalize())
    }
}

/// The junction where the curves meet: the point whose distances to all of them are least,
/// by intersecting their tangents at the points nearest to the current estimate.
pub(crate) fn meet(curves: &[Curve], start: Point2<f64>) -> Option<Point2<f64>> {
    let mut x = start;
    for _ in 0..10 {
        let lines: Vec<(Point2<f64>, Vector2<f64>)> =
            curves.iter().map(|c| c.tangent_near(x)).collect();
        let next = intersect(&lines)?;
        let done = (next - x).norm() < 1e-6;
        x = next;
        if done {
            break;
        }
    }
    Some(x)
}

/// Marches from `p` along `dir` (full pixels) to the end of the line: where the ink stops
/// (a free end), or, past `skip` (the crossing lines of a junction), where the line widens
/// beyond 1.3 times its width (a blob such as a bar).
pub(crate) fn find_end(
    prof: &Profiler,
    p: Point2<f64>,
    dir: Vector2<f64>,
    skip: f64,
    max: f64,
) -> Point2<f64> {
    let n = Vector2::new(-dir.y, dir.x);
    let step = (prof.half / 20.0).max(0.25);
    let mut t = 0.0;
    let mut last = p;
    let mut prev_v = prof.img.sample_bilinear(p.x, p.y);
    while t < max {
        t += step;
        let q = p + dir * t;
        let v = prof.img.sample_bilinear(q.x, q.y);
        if v >= prof.level {
            let f = (prof.level - prev_v) / (v - prev_v).max(1e-9);
            return p + dir * (t - step + f * step);
        }
        if t > skip {
            match prof.edges(q, n, 4.0 * prof.half) {
                Some((a, b)) if b - a <= 1.3 * 2.0 * prof.half => last = q,
                _ => return last,
            }
        } else {
            last = q;
        }
        prev_v = v;
    }
    last
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_finds_the_centre_of_a_band() {
        // A dark band from x = 20.3 to x = 31.7 (area-sampled edges), on white.
        let (w, h) = (60, 20);
        let mut data = vec![255u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let (lo, hi) = (x as f64 - 0.5, x as f64 + 0.5);
                let cover = (hi.min(31.7) - lo.max(20.3)).clamp(0.0, 1.0);
                data[y * w + x] = (255.0 * (1.0 - cover)).round() as u8;
            }
        }
        let img = GrayImage::from_vec(w, h, data).unwrap();
        let prof = Profiler {
            img: &img,
            level: 127.5,
            half: 5.7,
        };
        let (c, width) = prof.centre(Point2::new(24.0, 10.0), Vector2::x()).unwrap();
        assert!((c.x - 26.0).abs() < 0.02, "{c}");
        // Linear interpolation of area-sampled edges puts each 50 % crossing up to 0.1 px
        // inside the band, symmetrically: the centre is exact, the width a little short.
        assert!((width - 11.4).abs() < 0.2, "{width}");
        let e = find_end(&prof, Point2::new(26.0, 10.0), Vector2::y(), 0.0, 30.0);
        assert!(e.y > 18.0, "the band runs to the border: {e}");
        let x = intersect(&[
            (Point2::new(0.0, 1.0), Vector2::x()),
            (Point2::new(2.0, 0.0), Vector2::y()),
        ])
        .unwrap();
        assert!((x - Point2::new(2.0, 1.0)).norm() < 1e-12);
        assert!(
            intersect(&[
                (Point2::new(0.0, 1.0), Vector2::x()),
                (Point2::new(2.0, 0.0), Vector2::x())
            ])
            .is_none()
        );
    }
}
