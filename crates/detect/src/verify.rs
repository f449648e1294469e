//! Whole-pattern verification of a decoded marker: every pixel well inside a uniform region of
//! the expected cell pattern must read on its side of the threshold.
//!
//! Decoding looks only at the centre of each cell, so a framed square with a finer interior
//! (a QR-like print, a fine checker, text) can read as a valid code of a dictionary that
//! corrects no bits (DICT_4X4_50 matches a random 16-bit pattern once in 330). Such a pattern
//! has edges where the marker has none; this check looks for them.

use nalgebra::{Matrix3, Point2};
use tagtrail_geometry::Homography;
use tagtrail_image::GrayImage;

use crate::decode::{DecodeFailure, grid_square, otsu, sample_cells};

/// What the pixels inside the quad say about the decoded cell pattern (the default: nothing
/// judged).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PatternCheck {
    /// Pixels far enough from every expected edge to be judged.
    pub judged: usize,
    /// Of those, how many read clearly on the wrong side of the threshold.
    pub wrong: usize,
    /// Pixels judged in the quiet-zone strip of the side where most of them read wrong.
    pub quiet_judged: usize,
    /// Of those, how many read clearly the colour of the border.
    pub quiet_wrong: usize,
}

impl PatternCheck {
    /// Whether the pixels contradict the code. On the rendered suite no true marker had a
    /// single wrong pixel, while look-alikes had 0.3–10%; a few pixels are allowed for dust,
    /// glare and JPEG ringing.
    pub fn contradicts(&self) -> bool {
        self.wrong >= MIN_WRONG_PIXELS
            && self.wrong as f64 > MAX_WRONG_FRACTION * self.judged as f64
    }

    /// Whether the strip outside one side has the border's colour. On the rendered suite and
    /// the OpenCV tutorial photos no true marker had a single wrong quiet-zone pixel; the one
    /// look-alike left in 200 clutter images (a dark blob with a leg) had 17% on one side.
    pub fn quiet_zone_contradicts(&self) -> bool {
        self.quiet_wrong >= MIN_WRONG_PIXELS
            && self.quiet_wrong as f64 > MAX_QUIET_WRONG_FRACTION * self.quiet_judged as f64
    }

    /// Why the marker is rejected, if it is: the cell pattern first, then (when
    /// `require_quiet_zone`) the quiet zone.
    pub fn rejection(&self, require_quiet_zone: bool) -> Option<DecodeFailure> {
        if self.contradicts() {
            Some(DecodeFailure::PatternMismatch)
        } else if require_quiet_zone && self.quiet_zone_contradicts() {
            Some(DecodeFailure::QuietZone)
        } else {
            None
        }
    }
}

/// Wrong pixels tolerated whatever the marker's size.
const MIN_WRONG_PIXELS: usize = 4;
/// Fraction of judged pixels allowed to be wrong.
const MAX_WRONG_FRACTION: f64 = 0.002;
/// Lattice points inside the quad, at least, once the lattice is sparser than every pixel
/// (see [`check_pattern`]); the edge guards leave ~60% of them judged, ≥ 1500, where a
/// 0.3% look-alike has ≥ 4 wrong. 8000 (points of the bounding box) rejected the same
/// look-alikes of the suite and the held-out clutter for 6% more of detection's instructions.
const PATTERN_PIXELS: f64 = 2500.0;

/// Fraction of one side's quiet-zone pixels allowed to read as the border: a finger, a cable
/// or the next marker's print may reach into the zone a little.
const MAX_QUIET_WRONG_FRACTION: f64 = 0.05;

/// Pixels closer than this to an expected edge (in pixels) are not judged: blur and the corner
/// error move the real edge by about this much.
const EDGE_GUARD_PX: f64 = 1.5;
/// ... nor closer than this fraction of a cell, for large markers with residual perspective error.
const EDGE_GUARD_CELLS: f64 = 0.18;

