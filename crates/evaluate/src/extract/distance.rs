//! Step 3: how far each line pixel is from the paper (exact Euclidean distance transform,
//! Felzenszwalb & Huttenlocher 2012): the local half-width of the line, in working pixels.

/// Distance from each `true` pixel to the nearest `false` pixel (0 on `false` pixels).
pub(crate) fn distance_transform(mask: &[bool], w: usize, h: usize) -> Vec<f32> {
    const INF: f64 = 1e20;
    let mut f: Vec<f64> = mask.iter().map(|&m| if m { INF } else { 0.0 }).collect();
    let n = w.max(h);
    let (mut d, mut v, mut z, mut col) = (
        vec![0.0; n],
        vec![0usize; n],
        vec![0.0; n + 1],
        vec![0.0; n],
    );
    for x in 0..w {
        for y in 0..h {
            col[y] = f[y * w + x];
        }
        dt1(&col[..h], &mut d[..h], &mut v, &mut z);
        for y in 0..h {
            f[y * w + x] = d[y];
        }
    }
    for y in 0..h {
        col[..w].copy_from_slice(&f[y * w..(y + 1) * w]);
        dt1(&col[..w], &mut d[..w], &mut v, &mut z);
        f[y * w..(y + 1) * w].copy_from_slice(&d[..w]);
    }
    f.iter().map(|&x| (x.sqrt()) as f32).collect()
}

/// 1-D squared distance transform of `f` (lower envelope of parabolas).
fn dt1(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        loop {
            let p = v[k];
            let s = ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64))
                / (2.0 * q as f64 - 2.0 * p as f64);
            if s <= z[k] && k > 0 {
                k -= 1;
            } else {
                k += 1;
                v[k] = q;
                z[k] = s;
                z[k + 1] = f64::INFINITY;
                break;
            }
        }
    }
    let mut k = 0;
    for (q, dq) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        *dq = (q as f64 - p as f64).powi(2) + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_are_euclidean() {
        let (w, h) = (9, 9);
        let mut m = vec![true; w * h];
        m[0] = false; // one background pixel at the corner
        let d = distance_transform(&m, w, h);
        assert_eq!(d[0], 0.0);
        assert!((d[8 * w + 8] - (128f32).sqrt()).abs() < 1e-5);
        assert!((d[3 * w + 4] - 5.0).abs() < 1e-6);
    }
}
