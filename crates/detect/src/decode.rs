//! Reading a quad's cell grid: perspective sampling of each cell's centre region, an Otsu
//! split of the cell means, the black-border check, then identification (closest code).

use nalgebra::Point2;
use tagtrail_geometry::Homography;
use tagtrail_image::GrayImage;
use tagtrail_markers::Dictionary;

use crate::config::DecodeConfig;

/// Samples per cell along each axis; they cover the central half of the cell, so a corner
/// error of a quarter cell still reads the right cell.
const SAMPLES: usize = 3;

/// The corners TL, TR, BR, BL of an `m×m` cell grid in cell units.
pub(crate) fn grid_square(m: usize) -> [Point2<f64>; 4] {
    let mf = m as f64;
    [
        Point2::new(0.0, 0.0),
        Point2::new(mf, 0.0),
        Point2::new(mf, mf),
        Point2::new(0.0, mf),
    ]
}

/// The grid coordinates `(u, v)` of every sample of an `m×m` grid, row-major by cell and
/// within it.
fn grid_points(m: usize) -> (Vec<f64>, Vec<f64>) {
    let mut pts = (Vec::new(), Vec::new());
    for r in 0..m {
        for c in 0..m {
            for sy in 0..SAMPLES {
                for sx in 0..SAMPLES {
                    pts.0
                        .push(c as f64 + 0.25 + 0.5 * (sx as f64 + 0.5) / SAMPLES as f64);
                    pts.1
                        .push(r as f64 + 0.25 + 0.5 * (sy as f64 + 0.5) / SAMPLES as f64);
                }
            }
        }
    }
    pts
}

/// [`grid_points`] of the grid sizes of every predefined dictionary and more, made once.
static GRIDS: [std::sync::OnceLock<(Vec<f64>, Vec<f64>)>; 17] =
    [const { std::sync::OnceLock::new() }; 17];

/// The cell means of a quad read as an `m×m` grid (`m` = bits + 2·border), row-major from the
/// quad's first corner, which is the grid's top-left.
pub fn sample_cells(img: &GrayImage, quad: &[Point2<f64>; 4], m: usize) -> Option<Vec<f64>> {
    let square = grid_square(m);
    let h = Homography::from_4_points(&square, quad).ok()?.0;
    let (w, hgt) = (img.width(), img.height());
    if w < 2 || hgt < 2 {
        return None;
    }
    let data = img.as_bytes();
    let (xmax, ymax) = ((w - 1) as f64, (hgt - 1) as f64);
    // Inlined homography and clamped bilinear sampling: this loop runs for every candidate.
    let sample = |u: f64, v: f64| -> Option<f64> {
        let zw = h[(2, 0)] * u + h[(2, 1)] * v + h[(2, 2)];
        if zw.abs() < 1e-12 {
            return None;
        }
        // One division per sample.
        let iw = 1.0 / zw;
        let x = ((h[(0, 0)] * u + h[(0, 1)] * v + h[(0, 2)]) * iw).clamp(0.0, xmax);
        let y = ((h[(1, 0)] * u + h[(1, 1)] * v + h[(1, 2)]) * iw).clamp(0.0, ymax);
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let (x0, y0) = ((x as usize).min(w - 2), (y as usize).min(hgt - 2));
        let (fx, fy) = (x - x0 as f64, y - y0 as f64);
        let i = y0 * w + x0;
        let (a, b, c, d) = (
            data[i] as f64,
            data[i + 1] as f64,
            data[i + w] as f64,
            data[i + w + 1] as f64,
        );
        Some((a + (b - a) * fx) * (1.0 - fy) + (c + (d - c) * fx) * fy)
    };
    // Every sample, row-major by cell and within it; a cell's mean is the sum in that order.
    let per_cell = SAMPLES * SAMPLES;
    let mut values = vec![0.0; m * m * per_cell];
    let grid;
    let (us, vs) = match GRIDS.get(m) {
        Some(g) => g.get_or_init(|| grid_points(m)),
        None => {
            grid = grid_points(m);
            &grid
        }
    };
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2")
        && let Some(px) = crate::bilinear::avx2::Pixels::new(img)
    {
        // SAFETY: AVX2 checked above.
        done = unsafe { avx2::samples(&px, &h, us, vs, &mut values) };
    }
    for k in done..values.len() {
        values[k] = sample(us[k], vs[k])?;
    }
    Some(
        values
            .chunks_exact(per_cell)
            .map(|c| c.iter().fold(0.0, |acc, v| acc + v) / per_cell as f64)
            .collect(),
    )
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use nalgebra::Matrix3;

    use crate::bilinear::avx2::Pixels;

    /// The samples of [`super::sample_cells`] at grid points `(us, vs)` through the grid →
    /// image homography `h`, four at a time in the scalar code's arithmetic, while every point
    /// of a block can be gathered; returns how many it filled.
    #[target_feature(enable = "avx2")]
    pub(super) fn samples(
        px: &Pixels,
        h: &Matrix3<f64>,
        us: &[f64],
        vs: &[f64],
        out: &mut [f64],
    ) -> usize {
        let set = _mm256_set1_pd;
        let e = |r: usize, c: usize| set(h[(r, c)]);
        let (h00, h01, h02) = (e(0, 0), e(0, 1), e(0, 2));
        let (h10, h11, h12) = (e(1, 0), e(1, 1), e(1, 2));
        let (h20, h21, h22) = (e(2, 0), e(2, 1), e(2, 2));
        let one = set(1.0);
        let lin = |a, b, c, u, v| {
            _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a, u), _mm256_mul_pd(b, v)), c)
        };
        let n = out.len() / 4 * 4;
        for k in (0..n).step_by(4) {
            // SAFETY: k + 4 ≤ n ≤ the slices' lengths.
            let (u, v) = unsafe {
                (
                    _mm256_loadu_pd(us[k..k + 4].as_ptr()),
                    _mm256_loadu_pd(vs[k..k + 4].as_ptr()),
                )
            };
            let zw = lin(h20, h21, h22, u, v);
            let far = _mm256_cmp_pd::<_CMP_GE_OQ>(_mm256_andnot_pd(set(-0.0), zw), set(1e-12));
            if _mm256_movemask_pd(far) != 0b1111 {
                return k;
            }
            let iw = _mm256_div_pd(one, zw);
            let x = _mm256_mul_pd(lin(h00, h01, h02, u, v), iw);
            let y = _mm256_mul_pd(lin(h10, h11, h12, u, v), iw);
            if !px.holds(x, y) {
                return k;
            }
            // SAFETY: `holds` just checked.
            let [a, b, c, d, fx, fy] = unsafe { px.cell(x, y) };
            // (a + (b − a)·fx)·(1 − fy) + (c + (d − c)·fx)·fy, as the scalar sampler.
            let upper = _mm256_add_pd(a, _mm256_mul_pd(_mm256_sub_pd(b, a), fx));
            let lower = _mm256_add_pd(c, _mm256_mul_pd(_mm256_sub_pd(d, c), fx));
            let val = _mm256_add_pd(
                _mm256_mul_pd(upper, _mm256_sub_pd(one, fy)),
                _mm256_mul_pd(lower, fy),
            );
            // SAFETY: as the loads.
            unsafe { _mm256_storeu_pd(out[k..k + 4].as_mut_ptr(), val) };
        }
        n
    }
}