/// Image pixel `(x, y)` in grid coordinates through the image → grid homography `h`:
/// `(u, v, 1/w)` with `w` the projective denominator (one division per pixel).
#[inline(always)]
fn to_grid_at(h: &Matrix3<f64>, x: f64, y: f64) -> (f64, f64, f64) {
    let iw = 1.0 / (h[(2, 0)] * x + h[(2, 1)] * y + h[(2, 2)]);
    let u = (h[(0, 0)] * x + h[(0, 1)] * y + h[(0, 2)]) * iw;
    let v = (h[(1, 0)] * x + h[(1, 1)] * y + h[(1, 2)]) * iw;
    (u, v, iw)
}

/// The edge guard along grid axis `axis` (0: u, 1: v) at a pixel whose coordinate on that
/// axis is `g` and inverse denominator `iw`, in grid units and squared (no square root per
/// pixel), from the local scale: an oblique marker's cells are longer one way, and a guard
/// sized by its short side would leave a misplaced hole of the long way unjudged.
#[inline(always)]
fn guard2(h: &Matrix3<f64>, axis: usize, g: f64, iw: f64) -> f64 {
    const PX2: f64 = EDGE_GUARD_PX * EDGE_GUARD_PX;
    const CELLS2: f64 = EDGE_GUARD_CELLS * EDGE_GUARD_CELLS;
    let (gx, gy) = (h[(axis, 0)] - g * h[(2, 0)], h[(axis, 1)] - g * h[(2, 1)]);
    (PX2 * ((gx * gx + gy * gy) * (iw * iw))).max(CELLS2)
}

/// `h` scaled so that its denominator is positive at image point `p` (a homography is defined
/// up to scale; inside a quad the denominator has one sign).
fn positive_at(h: Matrix3<f64>, p: Point2<f64>) -> Matrix3<f64> {
    if h[(2, 0)] * p.x + h[(2, 1)] * p.y + h[(2, 2)] < 0.0 {
        -h
    } else {
        h
    }
}

/// The lattice columns `x0 + k·step ≤ x1` of row `y` that may lie inside the grid box
/// `u ∈ [u_lo, u_hi]`, `v ∈ [v_lo, v_hi]` of the image → grid homography `h` (denominator
/// positive there): each bound times the denominator is linear in x, so the row's span comes
/// from five half-lines, widened by a pixel since the per-pixel test stays the judge. Most of
/// a tilted marker's bounding box is outside it.
fn row_columns(
    h: &Matrix3<f64>,
    y: f64,
    (u_lo, u_hi): (f64, f64),
    (v_lo, v_hi): (f64, f64),
    (x0, x1, step): (i64, i64, i64),
) -> impl Iterator<Item = i64> {
    let (zx, z0) = (h[(2, 0)], h[(2, 1)] * y + h[(2, 2)]);
    let (ux, u0) = (h[(0, 0)], h[(0, 1)] * y + h[(0, 2)]);
    let (vx, v0) = (h[(1, 0)], h[(1, 1)] * y + h[(1, 2)]);
    let (mut lo, mut hi) = (x0 as f64, x1 as f64);
    // a·x + b ≥ 0 for each bound.
    for (a, b) in [
        (zx, z0),
        (ux - u_lo * zx, u0 - u_lo * z0),
        (u_hi * zx - ux, u_hi * z0 - u0),
        (vx - v_lo * zx, v0 - v_lo * z0),
        (v_hi * zx - vx, v_hi * z0 - v0),
    ] {
        if a > 0.0 {
            lo = lo.max(-b / a - 1.0);
        } else if a < 0.0 {
            hi = hi.min(-b / a + 1.0);
        } else if b < 0.0 {
            hi = lo - 1.0;
        }
    }
    // A NaN bound leaves the whole row (the per-pixel test then decides).
    let first = if lo > x0 as f64 {
        let k = ((lo - x0 as f64) / step as f64).ceil() as i64;
        x0 + k * step
    } else {
        x0
    };
    let last = if hi < x1 as f64 {
        hi.floor() as i64
    } else {
        x1
    };
    (first..=last).step_by(step as usize)
}

