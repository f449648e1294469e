//! Sub-pixel corners as intersections of the four edge lines.
//!
//! Each side's edge is fitted to the raw pixels of a band around it (no interpolation, so no
//! interpolation bias): intensity `I = B + C·R(n·p − ρ; σ)`, where `R` is a step blurred by a
//! Gaussian of `σ` and averaged over a square pixel (see [`ramp`]), fitted by
//! Levenberg-Marquardt over the line `(φ, ρ)`, the levels `B`, `C` and the blur `σ`. The model
//! is what a camera sees of a straight edge, so `ρ` is unbiased even for sharp axis-aligned
//! edges, and the levels come from the same fit rather than from samples that the marker's
//! inner cells or a neighbour may brighten. Adjacent sides intersect at the corners.

use nalgebra::{Point2, Vector2};
use tagtrail_image::GrayImage;

use crate::config::RefineConfig;
use crate::edge_model::{EdgeSamples, Levels, fit_edge_model};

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
    // A contour can cut a blurred corner by a few pixels on a small marker (2.6 px on a 20 px
    // DICT_7X7_50 marker in the demo); the re-read and the pattern check guard the rest.
    let max_shift = (1.5 * cell).max(3.0);
    // Each side's fitted levels and blur, the start of its next fits.
    let mut levels: [Option<Levels>; 4] = [None; 4];
    for round in 0..cfg.iterations.max(1) {
        let fits: [_; 4] =
            std::array::from_fn(|i| fit_edge(img, &q, i, cells, cfg, round == 0, None, levels[i]));
        let mut lines = [(Point2::origin(), Vector2::zeros()); 4];
        // How far any fitted line lies from the centre of its band.
        let mut recentre: f64 = 0.0;
        for i in 0..4 {
            lines[i] = match fits[i] {
                Some((p, d, off, l)) => {
                    recentre = recentre.max(off);
                    levels[i] = Some(l);
                    (p, d)
                }
                // A very oblique marker's short sides may be too short to fit (a few pixels, a
                // pixel per cell); they keep their current lines when both long sides fit, so
                // the corners are at least measured across the long sides.
                None if fits[(i + 1) % 4].is_some() && fits[(i + 3) % 4].is_some() => {
                    let d = q[(i + 1) % 4] - q[i];
                    recentre = f64::INFINITY;
                    (q[i], d / d.norm())
                }
                None => return None,
            };
        }
        let mut next = q;
        for i in 0..4 {
            // Corner i joins the side ending at it (i-1) and the side starting at it (i).
            next[i] = intersect(lines[(i + 3) % 4], lines[i])?;
        }
        let moved = (0..4).map(|i| (next[i] - q[i]).norm()).fold(0.0, f64::max);
        q = next;
        // Bands re-centred by less than a tenth of a pixel would fit the same pixels; bands
        // whose edges already lie near their centre lines (the coarse search placed them)
        // would fit nearly the same ones.
        if moved < 0.1 || recentre < RECENTRE_PX {
            break;
        }
    }
    if let Some(local) = corner_local(img, &q, cells, cfg, &levels) {
        q = local;
    } else if let Some(joint) = crate::outline::fit_outline(img, &q, cells, cfg) {
        // Small markers: their sides' ends, left out above, hold the corners.
        q = joint;
    }
    for i in 0..4 {
        if (q[i] - quad[i]).norm() > max_shift || !q[i].x.is_finite() || !q[i].y.is_finite() {
            return None;
        }
    }
    Some(q)
}

/// A second round of edge fits is skipped when every first-round line lies within this (px)
/// of its band's centre line: the bands already straddle the edges by at least a pixel
/// inside and out. (Clean sets unchanged, degraded RMSE 0.133 → 0.131 px at 1080p,
/// 3% fewer instructions; 1 px raised the degraded RMSE to 0.142.)
const RECENTRE_PX: f64 = 0.5;

/// Sides at least this long (px) are fitted again near each end for their corners.
const LOCAL_MIN_SIDE_PX: f64 = 60.0;
/// The part of each side, from its end, fitted for that end's corner.
const LOCAL_SPAN: f64 = 0.5;