/// Otsu's threshold over a small set of values.
pub fn otsu(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    let total: f64 = v.iter().sum();
    let (mut best, mut best_t) = (-1.0, (v[0] + v[v.len() - 1]) / 2.0);
    let mut sum0 = 0.0;
    for i in 0..v.len() - 1 {
        sum0 += v[i];
        let w0 = (i + 1) as f64;
        let w1 = n - w0;
        let m0 = sum0 / w0;
        let m1 = (total - sum0) / w1;
        let between = w0 * w1 * (m0 - m1) * (m0 - m1);
        if between > best {
            best = between;
            best_t = (v[i] + v[i + 1]) / 2.0;
        }
    }
    best_t
}

/// A decoded grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    /// Index of the dictionary in the detector's list.
    pub dictionary: usize,
    /// Marker id.
    pub id: usize,
    /// OpenCV rotation: counter-clockwise quarter turns from the code to what was read.
    pub rotation: u8,
    /// Corrected bit errors.
    pub hamming: u32,
    /// White-on-black marker.
    pub inverted: bool,
    /// Smallest distance of an inner cell mean from the threshold, over the contrast (0..0.5):
    /// how clearly the bits were read.
    pub margin: f64,
}

/// Why a quad did not decode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecodeFailure {
    /// The quad could not be sampled (degenerate homography).
    Geometry,
    /// Too little contrast between cells.
    LowContrast,
    /// Too many white cells in the border.
    Border,
    /// No code within the correction distance.
    NoMatch,
    /// No code within the correction distance, but one within twice that (plus two bits):
    /// what a real marker read on slightly wrong corners looks like, worth a second look.
    NearMiss,
    /// The cell centres read a code, but the pixels between them show edges the code does not
    /// have: a finer pattern read through a coarse grid (see [`crate::verify`]).
    PatternMismatch,
    /// The strip just outside one side has the border's colour: the outline is a dark blob
    /// only roughly shaped as a quad (a leg, a notch), not a printed marker with its quiet
    /// zone (see [`crate::verify`]).
    QuietZone,
    /// Nothing but the cell centres confirms the code: the corners would not refine and the
    /// quad is too small for the pattern check (a 7 px blob of noise reads as DICT_4X4_50
    /// id 17). Kept with `DecodeConfig::accept_unverified`.
    Unverified,
    /// The refined corners read another valid code of the same dictionary: a striped print
    /// reads as one code after another as the grid moves by a fraction of a cell (a 41 × 22 px
    /// bar pattern read as DICT_ARUCO_ORIGINAL 982 on its contour and 710 on its edges),
    /// while a real marker's codes are bits apart. Kept with `DecodeConfig::accept_unverified`.
    Ambiguous,
}