/// The pixel box `(x0, x1, y0, y1)` (inclusive) around `points`, clipped to a `w × h` image.
fn pixel_box(points: &[Point2<f64>], w: i64, h: i64) -> (i64, i64, i64, i64) {
    let lo = |f: fn(&Point2<f64>) -> f64| points.iter().map(f).fold(f64::MAX, f64::min);
    let hi = |f: fn(&Point2<f64>) -> f64| points.iter().map(f).fold(f64::MIN, f64::max);
    (
        (lo(|p| p.x).floor() as i64).max(0),
        (hi(|p| p.x).ceil() as i64).min(w - 1),
        (lo(|p| p.y).floor() as i64).max(0),
        (hi(|p| p.y).ceil() as i64).min(h - 1),
    )
}

// Neighbour bits of a cell in the pattern check, one per neighbour.
const W: u8 = 1;
const E: u8 = 2;
const N: u8 = 4;
const S: u8 = 8;
const NW: u8 = 16;
const NE: u8 = 32;
const SW: u8 = 64;
const SE: u8 = 128;
const DIAGONAL: u8 = NW | NE | SW | SE;
/// Each neighbour as (row step, column step, bit).
const NEIGHBOURS: [(i64, i64, u8); 8] = [
    (0, -1, W),
    (0, 1, E),
    (-1, 0, N),
    (1, 0, S),
    (-1, -1, NW),
    (-1, 1, NE),
    (1, -1, SW),
    (1, 1, SE),
];

/// A pixel is wrong when it is past the threshold by this fraction of the contrast: noise and
/// uneven light do not reach it, a printed edge does.
const WRONG_MARGIN: f64 = 0.15;

