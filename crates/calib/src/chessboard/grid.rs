//! Growing a lattice of corners from one seed: each new corner is predicted from its
//! labelled neighbours, taken from the nearest candidate, and accepted only if the segment to
//! its neighbour is a chessboard edge (dark on one side, light on the other). Diagonal steps
//! cross a square's interior (same colour on both sides), so they are never taken, and clutter
//! next to the board fails the edge test.

use std::collections::{HashMap, VecDeque};

use nalgebra::{Point2, Vector2};
use tagtrail_image::GrayImage;

/// Labelled corners: grid coordinate → candidate index.
pub type Lattice = HashMap<(i32, i32), usize>;

/// A prediction must find its candidate within this fraction of the local step.
const SEARCH_FRACTION: f64 = 0.3;
/// The two samples of the edge test sit this fraction of the step to either side of it.
const EDGE_OFFSET: f64 = 0.25;

/// Signed contrast across the segment `a → b`: left side minus right side at its middle.
pub fn edge_contrast(img: &GrayImage, a: Point2<f64>, b: Point2<f64>) -> f64 {
    let d = b - a;
    let m = a + d * 0.5;
    let n = Vector2::new(-d.y, d.x) * EDGE_OFFSET;
    img.sample_bilinear(m.x + n.x, m.y + n.y) - img.sample_bilinear(m.x - n.x, m.y - n.y)
}

/// True when `a → b` runs along a chessboard edge: the two sides differ by a clear fraction of
/// their mean brightness (and by at least 8 gray levels, against noise).
pub fn is_edge(img: &GrayImage, a: Point2<f64>, b: Point2<f64>) -> bool {
    let d = b - a;
    let m = a + d * 0.5;
    let n = Vector2::new(-d.y, d.x) * EDGE_OFFSET;
    let l = img.sample_bilinear(m.x + n.x, m.y + n.y);
    let r = img.sample_bilinear(m.x - n.x, m.y - n.y);
    (l - r).abs() >= (0.25 * 0.5 * (l + r)).max(8.0)
}

/// Grows a lattice from candidate `seed`; `pos` are candidate positions in `img`'s pixels.
pub fn grow(img: &GrayImage, pos: &[Point2<f64>], seed: usize) -> Option<Lattice> {
    let s = pos[seed];
    // The seed's neighbours by distance.
    let mut near: Vec<(f64, usize)> = pos
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != seed)
        .map(|(i, p)| ((p - s).norm(), i))
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    near.truncate(8);
    let (_, a) = *near
        .iter()
        .find(|&&(d, i)| d > 2.0 && is_edge(img, s, pos[i]))?;
    let ea = pos[a] - s;
    let (_, b) = *near.iter().find(|&&(d, i)| {
        if i == a || d <= 2.0 {
            return false;
        }
        let eb = pos[i] - s;
        let cos = ea.dot(&eb) / (ea.norm() * eb.norm());
        cos.abs() < 0.8 && is_edge(img, s, pos[i])
    })?;
    let eb = pos[b] - s;
    let mut lattice: Lattice = HashMap::new();
    let mut used = vec![false; pos.len()];
    let mut queue = VecDeque::new();
    for (key, idx) in [((0, 0), seed), ((1, 0), a), ((0, 1), b)] {
        lattice.insert(key, idx);
        used[idx] = true;
        queue.push_back(key);
    }
    let at = |l: &Lattice, k: (i32, i32)| l.get(&k).map(|&i| pos[i]);
    while let Some((i, j)) = queue.pop_front() {
        let p = pos[lattice[&(i, j)]];
        for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            let target = (i + di, j + dj);
            if lattice.contains_key(&target) {
                continue;
            }
            let Some(pred) = predict(&lattice, &at, (i, j), (di, dj), p, ea, eb) else {
                continue;
            };
            let step = (pred - p).norm();
            if !(step.is_finite() && step > 2.0) {
                continue;
            }
            let radius = SEARCH_FRACTION * step;
            let best = pos
                .iter()
                .enumerate()
                .filter(|&(k, _)| !used[k])
                .map(|(k, q)| ((q - pred).norm(), k))
                .filter(|&(d, _)| d < radius)
                .min_by(|x, y| x.0.total_cmp(&y.0));
            if let Some((_, k)) = best
                && is_edge(img, p, pos[k])
            {
                lattice.insert(target, k);
                used[k] = true;
                queue.push_back(target);
            }
        }
    }
    Some(lattice)
}

/// A lattice position look-up.
type LookUp<'a> = dyn Fn(&Lattice, (i32, i32)) -> Option<Point2<f64>> + 'a;

/// Where the corner at `from + dir` should be.
fn predict(
    lattice: &Lattice,
    at: &LookUp<'_>,
    from: (i32, i32),
    dir: (i32, i32),
    p: Point2<f64>,
    ea: Vector2<f64>,
    eb: Vector2<f64>,
) -> Option<Point2<f64>> {
    let back = (from.0 - dir.0, from.1 - dir.1);
    let back2 = (from.0 - 2 * dir.0, from.1 - 2 * dir.1);
    if let Some(pb) = at(lattice, back) {
        let step = p - pb;
        // Perspective shrinks (or grows) steps geometrically along a line.
        let ratio = match at(lattice, back2) {
            Some(pb2) => ((p - pb).norm() / (pb - pb2).norm()).clamp(0.7, 1.4),
            None => 1.0,
        };
        return Some(p + step * ratio);
    }
    // Parallelogram rule from a labelled neighbour across.
    for side in [(dir.1, dir.0), (-dir.1, -dir.0)] {
        let k = (from.0 + side.0, from.1 + side.1);
        let k2 = (k.0 + dir.0, k.1 + dir.1);
        if let (Some(pk), Some(pk2)) = (at(lattice, k), at(lattice, k2)) {
            return Some(p + (pk2 - pk));
        }
    }
    // Only the seed's own vectors are known.
    let e = match dir {
        (1, 0) => ea,
        (-1, 0) => -ea,
        (0, 1) => eb,
        _ => -eb,
    };
    Some(p + e)
}

