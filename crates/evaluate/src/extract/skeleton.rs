//! Step 4: the skeleton, a 1-pixel-wide, 8-connected centre-line of the mask: Zhang-Suen
//! thinning (1984), then the staircase pixels it leaves (a pixel whose two 4-neighbours at a
//! right angle already touch each other) are removed where that keeps the topology.

/// Offsets of the 8 neighbours in Zhang-Suen order P2..P9: N, NE, E, SE, S, SW, W, NW.
const RING: [(isize, isize); 8] = [
    (0, -1),
    (1, -1),
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
];

fn ring(img: &[bool], w: usize, h: usize, i: usize) -> [bool; 8] {
    let (x, y) = ((i % w) as isize, (i / w) as isize);
    let mut r = [false; 8];
    for (k, (dx, dy)) in RING.iter().enumerate() {
        let (nx, ny) = (x + dx, y + dy);
        r[k] = nx >= 0
            && ny >= 0
            && nx < w as isize
            && ny < h as isize
            && img[ny as usize * w + nx as usize];
    }
    r
}

/// Thins `mask` in place to its skeleton.
pub(crate) fn skeletonize(mask: &mut [bool], w: usize, h: usize) {
    let mut live: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
    let mut remove = Vec::new();
    loop {
        let mut changed = false;
        for pass in 0..2 {
            remove.clear();
            for &i in &live {
                let p = ring(mask, w, h, i);
                let b = p.iter().filter(|v| **v).count();
                if !(2..=6).contains(&b) {
                    continue;
                }
                let a = (0..8).filter(|&k| !p[k] && p[(k + 1) % 8]).count();
                if a != 1 {
                    continue;
                }
                let (n, e, s, wst) = (p[0], p[2], p[4], p[6]);
                // Zhang-Suen: P2·P4·P6 = P4·P6·P8 = 0 in the first pass, P2·P4·P8 =
                // P2·P6·P8 = 0 in the second (P2 N, P4 E, P6 S, P8 W).
                let ok = if pass == 0 {
                    !(e && s && (n || wst))
                } else {
                    !(n && wst && (e || s))
                };
                if ok {
                    remove.push(i);
                }
            }
            for &i in &remove {
                mask[i] = false;
            }
            changed |= !remove.is_empty();
            live.retain(|&i| mask[i]);
        }
        if !changed {
            break;
        }
    }
    // Staircases: remove a pixel when two perpendicular 4-neighbours are set and its
    // neighbours stay one 8-connected group without it (a simple point that is not an end).
    loop {
        let mut changed = false;
        for &i in &live {
            if !mask[i] {
                continue;
            }
            let p = ring(mask, w, h, i);
            let b = p.iter().filter(|v| **v).count();
            if b < 2 {
                continue;
            }
            // N&E, E&S, S&W or W&N: a vertical and a horizontal neighbour.
            let corner = (p[0] || p[4]) && (p[2] || p[6]);
            if corner && neighbour_groups(&p) == 1 {
                mask[i] = false;
                changed = true;
            }
        }
        live.retain(|&i| mask[i]);
        if !changed {
            break;
        }
    }
}

/// Number of 8-connected groups among the set neighbours (two neighbours touch when they
/// are at most one pixel apart in x and y).
pub(crate) fn neighbour_groups(p: &[bool; 8]) -> usize {
    let mut seen = [false; 8];
    let mut groups = 0;
    for s in 0..8 {
        if !p[s] || seen[s] {
            continue;
        }
        groups += 1;
        let mut stack = vec![s];
        seen[s] = true;
        while let Some(a) = stack.pop() {
            for b in 0..8 {
                if p[b] && !seen[b] {
                    let (da, db) = (RING[a], RING[b]);
                    if (da.0 - db.0).abs() <= 1 && (da.1 - db.1).abs() <= 1 {
                        seen[b] = true;
                        stack.push(b);
                    }
                }
            }
        }
    }
    groups
}

/// Number of skeleton neighbours of pixel `i`.
#[cfg(test)]
pub(crate) fn degree(mask: &[bool], w: usize, h: usize, i: usize) -> usize {
    ring(mask, w, h, i).iter().filter(|v| **v).count()
}

/// Indices of the 8 neighbours of `i` that are set.
pub(crate) fn neighbours(mask: &[bool], w: usize, h: usize, i: usize) -> Vec<usize> {
    let (x, y) = ((i % w) as isize, (i / w) as isize);
    RING.iter()
        .filter_map(|(dx, dy)| {
            let (nx, ny) = (x + dx, y + dy);
            (nx >= 0 && ny >= 0 && nx < w as isize && ny < h as isize)
                .then(|| ny as usize * w + nx as usize)
                .filter(|&j| mask[j])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thick_bar_thins_to_a_one_pixel_line() {
        let (w, h) = (40, 15);
        let mut m = vec![false; w * h];
        for y in 4..11 {
            for x in 3..37 {
                m[y * w + x] = true;
            }
        }
        skeletonize(&mut m, w, h);
        let n = m.iter().filter(|v| **v).count();
        assert!(n > 20 && n < 40, "{n}");
        // One pixel per column along the middle, every pixel with at most 2 neighbours.
        for i in (0..m.len()).filter(|&i| m[i]) {
            assert!(degree(&m, w, h, i) <= 2, "pixel {} {}", i % w, i / w);
            assert!((6..=8).contains(&(i / w)));
        }
    }

    #[test]
    fn a_diagonal_band_thins_to_an_8_connected_line() {
        let (w, h) = (30, 30);
        let mut m = vec![false; w * h];
        for k in 2..27 {
            for j in 0..5 {
                m[k * w + k + j] = true; // a diagonal band 5 px across
            }
        }
        skeletonize(&mut m, w, h);
        let px: Vec<usize> = (0..m.len()).filter(|&i| m[i]).collect();
        assert!(px.iter().all(|&i| degree(&m, w, h, i) <= 2));
        assert!(px.len() >= 20, "{}", px.len());
        // One connected line: all but its two ends have exactly two neighbours.
        let ends = px.iter().filter(|&&i| degree(&m, w, h, i) == 1).count();
        assert_eq!(ends, 2);
    }
}