/// A lens bends a long side, so its one line meets the next side's line off the corner. Each
/// corner is recomputed from the halves of its two sides nearest to it (on lines already
/// centred by the whole-side fits). `None` when a side is short or a half-fit fails.
fn corner_local(
    img: &GrayImage,
    q: &[Point2<f64>; 4],
    cells: usize,
    cfg: &RefineConfig,
    levels: &[Option<Levels>; 4],
) -> Option<[Point2<f64>; 4]> {
    if (0..4).any(|i| (q[(i + 1) % 4] - q[i]).norm() < LOCAL_MIN_SIDE_PX) {
        return None;
    }
    // halves[i] = (start half, end half) of side i → i+1.
    let mut halves = [[(Point2::origin(), Vector2::zeros()); 2]; 4];
    for (i, half) in halves.iter_mut().enumerate() {
        let line = |span| {
            fit_edge(img, q, i, cells, cfg, false, Some(span), levels[i]).map(|f| (f.0, f.1))
        };
        half[0] = line((0.0, LOCAL_SPAN))?;
        half[1] = line((1.0 - LOCAL_SPAN, 1.0))?;
    }
    let mut out = *q;
    for i in 0..4 {
        out[i] = intersect(halves[(i + 3) % 4][1], halves[i][0])?;
    }
    Some(out)
}

/// Moves each side of a quad to the steepest rise of its mean profile (a few hundred bilinear
/// samples per side, no fitting): cheap enough to try on every quad that failed to decode,
/// which is how blurred markers whose thresholded contour shrank get read.
pub fn snap_quad(
    img: &GrayImage,
    quad: &[Point2<f64>; 4],
    cells: usize,
) -> Option<[Point2<f64>; 4]> {
    let mut lines = [(Point2::origin(), Vector2::zeros()); 4];
    for i in 0..4 {
        lines[i] = snap_edge(img, quad[i], quad[(i + 1) % 4], cells, 0.15)?;
    }
    let mut out = *quad;
    for i in 0..4 {
        out[i] = intersect(lines[(i + 3) % 4], lines[i])?;
    }
    Some(out)
}

/// The line of side `a → b` moved to the steepest rise of its mean profile over `t ∈ [t0,
/// 1 − t0]`.
fn snap_edge(
    img: &GrayImage,
    a: Point2<f64>,
    b: Point2<f64>,
    cells: usize,
    t0: f64,
) -> Option<(Point2<f64>, Vector2<f64>)> {
    let Side { ab, len, d, n_out } = side_axes(a, b)?;
    let shift = coarse_edge_offset(img, a, ab, n_out, len / cells as f64, t0);
    Some((a + n_out * shift, d))
}

/// Side `a → b`: its vector, length, unit direction and outward normal (clockwise on
/// screen, the marker is to the right of a → b; the normal points away from it).
struct Side {
    ab: Vector2<f64>,
    len: f64,
    d: Vector2<f64>,
    n_out: Vector2<f64>,
}

/// `None` for a side under 3 px.
fn side_axes(a: Point2<f64>, b: Point2<f64>) -> Option<Side> {
    let ab = b - a;
    let len = ab.norm();
    if len < 3.0 {
        return None;
    }
    let d = ab / len;
    Some(Side {
        ab,
        len,
        d,
        n_out: Vector2::new(d.y, -d.x),
    })
}

/// Most pixels used per edge; longer edges are subsampled along their length.
const MAX_EDGE_SAMPLES: usize = 300;

/// The band an edge is fitted in.
pub(crate) struct Band {
    /// The cell size across the side, px.
    pub cell: f64,
    /// How far the band reaches inside, into the black border ring, px.
    pub r_in: f64,
    /// How far it reaches outside, into the white quiet zone, px.
    pub r_out: f64,
}

/// The band around side `i` of quad `q` (`q[i] → q[i+1]`, unit direction `d`, length `len`).
pub(crate) fn side_band(
    q: &[Point2<f64>; 4],
    i: usize,
    d: Vector2<f64>,
    len: f64,
    cells: usize,
    cfg: &RefineConfig,
) -> Band {
    let a = q[i];
    // The cell size across this edge: the quad's depth from it over the cells. On an oblique
    // marker it is much less than the side's length over the cells, and a band sized by the
    // latter reaches through the border ring into the inner cells.
    let depth = [q[(i + 3) % 4], q[(i + 2) % 4]]
        .iter()
        .map(|p| (p - a).dot(&Vector2::new(-d.y, d.x)))
        .fold(f64::MAX, f64::min);
    let cell = (depth.min(len) / cells as f64).max(0.0);
    // The band reaches into the black border ring (less than half a cell, so the inner white
    // cells stay out) and further out into the white quiet zone, so that both levels are seen
    // even for markers a few pixels per cell.
    let r_in = (0.45 * cell).clamp(1.0, cfg.max_profile_px);
    let r_out = (cfg.outer_band_cells * cell)
        .clamp(1.5, cfg.max_profile_px)
        .max(r_in);
    Band { cell, r_in, r_out }
}