/// Checks the `m×m` grid (border included) read on `quad` (grid order: the quad's first corner
/// is the grid's top-left). `None` when the quad cannot be sampled.
pub fn check_pattern(img: &GrayImage, quad: &[Point2<f64>; 4], m: usize) -> Option<PatternCheck> {
    let cells = sample_cells(img, quad, m)?;
    let t = otsu(&cells);
    let (lo, hi) = cells
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let contrast = hi - lo;
    let white: Vec<bool> = cells.iter().map(|&v| v > t).collect();
    let mf = m as f64;
    let square = grid_square(m);
    // Image → grid coordinates.
    let to_grid = positive_at(
        Homography::from_4_points(quad, &square).ok()?.0,
        crate::quad::centroid(quad),
    );
    let side = (0..4)
        .map(|i| (quad[(i + 1) % 4] - quad[i]).norm())
        .fold(f64::MAX, f64::min);
    let cell_px = side / mf;
    let guard = (EDGE_GUARD_PX / cell_px).max(EDGE_GUARD_CELLS);
    if guard >= 0.5 {
        return Some(PatternCheck::default());
    }
    let (w, h) = (img.width() as i64, img.height() as i64);
    let (x0, x1, y0, y1) = pixel_box(quad, w, h);
    let data = img.as_bytes();
    let cell_white = |r: i64, c: i64| -> Option<bool> {
        (r >= 0 && c >= 0 && r < m as i64 && c < m as i64)
            .then(|| white[r as usize * m + c as usize])
    };
    // Per cell, the neighbours (bits W E N S NW NE SW SE) of the other colour or outside.
    let differs: Vec<u8> = (0..m * m)
        .map(|k| {
            let (r, c) = ((k / m) as i64, (k % m) as i64);
            let me = white[k];
            NEIGHBOURS.iter().fold(0u8, |acc, &(dr, dc, bit)| {
                if cell_white(r + dr, c + dc).is_none_or(|n| n != me) {
                    acc | bit
                } else {
                    acc
                }
            })
        })
        .collect();
    let (mut judged, mut wrong) = (0usize, 0usize);
    // A large marker is judged on every step-th pixel of every step-th row, still
    // PATTERN_PIXELS to 4·PATTERN_PIXELS lattice points inside the quad (its area, not its
    // box's, so a marker turned 45° gets as many): the rule is a fraction, and after the
    // edge guards a look-alike's 0.3% of them is still over the floor of MIN_WRONG_PIXELS.
    let area = crate::quad::signed_area(quad).abs();
    let step = ((area / PATTERN_PIXELS).sqrt() as usize).max(1);
    for y in (y0..=y1).step_by(step) {
        let span = (x0, x1, step as i64);
        for x in row_columns(&to_grid, y as f64, (0.0, mf), (0.0, mf), span) {
            let (u, v, iw) = to_grid_at(&to_grid, x as f64, y as f64);
            if !(u > 0.0 && v > 0.0 && u < mf && v < mf) {
                continue;
            }
            // u, v > 0: truncation is the floor, and cheaper (no rounding instruction on
            // baseline x86-64).
            let (c, r) = (u as i64, v as i64);
            let (fu, fv) = (u - c as f64, v - r as f64);
            let me = white[r as usize * m + c as usize];
            // Which neighbours are another colour or outside: a guard is computed only
            // along an axis where one is (each test below needs its neighbour to differ).
            let f = differs[r as usize * m + c as usize];
            if f != 0 {
                let gu2 = if f & (W | E | DIAGONAL) != 0 {
                    guard2(&to_grid, 0, u, iw)
                } else {
                    0.0
                };
                let gv2 = if f & (N | S | DIAGONAL) != 0 {
                    guard2(&to_grid, 1, v, iw)
                } else {
                    0.0
                };
                // Too near an edge of the expected pattern (a neighbour of the other colour,
                // or the outside of the marker, which may be anything)?
                let near = |bit: u8, d: f64, g2: f64| f & bit != 0 && d * d < g2;
                if near(W, fu, gu2)
                    || near(E, 1.0 - fu, gu2)
                    || near(N, fv, gv2)
                    || near(S, 1.0 - fv, gv2)
                {
                    continue;
                }
                // Diagonal neighbours matter at the corners of cells: only where the pixel is
                // within the guard of a u side and of a v side (each term of the corner test
                // is then under 1), which few pixels are.
                if f & DIAGONAL != 0 {
                    let (nu, nv) = (fu.min(1.0 - fu), fv.min(1.0 - fv));
                    let corner =
                        |bit: u8, a: f64, b: f64| f & bit != 0 && a * a / gu2 + b * b / gv2 < 1.0;
                    if nu * nu < gu2
                        && nv * nv < gv2
                        && (corner(NW, fu, fv)
                            || corner(NE, 1.0 - fu, fv)
                            || corner(SW, fu, 1.0 - fv)
                            || corner(SE, 1.0 - fu, 1.0 - fv))
                    {
                        continue;
                    }
                }
            }
            judged += 1;
            wrong += reads_wrong(data[(y * w + x) as usize], me, t, contrast) as usize;
        }
    }
    let (quiet_judged, quiet_wrong) =
        check_quiet_zone(img, quad, &to_grid, m, !white[0], t, contrast)?;
    Some(PatternCheck {
        judged,
        wrong,
        quiet_judged,
        quiet_wrong,
    })
}

/// Whether pixel value `p`, expected light (or dark), is past the threshold `t` the other way
/// by more than [`WRONG_MARGIN`] of the contrast.
#[inline(always)]
fn reads_wrong(p: u8, light: bool, t: f64, contrast: f64) -> bool {
    let p = p as f64;
    let past = if light { t - p } else { p - t };
    past > WRONG_MARGIN * contrast
}

