//! The nearest plane hit by rays, the rasteriser's inner loops: a lattice row plane by plane
//! (four rays at a time), and single rays against four planes at a time ([`PlaneLanes`]),
//! with AVX2 where the CPU has it, else one at a time. Every path does the same IEEE
//! operations in the same order (no fused multiply-add), so the hits are the same bits
//! either way, and the same as [`Surfaces::trace`](crate::raster::Surfaces::trace)'s plane
//! loop gives.

use nalgebra::Point2;

use crate::ray::{CameraPlane, Hit};

/// The nearest hits of a row of rays, filled plane by plane by [`CameraPlane::hit_row`].
#[derive(Default)]
pub(crate) struct RowHits {
    /// Plane index of the hit, `u32::MAX` for none.
    pub plane: Vec<u32>,
    /// Depth of the hit, `+∞` for none.
    pub depth: Vec<f64>,
    pub local: Vec<[f64; 2]>,
    pub front: Vec<bool>,
}

impl RowHits {
    /// Clears for `n` rays.
    pub fn reset(&mut self, n: usize) {
        self.plane.clear();
        self.plane.resize(n, u32::MAX);
        self.depth.clear();
        self.depth.resize(n, f64::INFINITY);
        self.local.clear();
        self.local.resize(n, [0.0; 2]);
        self.front.clear();
        self.front.resize(n, false);
    }

    /// Hit `k` as [`Surfaces::trace`](crate::raster::Surfaces::trace) gives it.
    #[inline]
    pub fn get(&self, k: usize) -> Option<(usize, Hit)> {
        (self.plane[k] != u32::MAX).then(|| {
            (
                self.plane[k] as usize,
                Hit {
                    depth: self.depth[k],
                    local: Point2::new(self.local[k][0], self.local[k][1]),
                    front: self.front[k],
                },
            )
        })
    }
}

impl CameraPlane {
    /// [`hit`](Self::hit) for rays `(x, y, 1)` of a row (NaN: no ray), merged into `best` as
    /// plane `index` of [`Surfaces::trace`](crate::raster::Surfaces::trace)'s loop does: a
    /// hit replaces the best so far when it is no deeper than `decal` times it.
    pub fn hit_row(
        &self,
        rays: &[[f64; 2]],
        ray_box: Option<[f64; 4]>,
        index: u32,
        decal: f64,
        best: &mut RowHits,
    ) {
        let bounds = ray_box.unwrap_or([
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::INFINITY,
        ]);
        let mut start = 0;
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present (checked just above).
            start = unsafe { avx2::hit_row(self, rays, bounds, index, decal, best) };
        }
        self.hit_row_scalar(rays, start, bounds, index, decal, best);
    }

    /// Rays `start..` one at a time.
    fn hit_row_scalar(
        &self,
        rays: &[[f64; 2]],
        start: usize,
        [bx0, by0, bx1, by1]: [f64; 4],
        index: u32,
        decal: f64,
        best: &mut RowHits,
    ) {
        let [x0, y0, x1, y1] = self.bounds;
        let (n, o, ex, ey) = (self.normal, self.origin, self.ex, self.ey);
        for (k, &[x, y]) in rays.iter().enumerate().skip(start) {
            // A NaN ray fails every comparison, as it never reaches trace.
            if !(x >= bx0 && x <= bx1 && y >= by0 && y <= by1) {
                continue;
            }
            let denom = n.x * x + n.y * y + n.z * 1.0;
            let depth = self.offset / denom;
            if !(depth > 0.0 && depth < f64::INFINITY) {
                continue;
            }
            let d = [x * depth - o.x, y * depth - o.y, 1.0 * depth - o.z];
            let lx = ex.x * d[0] + ex.y * d[1] + ex.z * d[2];
            let ly = ey.x * d[0] + ey.y * d[1] + ey.z * d[2];
            if !(lx >= x0 && lx <= x1 && ly >= y0 && ly <= y1) {
                continue;
            }
            // No hit yet is depth +∞, which every finite depth is within.
            if depth <= best.depth[k] * decal {
                best.plane[k] = index;
                best.depth[k] = depth;
                best.local[k] = [lx, ly];
                best.front[k] = denom < 0.0;
            }
        }
    }
}