/// The edge line of side `i` of quad `q` (`q[i] → q[i+1]`) as (point, unit direction), the
/// largest distance (px) between it and the centre line of the band it was fitted in, and the
/// fitted levels; with `span`, fitted on the part `t ∈ span` of the side only (clipped to the
/// end margins); with `start`, the fit starts from those levels (an earlier fit of the side).
#[allow(clippy::too_many_arguments)]
fn fit_edge(
    img: &GrayImage,
    q: &[Point2<f64>; 4],
    i: usize,
    cells: usize,
    cfg: &RefineConfig,
    coarse: bool,
    span: Option<(f64, f64)>,
    start: Option<Levels>,
) -> Option<(Point2<f64>, Vector2<f64>, f64, Levels)> {
    let a = q[i];
    let Side { ab, len, d, n_out } = side_axes(a, q[(i + 1) % 4])?;
    let Band { cell, r_in, r_out } = side_band(q, i, d, len, cells, cfg);
    let t0 = ((1.5 * r_out + 1.0) / len).clamp(0.05, 0.3);
    // Blur shrinks the thresholded contour; first move the side to the steepest rise of its
    // mean profile so the band is centred on the edge.
    let shift = if coarse {
        coarse_edge_offset(img, a, ab, n_out, cell, t0)
    } else {
        0.0
    };
    let a = a + n_out * shift;
    // Pixels of the band, walked line by line across the edge (rows for a mostly horizontal
    // edge, columns for a vertical one) so that the cost follows the band, not its bounding box.
    let (t_lo, t_hi) = span.map_or((t0, 1.0 - t0), |(lo, hi)| (lo.max(t0), hi.min(1.0 - t0)));
    let mut samples = EdgeSamples::default();
    band_pixels(img, a, ab, n_out, (t_lo, t_hi), r_in, r_out, &mut samples);
    if samples.len() < 8 {
        return None;
    }
    // Coordinates relative to the band's midpoint keep φ and ρ decoupled.
    let mid = a + ab * (0.5 * (t_lo + t_hi));
    samples.recentre(mid);
    let phi0 = n_out.y.atan2(n_out.x);
    let (phi, rho, levels) = fit_edge_model(&mut samples, phi0, r_in, r_out, start)?;
    let n = Vector2::new(phi.cos(), phi.sin());
    let mut dir = Vector2::new(-n.y, n.x);
    if dir.dot(&d) < 0.0 {
        dir = -dir;
    }
    let half_len = 0.5 * len * (t_hi - t_lo);
    let off = rho.abs() + (phi - phi0).sin().abs() * half_len;
    Some((mid + n * rho, dir, off, levels))
}

/// Raw pixels `(centre, value)` of the band `t ∈ [t_lo, t_hi]`, `s ∈ [−r_in, r_out]` around the
/// side `a + t·ab`, at most about `MAX_EDGE_SAMPLES` of them (lines are skipped evenly),
/// into `out`.
#[allow(clippy::too_many_arguments)]
fn band_pixels(
    img: &GrayImage,
    a: Point2<f64>,
    ab: Vector2<f64>,
    n_out: Vector2<f64>,
    (t_lo, t_hi): (f64, f64),
    r_in: f64,
    r_out: f64,
    out: &mut EdgeSamples,
) {
    let len = ab.norm();
    let d = ab / len;
    let horizontal = d.x.abs() >= d.y.abs();
    // Walk the major axis (u) line by line; the minor axis (v) spans the band on each line.
    let (ua, va, du, dv, nv, w_u, w_v) = if horizontal {
        (a.x, a.y, d.x, d.y, n_out.y, img.width(), img.height())
    } else {
        (a.y, a.x, d.y, d.x, n_out.x, img.height(), img.width())
    };
    let (u_start, u_end) = {
        let (p, q) = (ua + du * len * t_lo, ua + du * len * t_hi);
        (p.min(q), p.max(q))
    };
    let lines = (u_end - u_start).max(0.0) as usize + 1;
    // On a line the band is (r_in + r_out) / |n_v| pixels tall.
    let per_line = ((r_in + r_out) / nv.abs().max(0.3)).ceil() as usize + 2;
    let stride = (lines * per_line / MAX_EDGE_SAMPLES).max(1);
    out.clear();
    out.reserve(lines.div_ceil(stride) * per_line);
    let lo_u = u_start.ceil().max(0.0) as usize;
    let hi_u = (u_end.floor().max(-1.0) as isize).min(w_u as isize - 1);
    let mut u = lo_u as isize;
    while u <= hi_u {
        // Where the side crosses this line, and the band's extent along v.
        let v_line = va + (u as f64 - ua) * dv / du;
        let half = (r_in.max(r_out)) / nv.abs().max(0.3) + 1.0;
        let v0 = (v_line - half).floor().max(0.0) as usize;
        let v1 = ((v_line + half).ceil() as isize).min(w_v as isize - 1);
        for v in v0 as isize..=v1 {
            let (x, y) = if horizontal {
                (u as usize, v as usize)
            } else {
                (v as usize, u as usize)
            };
            let p = Point2::new(x as f64, y as f64);
            let rel = p - a;
            let t = rel.dot(&d) / len;
            let sd = rel.dot(&n_out);
            if t >= t_lo && t <= t_hi && sd >= -r_in && sd <= r_out {
                out.push(p, img.get(x, y) as f64);
            }
        }
        u += stride as isize;
    }
}

