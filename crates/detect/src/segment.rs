//! Connected components of marked pixels (8-connected, union-find over runs) and the outer
//! contour of each candidate component (Moore-neighbour tracing).

use nalgebra::Point2;

/// A horizontal run of marked pixels.
#[derive(Clone, Copy)]
struct Run {
    y: u32,
    x0: u32,
    x1: u32, // exclusive
}

/// A component's bounding box and the pixel where its outer contour starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Component {
    /// Smallest x.
    pub x0: u32,
    /// Smallest y.
    pub y0: u32,
    /// Largest x.
    pub x1: u32,
    /// Largest y.
    pub y1: u32,
    /// Topmost-leftmost pixel (on the outer boundary).
    pub start: (u32, u32),
    /// Number of pixels.
    pub area: u32,
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

/// Buffers of [`components`], reused from frame to frame.
#[derive(Default)]
pub struct SegmentBuffers {
    runs: Vec<Run>,
    row_start: Vec<usize>,
    parent: Vec<u32>,
    comp_of_root: Vec<u32>,
}

/// Eight mask bytes of 1: a word inside a run.
const ALL_MARKED: u64 = 0x0101_0101_0101_0101;

/// The runs of marked (non-zero) pixels of `row` from `x` on, `open` the start of a run that
/// began before `x`.
fn row_runs(row: &[u8], y: u32, mut x: usize, open: Option<usize>, runs: &mut Vec<Run>) {
    let width = row.len();
    if let Some(x0) = open {
        while x < width && row[x] != 0 {
            x += 1;
        }
        runs.push(Run {
            y,
            x0: x0 as u32,
            x1: x as u32,
        });
    }
    // Words of eight pixels that are all unmarked outside a run, or all marked inside
    // one, are skipped whole: most of a mask is one or the other.
    let word = |x: usize| -> Option<u64> {
        row.get(x..x + 8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("eight bytes")))
    };
    while x < width {
        if word(x) == Some(0) {
            x += 8;
            continue;
        }
        if row[x] != 0 {
            let x0 = x;
            while word(x) == Some(ALL_MARKED) {
                x += 8;
            }
            while x < width && row[x] != 0 {
                x += 1;
            }
            runs.push(Run {
                y,
                x0: x0 as u32,
                x1: x as u32,
            });
        } else {
            x += 1;
        }
    }
}

/// [`row_runs`] 32 pixels at a time: a bit per pixel (`movemask`), and the runs' ends found
/// by counting trailing zeros, so a block costs a few instructions per run in it, not per
/// pixel. The same runs as the scalar scan (tested).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn row_runs_avx2(row: &[u8], y: u32, runs: &mut Vec<Run>) {
    use std::arch::x86_64::*;
    let from = |pos: u32| if pos >= 32 { 0 } else { u32::MAX << pos };
    let mut open: Option<usize> = None;
    let mut x = 0;
    while x + 32 <= row.len() {
        // SAFETY: x + 32 <= row.len().
        let v = unsafe { _mm256_loadu_si256(row.as_ptr().add(x) as *const __m256i) };
        let marked = !(_mm256_movemask_epi8(_mm256_cmpeq_epi8(v, _mm256_setzero_si256())) as u32);
        let mut pos = 0;
        loop {
            match open {
                Some(x0) => {
                    let ends = !marked & from(pos);
                    if ends == 0 {
                        break;
                    }
                    pos = ends.trailing_zeros();
                    runs.push(Run {
                        y,
                        x0: x0 as u32,
                        x1: (x + pos as usize) as u32,
                    });
                    open = None;
                }
                None => {
                    let starts = marked & from(pos);
                    if starts == 0 {
                        break;
                    }
                    pos = starts.trailing_zeros();
                    open = Some(x + pos as usize);
                }
            }
        }
        x += 32;
    }
    row_runs(row, y, x, open, runs);
}

