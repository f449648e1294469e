//! Sub-pixel corners as intersections of the four edge lines.
//!
//! Each edge is located along many short profiles across it. On a profile running from the
//! black border (level `B`) out to the white surround (`W`), the normalised whiteness
//! `w(s) = (I(s) − B) / (W − B)` of an ideal step at `e` integrates to `r_out − e` over
//! `[−r_in, r_out]`, and any symmetric blur or the pixels' area sampling keep that integral, so
//! `e = r_out − ∫w` is unbiased where a gradient peak or a 50 % crossing is not. A total
//! least-squares line through the edge points of a side, with outliers dropped, gives the
//! side; adjacent sides intersect at the corners.

use nalgebra::{Point2, Vector2};
use tagtrail_image::GrayImage;

use crate::config::RefineConfig;

/// Profile sampling step, px.
const STEP: f64 = 0.25;

/// Refines a clockwise (on screen) quad of a marker with `cells` cells per side. `None` when
/// an edge cannot be measured or a corner would move implausibly far.
pub fn refine_corners(
    img: &GrayImage,
    quad: &[Point2<f64>; 4],
    cells: usize,
    cfg: &RefineConfig,
) -> Option<[Point2<f64>; 4]> {
    let mut q = *quad;
    let side_len = (0..4)
        .map(|i| (q[(i + 1) % 4] - q[i]).norm())
        .fold(f64::MAX, f64::min);
    let cell = side_len / cells as f64;
    let max_shift = (0.5 * cell).max(2.0);
    for _ in 0..cfg.iterations.max(1) {
        let mut lines = [(Point2::origin(), Vector2::zeros()); 4];
        for i in 0..4 {
            lines[i] = fit_edge(img, q[i], q[(i + 1) % 4], cells, cfg)?;
        }
        let mut next = q;
        for i in 0..4 {
            // Corner i joins the side ending at it (i-1) and the side starting at it (i).
            next[i] = intersect(lines[(i + 3) % 4], lines[i])?;
        }
        q = next;
    }
    for i in 0..4 {
        if (q[i] - quad[i]).norm() > max_shift || !q[i].x.is_finite() || !q[i].y.is_finite() {
            return None;
        }
    }
    Some(q)
}

/// The edge line of side `a → b` as (point, unit direction).
fn fit_edge(
    img: &GrayImage,
    a: Point2<f64>,
    b: Point2<f64>,
    cells: usize,
    cfg: &RefineConfig,
) -> Option<(Point2<f64>, Vector2<f64>)> {
    let ab = b - a;
    let len = ab.norm();
    if len < 3.0 {
        return None;
    }
    let d = ab / len;
    // Clockwise on screen: the marker is to the right of a → b; n_out points away from it.
    let n_out = Vector2::new(d.y, -d.x);
    let cell = len / cells as f64;
    let r = (0.45 * cell).clamp(1.0, cfg.max_profile_px);
    // Black and white levels half a cell inside and outside the edge, away from both edges.
    let t0 = ((1.5 * r + 1.0) / len).clamp(0.05, 0.3);
    let k = ((len * (1.0 - 2.0 * t0)).round() as usize).clamp(6, 60);
    let mut pts: Vec<Point2<f64>> = Vec::with_capacity(k);
    for j in 0..k {
        let t = t0 + (1.0 - 2.0 * t0) * (j as f64 + 0.5) / k as f64;
        let base = a + ab * t;
        let level_off = (0.5 * cell).max(r + 0.5);
        let black = img.sample_bilinear((base - n_out * level_off).x, (base - n_out * level_off).y);
        let white = img.sample_bilinear((base + n_out * level_off).x, (base + n_out * level_off).y);
        let contrast = white - black;
        if contrast < 10.0 {
            continue;
        }
        let steps = (2.0 * r / STEP).round() as usize;
        let mut integral = 0.0;
        let mut prev = None;
        for s_i in 0..=steps {
            let s = -r + s_i as f64 * STEP;
            let p = base + n_out * s;
            let w = ((img.sample_bilinear(p.x, p.y) - black) / contrast).clamp(-0.25, 1.25);
            if let Some(pw) = prev {
                integral += 0.5 * (pw + w) * STEP;
            }
            prev = Some(w);
        }
        // The profile ends at −r + steps·STEP, which rounding may put past r.
        let e = -r + steps as f64 * STEP - integral;
        if e.abs() < r {
            pts.push(base + n_out * e);
        }
    }
    if pts.len() < 4 {
        return None;
    }
    let mut line = tls_line(&pts)?;
    // Drop points far from the first fit (a neighbouring marker or clutter in a profile).
    let res: Vec<f64> = pts.iter().map(|p| distance(*p, line)).collect();
    let mut sorted = res.clone();
    sorted.sort_by(f64::total_cmp);
    let mad = sorted[sorted.len() / 2];
    let keep: Vec<Point2<f64>> = pts
        .iter()
        .zip(&res)
        .filter(|(_, r)| **r <= 3.0 * mad + 0.05)
        .map(|(p, _)| *p)
        .collect();
    if keep.len() >= 4 && keep.len() < pts.len() {
        line = tls_line(&keep)?;
    }
    // Keep the side's direction (a → b) so that corner indexing stays put.
    if line.1.dot(&d) < 0.0 {
        line.1 = -line.1;
    }
    Some(line)
}