/// True when `p` is an X-junction with lattice steps `e1`, `e2`: the four squares around it,
/// sampled a quarter step along each diagonal, are light, dark, light, dark (opposite squares
/// alike, neighbouring squares different). Where a square's edge meets the board's outer
/// border (a T-junction against the white margin) the two outer squares are both margin, and
/// the test fails: that is what stops a lattice from growing onto the border.
pub fn is_x_junction(img: &GrayImage, p: Point2<f64>, e1: Vector2<f64>, e2: Vector2<f64>) -> bool {
    let a = (e1 + e2) * 0.25;
    let b = (e1 - e2) * 0.25;
    let s = |v: Vector2<f64>| img.sample_bilinear(p.x + v.x, p.y + v.y);
    let (i1, i2, i3, i4) = (s(a), s(-a), s(b), s(-b));
    let contrast = 0.5 * ((i1 + i2) - (i3 + i4)).abs();
    let asym = (i1 - i2).abs().max((i3 - i4).abs());
    let mean = 0.25 * (i1 + i2 + i3 + i4);
    contrast >= (0.25 * mean).max(8.0) && asym < 0.5 * contrast
}

/// Drops the lattice points that are not X-junctions (see [`is_x_junction`]), with steps taken
/// from their labelled neighbours.
pub fn keep_x_junctions(img: &GrayImage, lattice: &mut Lattice, pos: &[Point2<f64>]) {
    let at = |l: &Lattice, k: (i32, i32)| l.get(&k).map(|&i| pos[i]);
    let step = |l: &Lattice, (i, j): (i32, i32), (di, dj): (i32, i32)| -> Option<Vector2<f64>> {
        let p = at(l, (i, j))?;
        at(l, (i + di, j + dj))
            .map(|q| q - p)
            .or_else(|| at(l, (i - di, j - dj)).map(|q| p - q))
    };
    let bad: Vec<(i32, i32)> = lattice
        .keys()
        .copied()
        .filter(
            |&k| match (step(lattice, k, (1, 0)), step(lattice, k, (0, 1))) {
                (Some(e1), Some(e2)) => !is_x_junction(img, pos[lattice[&k]], e1, e2),
                _ => true,
            },
        )
        .collect();
    for k in bad {
        lattice.remove(&k);
    }
}

/// The fully labelled `cols × rows` (or `rows × cols`) window of the lattice, row-major
/// candidate indices with its width and height. A lattice can hold a stray labelled point
/// beside the board (a junction in the background that passed every test); when several
/// windows are complete the one with the largest summed `score` wins.
pub fn find_window(
    lattice: &Lattice,
    score: &[f64],
    cols: usize,
    rows: usize,
) -> Option<(usize, usize, Vec<usize>)> {
    let (mut i0, mut i1, mut j0, mut j1) = (i32::MAX, i32::MIN, i32::MAX, i32::MIN);
    for &(i, j) in lattice.keys() {
        i0 = i0.min(i);
        i1 = i1.max(i);
        j0 = j0.min(j);
        j1 = j1.max(j);
    }
    let mut best: Option<(f64, usize, usize, Vec<usize>)> = None;
    let shapes = if cols == rows {
        vec![(cols, rows)]
    } else {
        vec![(cols, rows), (rows, cols)]
    };
    for (w, h) in shapes {
        let (w32, h32) = (w as i32, h as i32);
        for oj in j0..=j1 - h32 + 1 {
            for oi in i0..=i1 - w32 + 1 {
                let mut idx = Vec::with_capacity(w * h);
                let mut total = 0.0;
                let complete = (oj..oj + h32).all(|j| {
                    (oi..oi + w32).all(|i| match lattice.get(&(i, j)) {
                        Some(&k) => {
                            idx.push(k);
                            total += score[k];
                            true
                        }
                        None => false,
                    })
                });
                if complete && best.as_ref().is_none_or(|b| total > b.0) {
                    best = Some((total, w, h, idx));
                }
            }
        }
    }
    best.map(|(_, w, h, idx)| (w, h, idx))
}

/// The lattice as a dense `w × h` row-major array of candidate indices, when it is a complete
/// rectangle.
pub fn as_rectangle(lattice: &Lattice) -> Option<(usize, usize, Vec<usize>)> {
    let (mut i0, mut i1, mut j0, mut j1) = (i32::MAX, i32::MIN, i32::MAX, i32::MIN);
    for &(i, j) in lattice.keys() {
        i0 = i0.min(i);
        i1 = i1.max(i);
        j0 = j0.min(j);
        j1 = j1.max(j);
    }
    let (w, h) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
    if w * h != lattice.len() {
        return None;
    }
    let mut out = Vec::with_capacity(w * h);
    for j in j0..=j1 {
        for i in i0..=i1 {
            out.push(*lattice.get(&(i, j))?);
        }
    }
    Some((w, h, out))
}