/// The nearest of `planes` hit by the ray `(x, y, 1)`, `ray_boxes` culling as in
/// [`Surfaces::trace`](crate::raster::Surfaces::trace): a later plane wins within relative
/// depth `decal`. One plane at a time; the reference for [`PlaneLanes::trace`].
pub(crate) fn trace_planes(
    planes: &[CameraPlane],
    ray_boxes: &[Option<[f64; 4]>],
    x: f64,
    y: f64,
    decal: f64,
) -> Option<(usize, Hit)> {
    let v = nalgebra::Vector3::new(x, y, 1.0);
    let mut best: Option<(usize, Hit)> = None;
    for (i, p) in planes.iter().enumerate() {
        if let Some([x0, y0, x1, y1]) = ray_boxes[i]
            && !(x >= x0 && x <= x1 && y >= y0 && y <= y1)
        {
            continue;
        }
        if let Some(h) = p.hit(&v)
            && best.is_none_or(|(_, b)| h.depth <= b.depth * decal)
        {
            best = Some((i, h));
        }
    }
    best
}

/// Fields of a plane, one lane each (see [`PlaneLanes`]).
const NX: usize = 0;
const NY: usize = 1;
const NZ: usize = 2;
const OFFSET: usize = 3;
const OX: usize = 4;
const OY: usize = 5;
const OZ: usize = 6;
const EXX: usize = 7;
const EXY: usize = 8;
const EXZ: usize = 9;
const EYX: usize = 10;
const EYY: usize = 11;
const EYZ: usize = 12;
/// The texture rectangle `x0, y0, x1, y1`, then the ray box.
const RECT: usize = 13;
const RAY_BOX: usize = 17;
const FIELDS: usize = 21;

/// Planes four to a group, one per lane, to trace one ray against four planes at once
/// (probes and supersamples, which are single rays). Lanes past the last plane have a NaN
/// offset, so they are never hit.
#[derive(Clone)]
pub(crate) struct PlaneLanes {
    groups: Vec<[[f64; 4]; FIELDS]>,
    avx2: bool,
}

impl PlaneLanes {
    /// The lanes of `planes` with their ray boxes (`None`: no culling).
    pub fn new(planes: &[CameraPlane], ray_boxes: &[Option<[f64; 4]>]) -> Self {
        let mut groups = Vec::with_capacity(planes.len().div_ceil(4));
        for (chunk, boxes) in planes.chunks(4).zip(ray_boxes.chunks(4)) {
            let mut g = [[0.0; 4]; FIELDS];
            g[OFFSET] = [f64::NAN; 4];
            for (lane, (p, b)) in chunk.iter().zip(boxes).enumerate() {
                let values = [
                    p.normal.x, p.normal.y, p.normal.z, p.offset, p.origin.x, p.origin.y,
                    p.origin.z, p.ex.x, p.ex.y, p.ex.z, p.ey.x, p.ey.y, p.ey.z,
                ];
                for (f, v) in values.into_iter().enumerate() {
                    g[f][lane] = v;
                }
                let b = b.unwrap_or([
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                    f64::INFINITY,
                ]);
                for k in 0..4 {
                    g[RECT + k][lane] = p.bounds[k];
                    g[RAY_BOX + k][lane] = b[k];
                }
            }
            groups.push(g);
        }
        #[cfg(target_arch = "x86_64")]
        let avx2 = std::arch::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = false;
        PlaneLanes { groups, avx2 }
    }

    /// Whether [`trace`](Self::trace) can run here (else use [`trace_planes`]).
    pub fn available(&self) -> bool {
        self.avx2
    }