/// How far beyond the border the quiet-zone strip reaches, in cells. A printed marker's quiet
/// zone is at least a cell wide (ours and the tutorials'); the strip stays inside it with
/// room for the corner error.
const QUIET_OUTER_CELLS: f64 = 0.75;
/// Pixels of a strip's bounding box above which the strip is read on a sparser lattice.
const QUIET_SAMPLES: f64 = 1024.0;

/// Reads the strip just outside each side of the marker, which must be the colour opposite to
/// the border (`light` true for a dark border on white). Returns (judged, wrong) of the side
/// with the largest wrong fraction. A dark blob whose outline only approximately is a quad
/// (a leg, a notch) has its border colour there.
fn check_quiet_zone(
    img: &GrayImage,
    quad: &[Point2<f64>; 4],
    to_grid: &Matrix3<f64>,
    m: usize,
    light: bool,
    t: f64,
    contrast: f64,
) -> Option<(usize, usize)> {
    let mf = m as f64;
    let square = grid_square(m);
    let to_img = Homography::from_4_points(&square, quad).ok()?;
    let q = QUIET_OUTER_CELLS;
    // A ring reaching past the horizon (the homography's denominator changing sign) is not
    // judged.
    let sign =
        |u: f64, v: f64| (to_img.0[(2, 0)] * u + to_img.0[(2, 1)] * v + to_img.0[(2, 2)]).signum();
    let outer = [(-q, -q), (mf + q, -q), (mf + q, mf + q), (-q, mf + q)];
    if outer
        .iter()
        .any(|&(u, v)| sign(u, v) != sign(mf / 2.0, mf / 2.0))
    {
        return Some((0, 0));
    }
    // Each side's strip in grid units: (u0, v0, u1, v1), and which grid axis runs across it
    // (0: u, 1: v) with the border's coordinate on that axis. Only the strip's own bounding
    // box is scanned.
    let strips = [
        ((0.0, -q, mf, 0.0), 1, 0.0),
        ((mf, 0.0, mf + q, mf), 0, mf),
        ((0.0, mf, mf, mf + q), 1, mf),
        ((-q, 0.0, 0.0, mf), 0, 0.0),
    ];
    let (w, h) = (img.width() as i64, img.height() as i64);
    let data = img.as_bytes();
    let mut worst = (0usize, 0usize);
    for ((u0, v0, u1, v1), row, edge) in strips {
        let corners: Vec<Point2<f64>> = [(u0, v0), (u1, v0), (u1, v1), (u0, v1)]
            .iter()
            .filter_map(|&(u, v)| to_img.apply(&Point2::new(u, v)))
            .collect();
        if corners.len() < 4 {
            return Some((0, 0));
        }
        let (x0, x1, y0, y1) = pixel_box(&corners, w, h);
        // A large marker's strip is read on a sparser lattice: a few hundred pixels decide.
        let area = ((x1 - x0 + 1).max(0) * (y1 - y0 + 1).max(0)) as f64;
        let step = ((area / QUIET_SAMPLES).sqrt() as usize).max(1);
        let (mut judged, mut wrong) = (0usize, 0usize);
        for y in (y0..=y1).step_by(step) {
            let span = (x0, x1, step as i64);
            for x in row_columns(to_grid, y as f64, (u0, u1), (v0, v1), span) {
                let (u, v, iw) = to_grid_at(to_grid, x as f64, y as f64);
                if !(u >= u0 && u <= u1 && v >= v0 && v <= v1) {
                    continue;
                }
                let g = if row == 0 { u } else { v };
                let depth = (g - edge).abs();
                if depth * depth < guard2(to_grid, row, g, iw) {
                    continue;
                }
                judged += 1;
                wrong += reads_wrong(data[(y * w + x) as usize], light, t, contrast) as usize;
            }
        }
        // The side with the largest wrong fraction (the most judged one among equals).
        let frac = |(j, w): (usize, usize)| w as f64 / j.max(1) as f64;
        let (f, fw) = (frac((judged, wrong)), frac(worst));
        if f > fw || (f == fw && judged > worst.0) {
            worst = (judged, wrong);
        }
    }
    Some(worst)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DetectConfig, Detector};
    use tagtrail_markers::{Dictionary, marker_image};

    /// DICT_4X4_50 id 7 at `k` px per cell on a white page, 40 px margin.
    fn page(k: usize) -> (GrayImage, [Point2<f64>; 4]) {
        let dict = Dictionary::predefined("DICT_4X4_50").unwrap();
        let m = marker_image(&dict, 7, 6 * k, 1).unwrap();
        let mut img = GrayImage::filled(6 * k + 80, 6 * k + 80, 255);
        for y in 0..6 * k {
            for x in 0..6 * k {
                img.set_pixel(40 + x, 40 + y, [m.get(x, y)]);
            }
        }
        let (a, b) = (39.5, 39.5 + (6 * k) as f64);
        let quad = [
            Point2::new(a, a),
            Point2::new(b, a),
            Point2::new(b, b),
            Point2::new(a, b),
        ];
        (img, quad)
    }

    #[test]
    fn a_true_marker_has_no_wrong_pixel() {
        let (img, quad) = page(20);
        let c = check_pattern(&img, &quad, 6).unwrap();
        // A 120 px marker is judged on every second pixel of every second row (3600
        // lattice points inside), of which the edge guards leave most.
        assert!(c.judged as f64 > 0.6 * PATTERN_PIXELS, "{c:?}");
        assert_eq!(c.wrong, 0);
        assert!(!c.contradicts());
    }

    /// A large marker turned 45° is judged on as many pixels as an upright one (the lattice
    /// step comes from the quad's area, not its box's).
    #[test]
    fn a_turned_marker_is_judged_on_enough_pixels() {
        let dict = Dictionary::predefined("DICT_4X4_50").unwrap();
        let side = 120.0;
        let m = marker_image(&dict, 7, side as usize, 1).unwrap();
        let size = 260;
        let c = Point2::new(130.0, 130.0);
        let (cos, sin) = (
            std::f64::consts::FRAC_PI_4.cos(),
            std::f64::consts::FRAC_PI_4.sin(),
        );
        // Marker point (u, v) from the centre, in px → image point.
        let to_img = |u: f64, v: f64| Point2::new(c.x + cos * u - sin * v, c.y + sin * u + cos * v);
        let mut img = GrayImage::filled(size, size, 255);
        for y in 0..size {
            for x in 0..size {
                let (dx, dy) = (x as f64 - c.x, y as f64 - c.y);
                let (u, v) = (
                    cos * dx + sin * dy + side / 2.0,
                    -sin * dx + cos * dy + side / 2.0,
                );
                if u >= 0.0 && v >= 0.0 && u < side && v < side {
                    img.set_pixel(x, y, [m.get(u as usize, v as usize)]);
                }
            }
        }
        let h = side / 2.0;
        let quad = [to_img(-h, -h), to_img(h, -h), to_img(h, h), to_img(-h, h)];
        let c = check_pattern(&img, &quad, 6).unwrap();
        assert!(c.judged as f64 > 0.6 * PATTERN_PIXELS, "{c:?}");
        assert_eq!(c.wrong, 0, "{c:?}");
    }

    /// Dark stripes painted in every white cell between the decoder's sample points and the
    /// cell edge: the cell centres still read the code, the pattern check does not.
    #[test]
    fn a_finer_pattern_between_the_samples_is_caught() {
        let k = 20;
        let (mut img, quad) = page(k);
        let dict = Dictionary::predefined("DICT_4X4_50").unwrap();
        let det = Detector::new(DetectConfig::default(), vec![dict.clone()]).unwrap();
        for r in 1..5 {
            for c in 1..5 {
                let (x0, y0) = (40 + c * k, 40 + r * k);
                if img.get(x0 + k / 2, y0 + k / 2) < 128 {
                    continue;
                }
                // Rows 0.78–0.86 of the cell: inside the judged area, outside the samples.
                for y in y0 + 16 * k / 20..y0 + 17 * k / 20 + 1 {
                    for x in x0 + 4..x0 + k - 4 {
                        img.set_pixel(x, y, [0]);
                    }
                }
            }
        }
        let cells = crate::decode::sample_cells(&img, &quad, 6).unwrap();
        let t = crate::decode::otsu(&cells);
        let read: Vec<bool> = cells.iter().map(|&v| v > t).collect();
        let clean = crate::decode::sample_cells(&page(k).0, &quad, 6).unwrap();
        let t0 = crate::decode::otsu(&clean);
        assert_eq!(read, clean.iter().map(|&v| v > t0).collect::<Vec<_>>());
        let c = check_pattern(&img, &quad, 6).unwrap();
        assert!(c.contradicts(), "{c:?}");
        let report = det.detect_report(&img);
        assert!(report.detections.is_empty(), "{:?}", report.detections);
        assert!(
            report
                .rejected
                .iter()
                .any(|r| r.reason == crate::decode::DecodeFailure::PatternMismatch)
        );
    }

    #[test]
    fn a_printed_quiet_zone_reads_light_and_inverted_dark() {
        let (img, quad) = page(10);
        let c = check_pattern(&img, &quad, 6).unwrap();
        // The strip from the guard (1.5 px) to 0.75 cell, along each side.
        assert!(c.quiet_judged >= 40, "{c:?}");
        assert_eq!(c.quiet_wrong, 0);
        let mut inv = img.clone();
        for y in 0..img.height() {
            for x in 0..img.width() {
                inv.set_pixel(x, y, [255 - img.get(x, y)]);
            }
        }
        let c = check_pattern(&inv, &quad, 6).unwrap();
        assert_eq!(c.quiet_wrong, 0, "{c:?}");
        assert!(!c.contradicts());
    }

    /// A dark leg below the bottom-left of the border (clutter_480/0160.png: a blob whose
    /// outline the quad only approximates) reaches through the quiet zone: rejected, while
    /// the same leg a cell and a half away is not seen.
    #[test]
    fn a_dark_leg_through_the_quiet_zone_is_caught() {
        let k = 4;
        let dict = Dictionary::predefined("DICT_4X4_50").unwrap();
        let det = Detector::new(DetectConfig::default(), vec![dict]).unwrap();
        let leg = |gap: usize| {
            let (mut img, _) = page(k);
            for y in 40 + 6 * k + gap..40 + 6 * k + gap + k {
                for x in 40..40 + 3 * k / 2 {
                    img.set_pixel(x, y, [0]);
                }
            }
            img
        };
        let far = det.detect_report(&leg(k + k / 2));
        assert_eq!(far.detections.len(), 1, "{:?}", far.rejected);
        assert_eq!(far.detections[0].pattern.quiet_wrong, 0);
        let near = det.detect_report(&leg(0));
        assert!(near.detections.is_empty(), "{:?}", near.detections);
        assert!(
            near.rejected
                .iter()
                .any(|r| r.reason == crate::decode::DecodeFailure::QuietZone),
            "{:?}",
            near.rejected
        );
        let mut cfg = DetectConfig::default();
        cfg.decode.require_quiet_zone = false;
        let dict = Dictionary::predefined("DICT_4X4_50").unwrap();
        let lenient = Detector::new(cfg, vec![dict]).unwrap();
        assert_eq!(lenient.detect(&leg(0)).len(), 1);
    }

    #[test]
    fn tiny_markers_are_not_judged() {
        let (img, quad) = page(2);
        let c = check_pattern(&img, &quad, 6).unwrap();
        assert_eq!(c.judged, 0);
        assert!(!c.contradicts());
    }
}