/// Components of `mask` (1 = marked) whose bounding box side lies in `[min_side, max_side]`.
pub fn components(
    mask: &[u8],
    width: usize,
    height: usize,
    min_side: u32,
    max_side: u32,
    buf: &mut SegmentBuffers,
) -> Vec<Component> {
    let SegmentBuffers {
        runs,
        row_start,
        parent,
        comp_of_root,
    } = buf;
    runs.clear();
    row_start.clear();
    #[cfg(target_arch = "x86_64")]
    let avx2 = std::arch::is_x86_feature_detected!("avx2");
    for y in 0..height {
        row_start.push(runs.len());
        let row = &mask[y * width..(y + 1) * width];
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: the CPU supports AVX2, checked above.
            unsafe { row_runs_avx2(row, y as u32, runs) };
            continue;
        }
        row_runs(row, y as u32, 0, None, runs);
    }
    row_start.push(runs.len());
    parent.clear();
    parent.extend(0..runs.len() as u32);
    for y in 1..height {
        let (mut a, a_end) = (row_start[y - 1], row_start[y]);
        let (mut b, b_end) = (row_start[y], row_start[y + 1]);
        // Two runs touch (8-connected) when [x0-1, x1] ranges overlap.
        while a < a_end && b < b_end {
            let (ra, rb) = (runs[a], runs[b]);
            if ra.x1 < rb.x0 {
                a += 1;
            } else if rb.x1 < ra.x0 {
                b += 1;
            } else {
                let (pa, pb) = (find(parent, a as u32), find(parent, b as u32));
                if pa != pb {
                    // Keep the earlier run as root so that the root is the topmost-leftmost.
                    let (lo, hi) = if pa < pb { (pa, pb) } else { (pb, pa) };
                    parent[hi as usize] = lo;
                }
                if ra.x1 < rb.x1 {
                    a += 1;
                } else {
                    b += 1;
                }
            }
        }
    }
    comp_of_root.clear();
    comp_of_root.resize(runs.len(), u32::MAX);
    let mut comps: Vec<Component> = Vec::new();
    for i in 0..runs.len() {
        let root = find(parent, i as u32) as usize;
        let r = runs[i];
        if comp_of_root[root] == u32::MAX {
            comp_of_root[root] = comps.len() as u32;
            let rr = runs[root];
            comps.push(Component {
                x0: r.x0,
                y0: r.y,
                x1: r.x1 - 1,
                y1: r.y,
                start: (rr.x0, rr.y),
                area: 0,
            });
        }
        let c = &mut comps[comp_of_root[root] as usize];
        c.x0 = c.x0.min(r.x0);
        c.x1 = c.x1.max(r.x1 - 1);
        c.y1 = c.y1.max(r.y);
        c.area += r.x1 - r.x0;
    }
    comps.retain(|c| {
        let (w, h) = (c.x1 - c.x0 + 1, c.y1 - c.y0 + 1);
        w.max(h) >= min_side && w.max(h) <= max_side
    });
    comps
}

/// Clockwise (on screen, y down) neighbour offsets starting east.
const DIRS: [(i32, i32); 8] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
];

/// For a step in direction `d` (the neighbour before it, `d − 1`, being background): the
/// direction from the new pixel back to that background neighbour, where the next search
/// starts. A table instead of a search of `DIRS` at every contour step.
const BACK_AFTER: [usize; 8] = {
    let mut t = [0usize; 8];
    let mut d = 0;
    while d < 8 {
        let prev = DIRS[(d + 7) % 8];
        let (dx, dy) = (prev.0 - DIRS[d].0, prev.1 - DIRS[d].1);
        let mut k = 0;
        while k < 8 {
            if DIRS[k].0 == dx && DIRS[k].1 == dy {
                t[d] = k;
                break;
            }
            k += 1;
        }
        assert!(k < 8, "neighbouring directions differ by a unit step");
        d += 1;
    }
    t
};