    /// [`trace_planes`] for the ray `(x, y, 1)`, four planes at a time; call only when
    /// [`available`](Self::available).
    #[inline]
    pub fn trace(&self, x: f64, y: f64, decal: f64) -> Option<(usize, Hit)> {
        #[cfg(target_arch = "x86_64")]
        {
            assert!(self.avx2);
            // SAFETY: AVX2 is present (checked when built, asserted above).
            unsafe { avx2::trace(&self.groups, x, y, decal) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (x, y, decal);
            unreachable!("PlaneLanes::trace without AVX2")
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use super::*;

    /// Four ray–plane tests in lanes: a plane per lane (or one plane in all four).
    struct Planes4 {
        n: [__m256d; 3],
        offset: __m256d,
        o: [__m256d; 3],
        ex: [__m256d; 3],
        ey: [__m256d; 3],
        /// The texture rectangle, then the ray box, `[x0, y0, x1, y1]` each.
        rect: [__m256d; 4],
        ray_box: [__m256d; 4],
    }

    /// What four tests found. `hit` is all ones in a lane whose ray lies in the ray box and
    /// meets the plane ahead on its rectangle.
    struct Hits4 {
        hit: __m256d,
        depth: __m256d,
        lx: __m256d,
        ly: __m256d,
        denom: __m256d,
    }

    /// All ones in the lanes where `(x, y)` lies in `[b0, b2] × [b1, b3]` (NaN never does).
    #[target_feature(enable = "avx2")]
    #[inline]
    fn within(x: __m256d, y: __m256d, b: &[__m256d; 4]) -> __m256d {
        _mm256_and_pd(
            _mm256_and_pd(
                _mm256_cmp_pd(x, b[0], _CMP_GE_OQ),
                _mm256_cmp_pd(x, b[2], _CMP_LE_OQ),
            ),
            _mm256_and_pd(
                _mm256_cmp_pd(y, b[1], _CMP_GE_OQ),
                _mm256_cmp_pd(y, b[3], _CMP_LE_OQ),
            ),
        )
    }

    /// The tests of rays `(x, y, 1)`, with [`CameraPlane::hit`]'s operations in its order;
    /// `None` when no lane's ray lies in its ray box.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn hits4(p: &Planes4, x: __m256d, y: __m256d) -> Option<Hits4> {
        let in_box = within(x, y, &p.ray_box);
        if _mm256_movemask_pd(in_box) == 0 {
            return None;
        }
        let denom = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(p.n[0], x), _mm256_mul_pd(p.n[1], y)),
            p.n[2],
        );
        let depth = _mm256_div_pd(p.offset, denom);
        let ahead = _mm256_and_pd(
            _mm256_cmp_pd(depth, _mm256_setzero_pd(), _CMP_GT_OQ),
            _mm256_cmp_pd(depth, _mm256_set1_pd(f64::INFINITY), _CMP_LT_OQ),
        );
        let d = [
            _mm256_sub_pd(_mm256_mul_pd(x, depth), p.o[0]),
            _mm256_sub_pd(_mm256_mul_pd(y, depth), p.o[1]),
            _mm256_sub_pd(depth, p.o[2]),
        ];
        let dot = |e: &[__m256d; 3]| {
            _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(e[0], d[0]), _mm256_mul_pd(e[1], d[1])),
                _mm256_mul_pd(e[2], d[2]),
            )
        };
        let (lx, ly) = (dot(&p.ex), dot(&p.ey));
        let hit = _mm256_and_pd(_mm256_and_pd(in_box, ahead), within(lx, ly, &p.rect));
        Some(Hits4 {
            hit,
            depth,
            lx,
            ly,
            denom,
        })
    }

    /// [`CameraPlane::hit_row`] for the first multiple of four rays; returns how many it did.
    #[target_feature(enable = "avx2")]
    pub(super) fn hit_row(
        p: &CameraPlane,
        rays: &[[f64; 2]],
        [bx0, by0, bx1, by1]: [f64; 4],
        index: u32,
        decal: f64,
        best: &mut RowHits,
    ) -> usize {
        let n4 = rays.len() / 4 * 4;
        assert!(best.depth.len() >= n4 && best.local.len() >= n4);
        assert!(best.plane.len() >= n4 && best.front.len() >= n4);
        let s = _mm256_set1_pd;
        let [x0, y0, x1, y1] = p.bounds;
        let (n, o, ex, ey) = (p.normal, p.origin, p.ex, p.ey);
        let plane = Planes4 {
            n: [s(n.x), s(n.y), s(n.z)],
            offset: s(p.offset),
            o: [s(o.x), s(o.y), s(o.z)],
            ex: [s(ex.x), s(ex.y), s(ex.z)],
            ey: [s(ey.x), s(ey.y), s(ey.z)],
            rect: [s(x0), s(y0), s(x1), s(y1)],
            ray_box: [s(bx0), s(by0), s(bx1), s(by1)],
        };
        let decal = s(decal);
        let mut k = 0;
        while k < n4 {
            // SAFETY: k + 4 <= n4 <= every slice's length (asserted); unaligned loads and
            // stores of plain f64 data.
            unsafe {
                let r = rays.as_ptr().add(k) as *const f64;
                let (a, b) = (_mm256_loadu_pd(r), _mm256_loadu_pd(r.add(4)));
                // [x0 y0 x1 y1], [x2 y2 x3 y3] → x, y in ray order.
                let x = _mm256_permute4x64_pd(_mm256_unpacklo_pd(a, b), 0b11_01_10_00);
                let y = _mm256_permute4x64_pd(_mm256_unpackhi_pd(a, b), 0b11_01_10_00);
                let Some(h) = hits4(&plane, x, y) else {
                    k += 4;
                    continue;
                };
                let old = _mm256_loadu_pd(best.depth.as_ptr().add(k));
                let nearer = _mm256_cmp_pd(h.depth, _mm256_mul_pd(old, decal), _CMP_LE_OQ);
                let take = _mm256_and_pd(h.hit, nearer);
                let bits = _mm256_movemask_pd(take);
                if bits == 0 {
                    k += 4;
                    continue;
                }
                _mm256_storeu_pd(
                    best.depth.as_mut_ptr().add(k),
                    _mm256_blendv_pd(old, h.depth, take),
                );
                // [lx0 ly0 lx2 ly2], [lx1 ly1 lx3 ly3] → rays 0 1, rays 2 3.
                let lo = _mm256_unpacklo_pd(h.lx, h.ly);
                let hi = _mm256_unpackhi_pd(h.lx, h.ly);
                let pairs_lo = _mm256_permute2f128_pd(lo, hi, 0x20);
                let pairs_hi = _mm256_permute2f128_pd(lo, hi, 0x31);
                let take_lo = _mm256_permute4x64_pd(take, 0b01_01_00_00);
                let take_hi = _mm256_permute4x64_pd(take, 0b11_11_10_10);
                let l = best.local.as_mut_ptr().add(k) as *mut f64;
                _mm256_storeu_pd(l, _mm256_blendv_pd(_mm256_loadu_pd(l), pairs_lo, take_lo));
                _mm256_storeu_pd(
                    l.add(4),
                    _mm256_blendv_pd(_mm256_loadu_pd(l.add(4)), pairs_hi, take_hi),
                );
                let front =
                    _mm256_movemask_pd(_mm256_cmp_pd(h.denom, _mm256_setzero_pd(), _CMP_LT_OQ));
                for lane in 0..4 {
                    if bits >> lane & 1 == 1 {
                        *best.plane.get_unchecked_mut(k + lane) = index;
                        *best.front.get_unchecked_mut(k + lane) = front >> lane & 1 == 1;
                    }
                }
            }
            k += 4;
        }
        n4
    }

    /// [`super::PlaneLanes::trace`].
    #[target_feature(enable = "avx2")]
    pub(super) fn trace(
        groups: &[[[f64; 4]; FIELDS]],
        x: f64,
        y: f64,
        decal: f64,
    ) -> Option<(usize, Hit)> {
        let (vx, vy) = (_mm256_set1_pd(x), _mm256_set1_pd(y));
        let mut best: Option<(usize, Hit)> = None;
        for (gi, g) in groups.iter().enumerate() {
            // SAFETY: loads of [f64; 4] arrays.
            let f = |k: usize| unsafe { _mm256_loadu_pd(g[k].as_ptr()) };
            let planes = Planes4 {
                n: [f(NX), f(NY), f(NZ)],
                offset: f(OFFSET),
                o: [f(OX), f(OY), f(OZ)],
                ex: [f(EXX), f(EXY), f(EXZ)],
                ey: [f(EYX), f(EYY), f(EYZ)],
                rect: [f(RECT), f(RECT + 1), f(RECT + 2), f(RECT + 3)],
                ray_box: [f(RAY_BOX), f(RAY_BOX + 1), f(RAY_BOX + 2), f(RAY_BOX + 3)],
            };
            let Some(h) = hits4(&planes, vx, vy) else {
                continue;
            };
            let bits = _mm256_movemask_pd(h.hit);
            if bits == 0 {
                continue;
            }
            let (mut dv, mut xv, mut yv, mut nv) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
            // SAFETY: stores into [f64; 4] arrays.
            unsafe {
                _mm256_storeu_pd(dv.as_mut_ptr(), h.depth);
                _mm256_storeu_pd(xv.as_mut_ptr(), h.lx);
                _mm256_storeu_pd(yv.as_mut_ptr(), h.ly);
                _mm256_storeu_pd(nv.as_mut_ptr(), h.denom);
            }
            // In plane order, as the one-plane loop decides.
            for lane in 0..4 {
                if bits >> lane & 1 == 1 && best.is_none_or(|(_, b)| dv[lane] <= b.depth * decal) {
                    let local = nalgebra::Point2::new(xv[lane], yv[lane]);
                    let front = nv[lane] < 0.0;
                    best = Some((
                        4 * gi + lane,
                        Hit {
                            depth: dv[lane],
                            local,
                            front,
                        },
                    ));
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    use tagtrail_geometry::{Pose, Rng};

    /// Rays over a plane's edges, some NaN, some that miss it, through both faces.
    fn rays(rng: &mut Rng, n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                if i % 17 == 5 {
                    [f64::NAN; 2]
                } else {
                    [rng.range(-0.6, 0.6), rng.range(-0.45, 0.45)]
                }
            })
            .collect()
    }

    /// A sheet facing the camera 2 m away (slightly turned) with a decal on it, a sheet
    /// 1.5 m away seen from behind, and a floor 0.3 m below reaching behind the camera.
    fn planes() -> Vec<CameraPlane> {
        let facing = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.1, 0.05);
        let sheet = Pose::from_parts(Translation3::new(-0.5, 0.3, 2.0), facing);
        let floor = Pose::from_parts(
            Translation3::new(0.0, 0.3, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2),
        );
        vec![
            CameraPlane::new(&sheet, [0.0, 0.0, 1.0, 0.6]),
            CameraPlane::new(&sheet, [0.2, 0.2, 0.5, 0.4]),
            CameraPlane::new(
                &Pose::from_parts(
                    Translation3::new(0.2, -0.5, 1.5),
                    UnitQuaternion::identity(),
                ),
                [0.0, 0.0, 0.6, 0.6],
            ),
            CameraPlane::new(&floor, [-3.0, -3.0, 3.0, 3.0]),
        ]
    }

    #[test]
    fn lane_wise_and_scalar_rows_give_the_same_bits() {
        let mut rng = Rng::new(3);
        for n in [0, 3, 4, 9, 64, 641] {
            let row = rays(&mut rng, n);
            let mut fast = RowHits::default();
            let mut slow = RowHits::default();
            fast.reset(n);
            slow.reset(n);
            for (i, p) in planes().iter().enumerate() {
                let ray_box = (i == 1).then_some([-0.2, -0.2, 0.2, 0.1]);
                p.hit_row(&row, ray_box, i as u32, 1.0 + 1e-9, &mut fast);
                let b = ray_box.unwrap_or([
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                    f64::INFINITY,
                ]);
                p.hit_row_scalar(&row, 0, b, i as u32, 1.0 + 1e-9, &mut slow);
            }
            assert_eq!(fast.plane, slow.plane, "n {n}");
            assert_eq!(fast.front, slow.front, "n {n}");
            let bits = |v: &[f64]| v.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast.depth), bits(&slow.depth), "n {n}");
            let flat = |v: &[[f64; 2]]| v.iter().flatten().map(|d| d.to_bits()).collect::<Vec<_>>();
            assert_eq!(flat(&fast.local), flat(&slow.local), "n {n}");
            if n == 641 {
                // Every kind of outcome occurs: each plane wins somewhere, and some rays miss.
                for i in 0..4 {
                    assert!(fast.plane.contains(&i), "plane {i} never nearest");
                }
                assert!(fast.plane.contains(&u32::MAX));
                assert!(fast.front.contains(&true) && fast.front.contains(&false));
            }
        }
    }

    #[test]
    fn a_row_gives_the_hits_of_tracing_ray_by_ray() {
        let mut rng = Rng::new(4);
        let row = rays(&mut rng, 333);
        let planes = planes();
        let mut hits = RowHits::default();
        hits.reset(row.len());
        for (i, p) in planes.iter().enumerate() {
            p.hit_row(&row, None, i as u32, 1.0 + 1e-9, &mut hits);
        }
        for (k, &[x, y]) in row.iter().enumerate() {
            let v = Vector3::new(x, y, 1.0);
            let mut want: Option<(usize, Hit)> = None;
            if x.is_finite() {
                for (i, p) in planes.iter().enumerate() {
                    if let Some(h) = p.hit(&v)
                        && want.is_none_or(|(_, b)| h.depth <= b.depth * (1.0 + 1e-9))
                    {
                        want = Some((i, h));
                    }
                }
            }
            let got = hits.get(k);
            assert_eq!(got.map(|g| g.0), want.map(|w| w.0), "ray {k}");
            if let (Some((_, g)), Some((_, w))) = (got, want) {
                assert_eq!(g.depth.to_bits(), w.depth.to_bits());
                assert_eq!(g.local, w.local);
                assert_eq!(g.front, w.front);
            }
        }
    }

    #[test]
    fn four_planes_at_a_time_trace_the_same_bits_as_one_at_a_time() {
        let mut rng = Rng::new(5);
        // Two groups: the four test planes and two more (one lane group half empty).
        let mut planes = planes();
        planes.extend(planes.clone().into_iter().take(2));
        for n in [1, 3, 4, 6] {
            let planes = &planes[..n];
            let boxes: Vec<_> = (0..n)
                .map(|i| (i % 3 == 1).then_some([-0.2, -0.2, 0.2, 0.1]))
                .collect();
            let lanes = PlaneLanes::new(planes, &boxes);
            if !lanes.available() {
                eprintln!("no AVX2 here: the lane trace is not used, nothing to compare");
                return;
            }
            let mut seen = std::collections::HashSet::new();
            for [x, y] in rays(&mut rng, 2000) {
                let want = trace_planes(planes, &boxes, x, y, 1.0 + 1e-9);
                let got = lanes.trace(x, y, 1.0 + 1e-9);
                assert_eq!(got.map(|g| g.0), want.map(|w| w.0), "n {n} ray {x} {y}");
                if let (Some((i, g)), Some((_, w))) = (got, want) {
                    assert_eq!(g.depth.to_bits(), w.depth.to_bits());
                    assert_eq!(g.local.x.to_bits(), w.local.x.to_bits());
                    assert_eq!(g.local.y.to_bits(), w.local.y.to_bits());
                    assert_eq!(g.front, w.front);
                    seen.insert(i);
                }
            }
            // Every plane is the nearest somewhere; repeats of the first two (n = 6) win
            // over them, as later planes at the same depth do.
            let nearest = match n {
                4 => 0..4,
                6 => 2..6,
                _ => 0..0,
            };
            assert!(
                nearest.clone().all(|i| seen.contains(&i)),
                "n {n}: {seen:?}"
            );
        }
    }
}