/// Offset along `n_out` (px) of the steepest dark-to-light rise of the side's profile averaged
/// along it, searched from half a cell inside to one cell outside.
fn coarse_edge_offset(
    img: &GrayImage,
    a: Point2<f64>,
    ab: Vector2<f64>,
    n_out: Vector2<f64>,
    cell: f64,
    t0: f64,
) -> f64 {
    const STEP: f64 = 0.25;
    const ALONG: usize = 10;
    // Blur moves a thresholded contour by a few pixels at most, whatever the marker size.
    let lo = -(0.5 * cell).min(3.0) - 1.0;
    let hi = cell.min(4.0) + 1.0;
    let n = ((hi - lo) / STEP) as usize + 1;
    let profile = crate::profile::side_profile(img, a, ab, n_out, (lo, STEP, n), t0, ALONG);
    // Central difference over ±0.5 px.
    let k = 2;
    let grad: Vec<f64> = (k..n - k)
        .map(|i| profile[i + k] - profile[i - k])
        .collect();
    let Some((imax, gmax)) = grad.iter().enumerate().max_by(|x, y| x.1.total_cmp(y.1)) else {
        return 0.0;
    };
    if *gmax < 5.0 {
        return 0.0;
    }
    // Parabolic peak.
    let frac = if imax > 0 && imax + 1 < grad.len() {
        let (l, c, r) = (grad[imax - 1], grad[imax], grad[imax + 1]);
        let den = l - 2.0 * c + r;
        if den.abs() > 1e-12 {
            (0.5 * (l - r) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        }
    } else {
        0.0
    };
    lo + (imax + k) as f64 * STEP + frac * STEP
}

pub(crate) fn intersect(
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

    /// A marker of `m×m` cells (black border, inner cells by `white(r, c)`) whose corners map
    /// to `ideal` after `undistort` (image → ideal plane), area-sampled with `ss²` samples.
    fn render_marker(
        size: usize,
        ideal: [Point2<f64>; 4],
        m: usize,
        white: &dyn Fn(usize, usize) -> bool,
        undistort: &dyn Fn(Point2<f64>) -> Point2<f64>,
        ss: usize,
    ) -> GrayImage {
        let mf = m as f64;
        let unit = crate::decode::grid_square(m);
        let to_grid = tagtrail_geometry::Homography::from_4_points(&ideal, &unit).unwrap();
        let mut data = vec![0u8; size * size];
        for py in 0..size {
            for px in 0..size {
                let mut dark = 0usize;
                for sy in 0..ss {
                    for sx in 0..ss {
                        let x = px as f64 - 0.5 + (sx as f64 + 0.5) / ss as f64;
                        let y = py as f64 - 0.5 + (sy as f64 + 0.5) / ss as f64;
                        let g = to_grid.apply(&undistort(Point2::new(x, y))).unwrap();
                        if g.x >= 0.0 && g.y >= 0.0 && g.x < mf && g.y < mf {
                            let (r, c) = (g.y as usize, g.x as usize);
                            let inner = r > 0 && c > 0 && r < m - 1 && c < m - 1;
                            dark += !(inner && white(r - 1, c - 1)) as usize;
                        }
                    }
                }
                let f = dark as f64 / (ss * ss) as f64;
                data[py * size + px] = (230.0 - f * 210.0).round() as u8;
            }
        }
        GrayImage::from_vec(size, size, data).unwrap()
    }

    fn assert_near(got: &[Point2<f64>; 4], want: &[Point2<f64>; 4], tol: f64) {
        for i in 0..4 {
            let err = (got[i] - want[i]).norm();
            assert!(
                err < tol,
                "corner {i}: error {err:.3} px ({:?} vs {:?})",
                got[i],
                want[i]
            );
        }
    }

    /// A marker seen nearly edge-on: 40 px long sides, 12 px across, so 2 px per cell across
    /// the long sides but 6.7 px along them. A band sized by the side's length reaches
    /// through the border ring into the white inner cells and pulls the long sides inwards.
    #[test]
    fn an_oblique_marker_is_measured_across_its_long_sides() {
        let p = |x: f64, y: f64| Point2::new(x, y);
        let corners = [p(30.2, 20.4), p(70.1, 27.3), p(66.4, 39.1), p(26.6, 32.0)];
        let checker = |r: usize, c: usize| (r + c).is_multiple_of(2);
        let img = render_marker(100, corners, 6, &checker, &|q| q, 8);
        let start: [Point2<f64>; 4] = std::array::from_fn(|i| corners[i] + Vector2::new(0.4, 0.3));
        let got = refine_corners(&img, &start, 6, &RefineConfig::default()).unwrap();
        assert_near(&got, &corners, 0.1);
    }

    /// A small sheared marker (16 px sides, 38° corners, as on a slanted surface seen
    /// obliquely): the per-side fits leave out each side's ends, which is where the acute
    /// corners are, and miss them by 0.3-0.5 px. The outline fit measures the corners too.
    #[test]
    fn a_small_sheared_markers_acute_corners_are_measured() {
        let p = |x: f64, y: f64| Point2::new(x, y);
        let corners = [
            p(39.37, 14.64),
            p(38.86, 30.31),
            p(29.14, 42.86),
            p(29.59, 27.15),
        ];
        let white = |r: usize, c: usize| (r * 3 + c) % 4 == 1;
        assert_small_marker_refines(60, corners, &white, Vector2::new(0.3, -0.3));
    }

    /// A 15 px marker seen edge-on (7 px short sides, 2.5 px per cell across): its short
    /// sides are too short for a fit of their own; the outline fit places them from the
    /// corners' pixels.
    #[test]
    fn a_small_edge_on_markers_short_sides_are_measured() {
        let p = |x: f64, y: f64| Point2::new(x, y);
        let corners = [p(20.3, 20.6), p(35.1, 23.2), p(33.9, 30.1), p(19.4, 27.4)];
        let white = |r: usize, c: usize| (r + c).is_multiple_of(3);
        assert_small_marker_refines(56, corners, &white, Vector2::new(-0.3, 0.25));
    }

    /// A 6×6-cell marker rendered at `corners` in a `size`² image, refined from corners
    /// all moved by `offset`, lands within 0.12 px.
    fn assert_small_marker_refines(
        size: usize,
        corners: [Point2<f64>; 4],
        white: &dyn Fn(usize, usize) -> bool,
        offset: Vector2<f64>,
    ) {
        let img = render_marker(size, corners, 6, white, &|q| q, 8);
        let start: [Point2<f64>; 4] = std::array::from_fn(|i| corners[i] + offset);
        let got = refine_corners(&img, &start, 6, &RefineConfig::default()).unwrap();
        assert_near(&got, &corners, 0.12);
    }

    /// Barrel distortion bends a 180 px marker's sides by ~0.5 px: the corners must come
    /// from the ends of the sides, not from the lines through their middles.
    #[test]
    fn a_lens_bent_marker_has_its_corners_at_the_ends_of_its_sides() {
        let centre = Vector2::new(260.0, 260.0);
        let (f, k) = (300.0, 0.02);
        let distort = |q: Point2<f64>| {
            let v = q.coords - centre;
            Point2::from(centre + v * (1.0 + k * v.norm_squared() / (f * f)))
        };
        let undistort = |q: Point2<f64>| {
            let v = q.coords - centre;
            let mut u = v;
            for _ in 0..30 {
                u = v / (1.0 + k * u.norm_squared() / (f * f));
            }
            Point2::from(centre + u)
        };
        let p = |x: f64, y: f64| Point2::new(x, y);
        let ideal = [
            p(45.3, 50.2),
            p(222.7, 44.6),
            p(228.1, 221.9),
            p(50.6, 227.5),
        ];
        let want = ideal.map(distort);
        let checker = |r: usize, c: usize| (r + 2 * c).is_multiple_of(3);
        let img = render_marker(280, ideal, 6, &checker, &undistort, 4);
        let start: [Point2<f64>; 4] = std::array::from_fn(|i| want[i] + Vector2::new(-0.5, 0.6));
        let got = refine_corners(&img, &start, 6, &RefineConfig::default()).unwrap();
        assert_near(&got, &want, 0.15);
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
        let img = render_marker(80, corners, 1, &|_, _| false, &|q| q, 16);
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