/// Traces the outer boundary of the component containing `start` (its topmost-leftmost
/// pixel), clockwise on screen. Gives pixel centres; stops after `max_len` points (a contour
/// that long is not a marker).
pub fn trace_outer(
    mask: &[u8],
    width: usize,
    height: usize,
    start: (u32, u32),
    max_len: usize,
) -> Option<Vec<Point2<f64>>> {
    let at = |x: i32, y: i32| {
        x >= 0
            && y >= 0
            && (x as usize) < width
            && (y as usize) < height
            && mask[y as usize * width + x as usize] != 0
    };
    let s = (start.0 as i32, start.1 as i32);
    let mut p = s;
    let mut back = 4usize; // west of the start pixel is background
    // A contour is about half its length bound (that is four times the box's half-perimeter);
    // a caller's "no bound" (usize::MAX) reserves no more than the mask has pixels.
    let mut out = Vec::with_capacity((max_len / 2).min(width * height) + 1);
    out.push(Point2::new(s.0 as f64, s.1 as f64));
    let mut first_move: Option<(usize, (i32, i32))> = None;
    loop {
        let mut moved = false;
        for k in 1..=8 {
            let d = (back + k) % 8;
            let q = (p.0 + DIRS[d].0, p.1 + DIRS[d].1);
            if at(q.0, q.1) {
                let new_back = BACK_AFTER[d];
                match first_move {
                    None => first_move = Some((d, q)),
                    // Jacob's criterion: back at the start about to repeat the first step.
                    Some((fd, fq)) if p == s && d == fd && q == fq => return Some(out),
                    _ => {}
                }
                // The start is out[0]; later visits of it (a cut pixel) add nothing to a quad.
                if q != s {
                    out.push(Point2::new(q.0 as f64, q.1 as f64));
                }
                p = q;
                back = new_back;
                moved = true;
                break;
            }
        }
        if !moved {
            return Some(out); // isolated pixel
        }
        if out.len() > max_len {
            return None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 64-bit LCG's high 31 bits: random masks, the same on every run.
    fn lcg(state: &mut u64) -> u64 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        *state >> 33
    }

    #[test]
    fn lane_wise_runs_equal_the_scalar_ones() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            let mut state = 99u64;
            let mut next = || lcg(&mut state) as u32;
            for width in [0usize, 1, 31, 32, 33, 64, 95, 200] {
                for density in [0u32, 1, 50, 99, 100] {
                    for _ in 0..20 {
                        // Runs of random lengths, marked with any non-zero value.
                        let mut row = Vec::with_capacity(width);
                        while row.len() < width {
                            let on = next() % 100 < density;
                            let len = 1 + (next() % 40) as usize;
                            for _ in 0..len.min(width - row.len()) {
                                row.push(if on { 1 + (next() % 255) as u8 } else { 0 });
                            }
                        }
                        let (mut a, mut b) = (Vec::new(), Vec::new());
                        row_runs(&row, 3, 0, None, &mut a);
                        // SAFETY: AVX2 checked above.
                        unsafe { row_runs_avx2(&row, 3, &mut b) };
                        let key = |r: &Vec<Run>| -> Vec<(u32, u32, u32)> {
                            r.iter().map(|r| (r.y, r.x0, r.x1)).collect()
                        };
                        assert_eq!(key(&a), key(&b), "{row:?}");
                    }
                }
            }
        }
    }

    /// Components against a flood fill, on random masks with long runs (which the word-wise
    /// scan skips) and short ones, of widths that are and are not multiples of eight.
    #[test]
    fn components_match_a_flood_fill() {
        let mut state = 12345u64;
        let mut rand = || lcg(&mut state) as usize;
        let mut buf = SegmentBuffers::default();
        for (w, h) in [(64usize, 40usize), (67, 53), (9, 31)] {
            let mut m = vec![0u8; w * h];
            for y in 0..h {
                let mut x = 0;
                while x < w {
                    let len = 1 + rand() % 20;
                    let on = rand() % 3 == 0;
                    for xx in x..(x + len).min(w) {
                        m[y * w + xx] = on as u8;
                    }
                    x += len;
                }
            }
            let mut got: Vec<(u32, u32, u32, u32, u32)> = components(&m, w, h, 1, 1000, &mut buf)
                .iter()
                .map(|c| (c.x0, c.y0, c.x1, c.y1, c.area))
                .collect();
            let mut seen = vec![false; w * h];
            let mut want = Vec::new();
            for start in 0..w * h {
                if m[start] == 0 || seen[start] {
                    continue;
                }
                let (mut stack, mut b) = (vec![start], (u32::MAX, u32::MAX, 0u32, 0u32, 0u32));
                seen[start] = true;
                while let Some(p) = stack.pop() {
                    let (x, y) = ((p % w) as i64, (p / w) as i64);
                    b = (
                        b.0.min(x as u32),
                        b.1.min(y as u32),
                        b.2.max(x as u32),
                        b.3.max(y as u32),
                        b.4 + 1,
                    );
                    for (dx, dy) in [
                        (-1, -1),
                        (0, -1),
                        (1, -1),
                        (-1, 0),
                        (1, 0),
                        (-1, 1),
                        (0, 1),
                        (1, 1),
                    ] {
                        let (nx, ny) = (x + dx, y + dy);
                        if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                            continue;
                        }
                        let q = ny as usize * w + nx as usize;
                        if m[q] != 0 && !seen[q] {
                            seen[q] = true;
                            stack.push(q);
                        }
                    }
                }
                want.push(b);
            }
            got.sort_unstable();
            want.sort_unstable();
            assert_eq!(got, want, "{w}x{h}");
        }
    }

    fn square_mask(w: usize, x0: usize, y0: usize, s: usize) -> Vec<u8> {
        let mut m = vec![0u8; w * w];
        for y in y0..y0 + s {
            for x in x0..x0 + s {
                m[y * w + x] = 1;
            }
        }
        m
    }

    #[test]
    fn components_and_bounding_boxes() {
        let mut m = square_mask(30, 2, 3, 5);
        for y in 20..22 {
            for x in 20..28 {
                m[y * 30 + x] = 1;
            }
        }
        // A diagonal neighbour joins (8-connectivity).
        m[8 * 30 + 7] = 1;
        let c = components(&m, 30, 30, 1, 100, &mut SegmentBuffers::default());
        assert_eq!(c.len(), 2);
        assert_eq!(
            (c[0].x0, c[0].y0, c[0].x1, c[0].y1, c[0].area),
            (2, 3, 7, 8, 26)
        );
        assert_eq!(c[0].start, (2, 3));
        assert_eq!(
            components(&m, 30, 30, 7, 100, &mut SegmentBuffers::default()).len(),
            1
        );
    }

    #[test]
    fn u_shape_root_is_topmost_leftmost() {
        // Two prongs joined at the bottom: the right prong's run comes first in row 0 only if
        // it is left; here the left prong is first, and the union must keep it as root.
        let w = 10;
        let mut m = vec![0u8; w * w];
        for y in 0..5 {
            m[y * w + 1] = 1;
            m[y * w + 6] = 1;
        }
        for x in 1..7 {
            m[5 * w + x] = 1;
        }
        let c = components(&m, w, w, 1, 100, &mut SegmentBuffers::default());
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].start, (1, 0));
    }

    #[test]
    fn square_contour_is_its_boundary_clockwise() {
        let m = square_mask(20, 5, 5, 4);
        let c = trace_outer(&m, 20, 20, (5, 5), 1000).unwrap();
        assert_eq!(c.len(), 12, "{c:?}");
        assert_eq!(c[0], Point2::new(5.0, 5.0));
        assert_eq!(
            c[1],
            Point2::new(6.0, 5.0),
            "first step goes east: clockwise on screen"
        );
        assert!(
            c.iter()
                .all(|p| p.x == 5.0 || p.x == 8.0 || p.y == 5.0 || p.y == 8.0)
        );
        let single = square_mask(20, 3, 3, 1);
        assert_eq!(trace_outer(&single, 20, 20, (3, 3), 10).unwrap().len(), 1);
        // Too long contours are abandoned.
        assert!(trace_outer(&m, 20, 20, (5, 5), 5).is_none());
    }
}