/// Total least-squares line: centroid and principal direction.
fn tls_line(pts: &[Point2<f64>]) -> Option<(Point2<f64>, Vector2<f64>)> {
    let n = pts.len() as f64;
    let c = pts.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in pts {
        let v = p.coords - c;
        sxx += v.x * v.x;
        sxy += v.x * v.y;
        syy += v.y * v.y;
    }
    // Angle of the principal axis of the 2x2 scatter matrix.
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let dir = Vector2::new(theta.cos(), theta.sin());
    dir.iter()
        .all(|v| v.is_finite())
        .then_some((Point2::from(c), dir))
}

fn distance(p: Point2<f64>, (c, d): (Point2<f64>, Vector2<f64>)) -> f64 {
    let v = p - c;
    (v.x * d.y - v.y * d.x).abs()
}

fn intersect(
    (p, u): (Point2<f64>, Vector2<f64>),
    (q, v): (Point2<f64>, Vector2<f64>),
) -> Option<Point2<f64>> {
    let den = u.x * v.y - u.y * v.x;
    if den.abs() < 1e-9 {
        return None;
    }
    let w = q - p;
    let t = (w.x * v.y - w.y * v.x) / den;
    Some(p + u * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A black square with exact area-coverage anti-aliasing on white.
    fn render_square(w: usize, corners: [Point2<f64>; 4], ss: usize) -> GrayImage {
        let inside = |x: f64, y: f64| {
            (0..4).all(|i| {
                let (a, b) = (corners[i], corners[(i + 1) % 4]);
                (b - a).x * (y - a.y) - (b - a).y * (x - a.x) >= 0.0
            })
        };
        let mut data = vec![0u8; w * w];
        for py in 0..w {
            for px in 0..w {
                let mut cover = 0usize;
                for sy in 0..ss {
                    for sx in 0..ss {
                        let x = px as f64 - 0.5 + (sx as f64 + 0.5) / ss as f64;
                        let y = py as f64 - 0.5 + (sy as f64 + 0.5) / ss as f64;
                        cover += inside(x, y) as usize;
                    }
                }
                let f = cover as f64 / (ss * ss) as f64;
                data[py * w + px] = (230.0 - f * 210.0).round() as u8;
            }
        }
        GrayImage::from_vec(w, w, data).unwrap()
    }

    #[test]
    fn corners_of_a_rotated_square_are_found_to_a_few_hundredths() {
        // A square with no interior cells: 1 "cell" per side makes the whole quad black.
        let c = Point2::new(40.3, 39.8);
        let ang: f64 = 0.3;
        let h = 18.0;
        let corners: [Point2<f64>; 4] = std::array::from_fn(|i| {
            let a = ang + std::f64::consts::FRAC_PI_2 * i as f64;
            let v = Vector2::new(-h, -h);
            let r = Vector2::new(v.x * a.cos() - v.y * a.sin(), v.x * a.sin() + v.y * a.cos());
            c + r
        });
        let img = render_square(80, corners, 16);
        let noisy: [Point2<f64>; 4] = std::array::from_fn(|i| corners[i] + Vector2::new(0.7, -0.6));
        let cfg = RefineConfig {
            max_profile_px: 3.0,
            ..RefineConfig::default()
        };
        let got = refine_corners(&img, &noisy, 1, &cfg).unwrap();
        for i in 0..4 {
            let err = (got[i] - corners[i]).norm();
            assert!(
                err < 0.05,
                "corner {i}: error {err:.3} px ({:?} vs {:?})",
                got[i],
                corners[i]
            );
        }
    }
}
