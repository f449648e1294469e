//! The ChESS corner response (S. Bennett and J. Lasenby, "ChESS – Quick and Robust Detection
//! of Chess-board Features", CVIU 2014): 16 samples on a circle of radius ~5 px around each
//! pixel. At an X-junction opposite samples agree and samples a quarter turn apart disagree,
//! so `sum − diff − 16·|ring mean − centre mean|` is large there and small on edges, blobs and
//! L-corners. It needs only integer adds, which is what makes the detector fast.

/// Ring offsets `(dx, dy)` in order around the circle; `n` and `n + 8` are opposite.
const RING: [(i32, i32); 16] = [
    (5, 0),
    (5, 2),
    (4, 4),
    (2, 5),
    (0, 5),
    (-2, 5),
    (-4, 4),
    (-5, 2),
    (-5, 0),
    (-5, -2),
    (-4, -4),
    (-2, -5),
    (0, -5),
    (2, -5),
    (4, -4),
    (5, -2),
];

/// Pixels within this distance of the border get no response (the ring would leave the image).
pub const BORDER: usize = 5;

/// Pixels whose two quadrature terms (`n = 0` and `n = 2` of the sum) add up to less than this
/// cannot be X-junctions of even 16 gray levels of contrast (on flat areas and straight edges
/// both are near 0), so the rest of the ring is not read there: most of an image is skipped.
const QUADRATURE_MIN: i32 = 32;

/// The response of every pixel of a `w × h` 8-bit image (0 within [`BORDER`] of the edge and
/// where the response is negative).
pub fn chess_response(data: &[u8], w: usize, h: usize) -> Vec<i32> {
    let mut out = vec![0i32; w * h];
    if w <= 2 * BORDER || h <= 2 * BORDER || data.len() < w * h {
        return out;
    }
    let l = w - 2 * BORDER;
    for y in BORDER..h - BORDER {
        // The 16 ring samples and the 5 centre samples of every pixel of the row, as row
        // slices of equal length (so indexing them needs no bounds checks in the loop).
        let slice = |dx: i32, dy: i32| {
            let start =
                (y as isize + dy as isize) as usize * w + (BORDER as isize + dx as isize) as usize;
            &data[start..start + l]
        };
        let r: [&[u8]; 16] = RING.map(|(dx, dy)| slice(dx, dy));
        let (c0, cl, cr, cu, cd) = (
            slice(0, 0),
            slice(-1, 0),
            slice(1, 0),
            slice(0, -1),
            slice(0, 1),
        );
        let out_row = &mut out[y * w + BORDER..y * w + BORDER + l];
        for x in 0..l {
            let p = |k: usize| r[k][x] as i32;
            let t0 = ((p(0) + p(8)) - (p(4) + p(12))).abs();
            let t2 = ((p(2) + p(10)) - (p(6) + p(14))).abs();
            if t0 + t2 < QUADRATURE_MIN {
                continue;
            }
            let sum = t0
                + t2
                + ((p(1) + p(9)) - (p(5) + p(13))).abs()
                + ((p(3) + p(11)) - (p(7) + p(15))).abs();
            let mut diff = 0;
            let mut ring = 0;
            for n in 0..8 {
                diff += (p(n) - p(n + 8)).abs();
                ring += p(n) + p(n + 8);
            }
            let centre = c0[x] as i32 + cl[x] as i32 + cr[x] as i32 + cu[x] as i32 + cd[x] as i32;
            // 16·|ring/16 − centre/5| in integers: |5·ring − 16·centre| / 5.
            let mean = (5 * ring - 16 * centre).abs() / 5;
            out_row[x] = (sum - diff - mean).max(0);
        }
    }
    out
}

/// 2x2 box average (the half-resolution level of the search); odd last rows/columns drop.
pub fn half(data: &[u8], w: usize, h: usize) -> (Vec<u8>, usize, usize) {
    let (hw, hh) = (w / 2, h / 2);
    let mut out = vec![0u8; hw * hh];
    for y in 0..hh {
        let r0 = &data[2 * y * w..2 * y * w + w];
        let r1 = &data[(2 * y + 1) * w..(2 * y + 1) * w + w];
        for x in 0..hw {
            let s =
                r0[2 * x] as u32 + r0[2 * x + 1] as u32 + r1[2 * x] as u32 + r1[2 * x + 1] as u32;
            out[y * hw + x] = ((s + 2) / 4) as u8;
        }
    }
    (out, hw, hh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn x_junction_beats_edge_and_flat() {
        let (w, h) = (40usize, 40usize);
        let mut d = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let checker = (x >= 20) == (y >= 20);
                d[y * w + x] = if checker { 200 } else { 40 };
            }
        }
        let r = chess_response(&d, w, h);
        let at = |x: usize, y: usize| r[y * w + x];
        // The junction sits between pixels 19 and 20.
        let peak = at(19, 19).max(at(20, 20)).max(at(19, 20)).max(at(20, 19));
        // Axis-aligned edges put the 0° and 90° samples on the edges: 3 of the 4 sum terms
        // see full contrast (3·320), the on-edge pairs add 2·160 to the difference.
        assert!(peak > 300, "peak {peak}");
        assert_eq!(at(19, 32), 0, "on the edge x = 19.5, far from the junction");
        assert_eq!(at(8, 8), 0, "flat");
    }
}
