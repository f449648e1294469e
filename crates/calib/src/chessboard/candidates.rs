//! Corner candidates: local maxima of the ChESS response with a sub-pixel peak, strongest first.

use nalgebra::Point2;

/// A possible chessboard corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Position at the level it was found on, pixels (integer = pixel centre).
    pub pos: Point2<f64>,
    /// ChESS response.
    pub score: f64,
}

/// Non-maximum suppression radius, pixels: ChESS peaks of neighbouring X-junctions are at
/// least a square apart, and a junction's own plateau is about ±2 px wide.
const NMS_RADIUS: i32 = 3;

/// Local maxima above `min_fraction` of the strongest response, at most `max_count`.
pub fn find_candidates(
    response: &[i32],
    w: usize,
    h: usize,
    min_fraction: f64,
    max_count: usize,
) -> Vec<Candidate> {
    let peak = response.iter().copied().max().unwrap_or(0);
    if peak <= 0 {
        return vec![];
    }
    let threshold = ((peak as f64 * min_fraction).ceil() as i32).max(1);
    let r = NMS_RADIUS as usize;
    let mut out = Vec::new();
    if w <= 2 * r + 2 || h <= 2 * r + 2 {
        return out;
    }
    for y in r + 1..h - r - 1 {
        for x in r + 1..w - r - 1 {
            let v = response[y * w + x];
            if v < threshold {
                continue;
            }
            // Strict maximum against earlier pixels, non-strict against later ones, so a
            // plateau yields exactly one peak.
            let mut is_max = true;
            'nms: for dy in -NMS_RADIUS..=NMS_RADIUS {
                let yy = (y as i32 + dy) as usize;
                for dx in -NMS_RADIUS..=NMS_RADIUS {
                    if dx == 0 && dy == 0 {
                        continue;
                    }
                    let u = response[yy * w + (x as i32 + dx) as usize];
                    let earlier = dy < 0 || (dy == 0 && dx < 0);
                    if u > v || (earlier && u == v) {
                        is_max = false;
                        break 'nms;
                    }
                }
            }
            if !is_max {
                continue;
            }
            let at = |xx: usize, yy: usize| response[yy * w + xx] as f64;
            let fit = |m: f64, c: f64, p: f64| {
                let den = m - 2.0 * c + p;
                if den < 0.0 {
                    (0.5 * (m - p) / den).clamp(-0.5, 0.5)
                } else {
                    0.0
                }
            };
            let c = v as f64;
            let dx = fit(at(x - 1, y), c, at(x + 1, y));
            let dy = fit(at(x, y - 1), c, at(x, y + 1));
            out.push(Candidate {
                pos: Point2::new(x as f64 + dx, y as f64 + dy),
                score: c,
            });
        }
    }
    out.sort_by(|a, b| b.score.total_cmp(&a.score));
    out.truncate(max_count);
    out
}
