//! Step 2: keep the line. 8-connected components of the mask; components smaller than a
//! fraction of the largest (the corner squares, the marker strip, specks) are dropped, since
//! the track is one connected drawing.

/// Labels 8-connected components of `mask`; returns the kept mask and how many components
/// were dropped.
pub(crate) fn keep_large(
    mask: &[bool],
    w: usize,
    h: usize,
    min_fraction: f64,
) -> (Vec<bool>, usize) {
    let mut label = vec![u32::MAX; mask.len()];
    let mut sizes: Vec<usize> = Vec::new();
    let mut stack = Vec::new();
    for start in 0..mask.len() {
        if !mask[start] || label[start] != u32::MAX {
            continue;
        }
        let id = sizes.len() as u32;
        let mut size = 0;
        label[start] = id;
        stack.push(start);
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = ((i % w) as isize, (i / w) as isize);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as isize || ny >= h as isize {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if mask[j] && label[j] == u32::MAX {
                        label[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        sizes.push(size);
    }
    let largest = sizes.iter().copied().max().unwrap_or(0);
    let keep: Vec<bool> = sizes
        .iter()
        .map(|&s| s as f64 >= min_fraction * largest as f64)
        .collect();
    let dropped = keep.iter().filter(|k| !**k).count();
    let out = label
        .iter()
        .map(|&l| l != u32::MAX && keep[l as usize])
        .collect();
    (out, dropped)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_blobs_go() {
        let (w, h) = (10, 3);
        let mut m = vec![false; w * h];
        for x in 0..8 {
            m[w + x] = true; // a line of 8
        }
        m[9] = true; // a speck, diagonal-touching nothing
        let (out, dropped) = keep_large(&m, w, h, 0.5);
        assert_eq!(dropped, 1);
        assert!(!out[9] && out[w]);
    }
}