/// Reads the quad against every dictionary (grouped by marker size, sampled once per size).
pub fn decode(
    img: &GrayImage,
    quad: &[Point2<f64>; 4],
    dicts: &[Dictionary],
    border_bits: usize,
    cfg: &DecodeConfig,
) -> Result<Decoded, DecodeFailure> {
    let mut sizes: Vec<usize> = dicts.iter().map(|d| d.marker_size()).collect();
    sizes.sort_unstable();
    sizes.dedup();
    decode_sizes(img, quad, dicts, &sizes, border_bits, cfg)
}

/// As [`decode`], reading only the dictionaries of marker size `n` (`Decoded::dictionary`
/// still indexes `dicts`): a quad whose sides were snapped for an `n`-cell grid.
pub fn decode_size(
    img: &GrayImage,
    quad: &[Point2<f64>; 4],
    dicts: &[Dictionary],
    n: usize,
    border_bits: usize,
    cfg: &DecodeConfig,
) -> Result<Decoded, DecodeFailure> {
    decode_sizes(img, quad, dicts, &[n], border_bits, cfg)
}

fn decode_sizes(
    img: &GrayImage,
    quad: &[Point2<f64>; 4],
    dicts: &[Dictionary],
    sizes: &[usize],
    border_bits: usize,
    cfg: &DecodeConfig,
) -> Result<Decoded, DecodeFailure> {
    let mut failure = DecodeFailure::NoMatch;
    let mut best: Option<Decoded> = None;
    for &n in sizes {
        let m = n + 2 * border_bits;
        let Some(cells) = sample_cells(img, quad, m) else {
            failure = DecodeFailure::Geometry;
            continue;
        };
        let (lo, hi) = cells
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        if hi - lo < cfg.min_contrast {
            failure = DecodeFailure::LowContrast;
            continue;
        }
        let t = otsu(&cells);
        for inverted in [false, true] {
            if inverted && !cfg.detect_inverted {
                continue;
            }
            let white = |v: f64| (v > t) != inverted;
            let mut border_white = 0usize;
            let mut border_total = 0usize;
            let mut bits = Vec::with_capacity(n * n);
            let mut margin = f64::MAX;
            for r in 0..m {
                for c in 0..m {
                    let v = cells[r * m + c];
                    let inner = r >= border_bits
                        && r < m - border_bits
                        && c >= border_bits
                        && c < m - border_bits;
                    if inner {
                        bits.push(white(v));
                        margin = margin.min((v - t).abs() / (hi - lo));
                    } else {
                        border_total += 1;
                        border_white += white(v) as usize;
                    }
                }
            }
            if border_white as f64 > cfg.max_border_error_rate * border_total as f64 {
                failure = DecodeFailure::Border;
                continue;
            }
            let code = tagtrail_markers::dictionary::bits_to_code(&bits);
            for (di, d) in dicts
                .iter()
                .enumerate()
                .filter(|(_, d)| d.marker_size() == n)
            {
                let max_errors =
                    (d.max_correction_bits() as f64 * cfg.error_correction_rate).floor() as u32;
                if best.is_none()
                    && failure != DecodeFailure::NearMiss
                    && d.identify(code, 2 * max_errors + 2).is_some()
                {
                    failure = DecodeFailure::NearMiss;
                }
                if let Some(mt) = d.identify(code, max_errors)
                    && best.as_ref().is_none_or(|b| mt.distance < b.hamming)
                {
                    best = Some(Decoded {
                        dictionary: di,
                        id: mt.id,
                        rotation: mt.rotation,
                        hamming: mt.distance,
                        inverted,
                        margin,
                    });
                }
            }
        }
    }
    best.ok_or(failure)
}

/// The quad's corners in the marker's own order TL, TR, BR, BL, given OpenCV's rotation.
pub fn order_corners(quad: &[Point2<f64>; 4], rotation: u8) -> [Point2<f64>; 4] {
    let r = rotation as usize;
    std::array::from_fn(|k| quad[(k + 4 - r) % 4])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn otsu_splits_two_clusters() {
        let t = otsu(&[10.0, 12.0, 11.0, 200.0, 210.0, 205.0, 9.0]);
        assert!(t > 12.0 && t < 200.0);
    }

    #[test]
    fn corner_order_follows_the_rotation() {
        let q = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0),
        ];
        assert_eq!(order_corners(&q, 0), q);
        assert_eq!(order_corners(&q, 1), [q[3], q[0], q[1], q[2]]);
    }
}
