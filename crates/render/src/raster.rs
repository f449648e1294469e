//! Inverse-mapping rasteriser: for each sample, the pixel is undistorted to a ray, the ray is
//! intersected with every plane, the nearest hit is shaded from its texture. The output is the
//! reflectance seen by each pixel, averaged over the pixel's area.
//!
//! Anti-aliasing is adaptive, in three steps:
//! 1. classify a lattice of samples at the pixel **corners** (`(i − 0.5, j − 0.5)`); a class
//!    is (plane, ink);
//! 2. a pixel whose four corners differ is crossed by an edge: it gets `N×N` samples; a pixel
//!    next to one (4-neighbour) is probed at its centre and side midpoints, and supersampled
//!    too if any probe differs (this catches a marker corner poking into a pixel);
//! 3. any other pixel is uniform: its value is that of its corners (for an image texture,
//!    one mip-mapped sample over the pixel's exact footprint, the quad the four corner rays cut
//!    out of the plane).
//!
//! The `N×N` samples use the sheared "n-rooks" pattern: sample `(i, j)` sits at
//! `((i + (j + ½)/N)/N, (j + (i + ½)/N)/N)` in the pixel, so its `N²` x offsets (and y offsets)
//! are all distinct, `1/N²` apart. An axis-aligned edge is then located to `1/(2N²)` px (the
//! worst case; slanted edges do better), against `1/(2N)` for a regular grid; with `N = 6`,
//! 0.014 px. An edge through a pixel centre covers exactly half of the samples.
//!
//! A feature that fits between the corner samples of a pixel and its neighbours (thinner than
//! about a pixel and not touching any lattice point) can be missed; it is below what a detector
//! can resolve anyway. `adaptive = false` supersamples every pixel.

use nalgebra::{Point2, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use tagtrail_geometry::CameraModel;

use crate::buffer::{FloatImage, for_rows};
use crate::error::RenderError;
use crate::ray::{CameraPlane, Hit};
use crate::row_hits::{PlaneLanes, RowHits, trace_planes};
use crate::texture::{Prepared, class};

/// Anti-aliasing settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Antialias {
    /// Samples per axis in a supersampled pixel (`N`, so `N²` samples), 1..=16. Default 6:
    /// axis-aligned edges within 1/72 px, and half-covered pixels exactly half. 1 = point
    /// sampling at the pixel centre.
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Supersample only pixels near an edge (default true); false supersamples every pixel.
    #[serde(default = "yes")]
    pub adaptive: bool,
}

fn default_samples() -> usize {
    6
}
fn yes() -> bool {
    true
}

impl Default for Antialias {
    fn default() -> Self {
        Antialias {
            samples: default_samples(),
            adaptive: true,
        }
    }
}

/// Largest `N`: 256 samples per pixel is already far below 8-bit quantisation.
const MAX_SAMPLES: usize = 16;

impl Antialias {
    /// Checks `samples`.
    pub fn validate(&self) -> Result<(), RenderError> {
        if !(1..=MAX_SAMPLES).contains(&self.samples) {
            return Err(RenderError::invalid(
                "antialias.samples",
                format!("in 1..={MAX_SAMPLES}"),
                self.samples,
            ));
        }
        Ok(())
    }

    /// The sample offsets from the pixel centre, in pixels.
    fn pattern(&self) -> Vec<Vector2<f64>> {
        let n = self.samples;
        let nf = n as f64;
        let mut out = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                out.push(Vector2::new(
                    (i as f64 + (j as f64 + 0.5) / nf) / nf - 0.5,
                    (j as f64 + (i as f64 + 0.5) / nf) / nf - 0.5,
                ));
            }
        }
        out
    }
}

/// How much work the rasteriser did: returned with every render, for tuning and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RasterStats {
    /// Pixels that got `N×N` samples.
    pub supersampled: u64,
    /// Pixels next to an edge that were probed and found uniform.
    pub probed: u64,
    /// Rays traced in total (lattice, probes and supersamples).
    pub rays: u64,
}

impl std::ops::Add for RasterStats {
    type Output = RasterStats;
    fn add(self, o: RasterStats) -> RasterStats {
        RasterStats {
            supersampled: self.supersampled + o.supersampled,
            probed: self.probed + o.probed,
            rays: self.rays + o.rays,
        }
    }
}

/// The planes of one frame, in the camera frame, with their textures and reflectances.
pub(crate) struct Surfaces<'a> {
    pub camera: &'a CameraModel,
    pub planes: Vec<CameraPlane>,
    /// Per plane, the bounding box `[x0, y0, x1, y1]` of its rectangle on the `z = 1` ray
    /// plane, when all its corners are in front of the camera; rays outside cannot hit it.
    pub ray_boxes: Vec<Option<[f64; 4]>>,
    /// The planes and boxes four to a group, for tracing single rays.
    pub lanes: PlaneLanes,
    pub textures: Vec<&'a Prepared>,
    /// Per plane, the reflectance of each class (the image class holds `ink`).
    pub values: Vec<[f32; class::COUNT]>,
    /// Per plane, `paper − ink`, the span of image texels.
    pub image_span: Vec<f32>,
    pub background: f32,
    /// Precomputed rays of the corners and probes, when the camera lies in a grid.
    pub grid: Option<GridView<'a>>,
    /// [`Fidelity::Fast`](crate::Fidelity::Fast): supersample rays interpolated between the
    /// pixel's corner rays instead of solved.
    pub fast: bool,
}

/// Relative depth within which a later plane wins over an earlier one (decals: a marker
/// lying on a sheet at the same depth is drawn on top).
const DECAL_EPSILON: f64 = 1e-9;

/// A lattice point: its ray (NaN when the pixel has no ray) and class key.
#[derive(Clone, Copy)]
struct Corner {
    ray: [f32; 2],
    key: u32,
}

/// Key of a sample: 0 for the background, else `(plane + 1) << 8 | class`.
#[inline]
fn key(plane: usize, class: u8) -> u32 {
    ((plane as u32 + 1) << 8) | class as u32
}

/// The undistorted rays of one camera on its half-pixel grid, solved once: point `(a, b)` is
/// pixel position `(a/2 − ½, b/2 − ½)`, `a ∈ 0..=2W`, `b ∈ 0..=2H`. It holds every lattice
/// corner (`a`, `b` even), pixel centre (both odd) and side midpoint (one odd) the
/// rasteriser's corners and probes look at, for the whole image and for any window of it
/// (a camera whose principal point is shifted by whole pixels): a simulator rendering many
/// images through one camera skips the Newton solve of those rays. The supersamples still
/// solve theirs. The rays are the ones [`rasterize`] solves, to Newton's tolerance (1e-13).
#[derive(Clone)]
pub struct RayGrid {
    camera: CameraModel,
    /// Points per row of each parity plane: `W + 1` even `a`, `W` odd.
    cols: [usize; 2],
    /// `(x, y)` of the ray `(x, y, 1)`, NaN where the pixel has no ray, split by the parity
    /// of `(a, b)` (plane `2·(b & 1) + (a & 1)`, row-major in `(a/2, b/2)`): the lattice
    /// corners (both even) are read row by row and are contiguous, not every other point of
    /// every other row of a 20 MB array.
    planes: [Vec<[f64; 2]>; 4],
}

impl std::fmt::Debug for RayGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RayGrid")
            .field("camera", &self.camera)
            .field("points", &self.planes.iter().map(Vec::len).sum::<usize>())
            .finish()
    }
}

impl RayGrid {
    /// Solves the rays of `camera`'s half-pixel grid (`(2W + 1) × (2H + 1)` points).
    pub fn new(camera: &CameraModel) -> Self {
        let cols = 2 * camera.width as usize + 1;
        let rows = 2 * camera.height as usize + 1;
        let mut rays = vec![[f64::NAN; 2]; cols * rows];
        for (b, row) in rays.chunks_mut(cols).enumerate() {
            let mut solver = RowRays::default();
            for (a, r) in row.iter_mut().enumerate() {
                let q = Point2::new(a as f64 / 2.0 - 0.5, b as f64 / 2.0 - 0.5);
                if let Some(xn) = solver.next(camera, q) {
                    *r = [xn.x, xn.y];
                }
            }
        }
        let (w, h) = (camera.width as usize, camera.height as usize);
        let pcols = [w + 1, w];
        let mut planes: [Vec<[f64; 2]>; 4] = Default::default();
        for (k, plane) in planes.iter_mut().enumerate() {
            let (pa, pb) = (k & 1, k >> 1);
            let prows = if pb == 0 { h + 1 } else { h };
            plane.reserve(pcols[pa] * prows);
            for bb in 0..prows {
                let b = 2 * bb + pb;
                plane.extend((0..pcols[pa]).map(|aa| rays[b * cols + 2 * aa + pa]));
            }
        }
        RayGrid {
            camera: *camera,
            cols: pcols,
            planes,
        }
    }

    /// The camera it was solved for.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// Where `camera` sits in this grid: the whole-pixel offset `(x0, y0)` of its image in
    /// the grid camera's, when it is the same lens with the principal point shifted by whole
    /// pixels and its image lies inside.
    pub(crate) fn offset_of(&self, camera: &CameraModel) -> Option<(usize, usize)> {
        let g = &self.camera;
        if camera.fx != g.fx || camera.fy != g.fy || camera.distortion != g.distortion {
            return None;
        }
        let (dx, dy) = (g.cx - camera.cx, g.cy - camera.cy);
        let (x0, y0) = (dx.round(), dy.round());
        let whole = (dx - x0).abs() < 1e-9 && (dy - y0).abs() < 1e-9;
        if !whole || x0 < 0.0 || y0 < 0.0 {
            return None;
        }
        let (x0, y0) = (x0 as usize, y0 as usize);
        (x0 + camera.width as usize <= g.width as usize
            && y0 + camera.height as usize <= g.height as usize)
            .then_some((x0, y0))
    }
}

/// Undistorted rays of consecutive points along a row: Newton starts from the linear
/// extrapolation of the two previous solutions (second-order close, so it converges in one
/// step), and from the distorted point after a point without a ray.
#[derive(Default)]
struct RowRays {
    prev: [Option<Point2<f64>>; 2],
}

impl RowRays {
    /// The normalised ray `(x, y)` (of `(x, y, 1)`) through pixel position `q`.
    fn next(&mut self, camera: &CameraModel, q: Point2<f64>) -> Option<Point2<f64>> {
        let xd = camera.pixel_to_normalized(&q);
        let guess = match self.prev {
            [Some(a), Some(b)] => Point2::from(b.coords * 2.0 - a.coords),
            [_, Some(b)] => b,
            _ => xd,
        };
        let xn = camera.undistort_from(&xd, &guess);
        self.prev = match xn {
            Some(xn) => [self.prev[1], Some(xn)],
            None => [None, None],
        };
        xn
    }
}

/// A [`RayGrid`] seen from a window camera: grid index `(2·(x + x0) + a, 2·(y + y0) + b)`.
#[derive(Clone, Copy)]
pub(crate) struct GridView<'a> {
    pub grid: &'a RayGrid,
    pub x0: usize,
    pub y0: usize,
}

impl GridView<'_> {
    /// The ray at half-pixel index `(a, b)` of the window (`a = 2i` for lattice column `i`).
    #[inline]
    fn ray(&self, a: usize, b: usize) -> Option<Vector3<f64>> {
        let (pa, pb) = (a & 1, b & 1);
        let i = ((b >> 1) + self.y0) * self.grid.cols[pa] + (a >> 1) + self.x0;
        let [x, y] = self.grid.planes[2 * pb + pa][i];
        x.is_finite().then(|| Vector3::new(x, y, 1.0))
    }

    /// The `n` corner rays of lattice row `j` of the window.
    #[inline]
    fn corner_row(&self, j: usize, n: usize) -> &[[f64; 2]] {
        let start = (j + self.y0) * self.grid.cols[0] + self.x0;
        &self.grid.planes[0][start..start + n]
    }
}

impl Surfaces<'_> {
    /// The nearest plane hit by the ray `v = (x, y, 1)`.
    #[inline]
    pub fn trace(&self, v: &Vector3<f64>) -> Option<(usize, Hit)> {
        debug_assert!(v.z == 1.0, "rays are (x, y, 1)");
        if self.lanes.available() {
            self.lanes.trace(v.x, v.y, 1.0 + DECAL_EPSILON)
        } else {
            trace_planes(&self.planes, &self.ray_boxes, v.x, v.y, 1.0 + DECAL_EPSILON)
        }
    }

    #[inline]
    fn classify(&self, hit: &Option<(usize, Hit)>) -> u32 {
        match hit {
            None => 0,
            Some((i, h)) if h.front => key(*i, self.textures[*i].class_at(h.local)),
            Some((i, _)) => key(*i, class::BACK),
        }
    }

    /// The ray through pixel position `q`, Newton started from `guess`.
    #[inline]
    fn ray(&self, q: Point2<f64>, guess: &Point2<f64>) -> Option<Vector3<f64>> {
        let xd = self.camera.pixel_to_normalized(&q);
        let xn = self.camera.undistort_from(&xd, guess)?;
        Some(Vector3::new(xn.x, xn.y, 1.0))
    }

    /// The texel-space footprint of pixel `(x, y)` on plane `i`: the four corner rays cut
    /// with the infinite plane. `None` when a corner ray misses the plane.
    fn footprint(&self, i: usize, c: [Corner; 4]) -> Option<Footprint> {
        let t = self.textures[i];
        let mut p = [Point2::origin(); 4];
        for (k, corner) in c.iter().enumerate() {
            let v = Vector3::new(corner.ray[0] as f64, corner.ray[1] as f64, 1.0);
            p[k] = t.to_texel(self.planes[i].intersect(&v)?.local)?;
        }
        // Corners in the order (x, y), (x+1, y), (x, y+1), (x+1, y+1).
        let du = ((p[1] - p[0]) + (p[3] - p[2])) / 2.0;
        let dv = ((p[2] - p[0]) + (p[3] - p[1])) / 2.0;
        let centre = Point2::from((p[0].coords + p[1].coords + p[2].coords + p[3].coords) / 4.0);
        Some(Footprint { centre, du, dv })
    }

    /// Reflectance of an image texel value `t` (0..1) on plane `i`.
    #[inline]
    fn image_reflectance(&self, i: usize, t: f64) -> f32 {
        self.values[i][class::IMAGE as usize] + self.image_span[i] * t as f32
    }

    #[inline]
    fn value_of(&self, key: u32) -> f32 {
        if key == 0 {
            self.background
        } else {
            self.values[(key >> 8) as usize - 1][(key & 0xff) as usize]
        }
    }
}

#[derive(Clone, Copy)]
struct Footprint {
    centre: Point2<f64>,
    du: Vector2<f64>,
    dv: Vector2<f64>,
}

/// Renders the reflectance image of `s`.
pub(crate) fn rasterize(s: &Surfaces, aa: &Antialias, parallel: bool) -> (FloatImage, RasterStats) {
    let (w, h) = (s.camera.width as usize, s.camera.height as usize);
    let lw = w + 1;
    let mut lattice = vec![
        Corner {
            ray: [f32::NAN; 2],
            key: 0
        };
        lw * (h + 1)
    ];
    let lattice_rays = for_rows(&mut lattice, lw, parallel, |j, row| {
        if let Some(g) = &s.grid {
            // The row's rays traced plane by plane: the same hits as `trace`, ray by ray.
            let rays = g.corner_row(j, lw);
            let mut hits = RowHits::default();
            hits.reset(lw);
            for (i, p) in s.planes.iter().enumerate() {
                p.hit_row(
                    rays,
                    s.ray_boxes[i],
                    i as u32,
                    1.0 + DECAL_EPSILON,
                    &mut hits,
                );
            }
            for (k, (c, &[x, y])) in row.iter_mut().zip(rays).enumerate() {
                if x.is_finite() {
                    *c = Corner {
                        ray: [x as f32, y as f32],
                        key: s.classify(&hits.get(k)),
                    };
                }
            }
            return row.len() as u64;
        }
        let mut solver = RowRays::default();
        for (i, c) in row.iter_mut().enumerate() {
            let q = Point2::new(i as f64 - 0.5, j as f64 - 0.5);
            if let Some(xn) = solver.next(s.camera, q) {
                let v = Vector3::new(xn.x, xn.y, 1.0);
                *c = Corner {
                    ray: [v.x as f32, v.y as f32],
                    key: s.classify(&s.trace(&v)),
                };
            }
        }
        row.len() as u64
    });

    // An edge crosses a pixel whose corners differ.
    let corners = |x: usize, y: usize| {
        [
            lattice[y * lw + x],
            lattice[y * lw + x + 1],
            lattice[(y + 1) * lw + x],
            lattice[(y + 1) * lw + x + 1],
        ]
    };
    let mut edge = vec![!aa.adaptive; w * h];
    if aa.adaptive {
        for (y, row) in edge.chunks_mut(w.max(1)).enumerate() {
            let (top, bottom) = (&lattice[y * lw..(y + 1) * lw], &lattice[(y + 1) * lw..]);
            for (x, e) in row.iter_mut().enumerate() {
                let k = top[x].key;
                *e = top[x + 1].key != k || bottom[x].key != k || bottom[x + 1].key != k;
            }
        }
    }

    // Pixels on or beside an edge; every other pixel is its corners' value, which for all
    // but image textures is one lookup (the loop below skips straight to it).
    let mut busy = edge.clone();
    if aa.adaptive {
        for y in 0..h {
            let row = &mut busy[y * w..(y + 1) * w];
            let e = &edge[y * w..(y + 1) * w];
            for x in 0..w {
                row[x] |= (x > 0 && e[x - 1]) || (x + 1 < w && e[x + 1]);
            }
            if y > 0 {
                for (b, &a) in row.iter_mut().zip(&edge[(y - 1) * w..y * w]) {
                    *b |= a;
                }
            }
            if y + 1 < h {
                for (b, &a) in row.iter_mut().zip(&edge[(y + 1) * w..(y + 2) * w]) {
                    *b |= a;
                }
            }
        }
    }
    let pattern = aa.pattern();
    let few_samples = pattern.len() <= 4 && !has_image_texture(s);
    let mut out = FloatImage::filled(w, h, 0.0);
    let stats = for_rows(&mut out.data, w, parallel, |y, row| {
        let mut st = RasterStats::default();
        let top = &lattice[y * lw..(y + 1) * lw];
        let busy = &busy[y * w..(y + 1) * w];
        for (x, px) in row.iter_mut().enumerate() {
            if !busy[x] {
                let k = top[x].key;
                if k == 0 || (k & 0xff) as u8 != class::IMAGE {
                    *px = s.value_of(k);
                    continue;
                }
            }
            let c = corners(x, y);
            // Not on an edge, a busy pixel is beside one: probed, unless its samples are no
            // more than the probes (N ≤ 2: 4 samples against 5 probes, which would then
            // take the same samples), when it is sampled at once.
            let full = edge[y * w + x]
                || (busy[x] && few_samples)
                || (busy[x] && {
                    let uniform = probe_is_uniform(s, x, y, &c, &mut st);
                    st.probed += uniform as u64;
                    !uniform
                });
            *px = if full {
                st.supersampled += 1;
                supersample(s, x, y, &c, &pattern, &mut st)
            } else {
                uniform_value(s, &c)
            };
        }
        st
    });
    (
        out,
        stats
            + RasterStats {
                rays: lattice_rays,
                ..Default::default()
            },
    )
}

/// Whether any plane is an image texture: a uniform pixel there is one mip-mapped sample
/// of its footprint, which a few point samples would alias.
fn has_image_texture(s: &Surfaces) -> bool {
    s.textures.iter().any(|t| t.has_image())
}

/// The value of a pixel whose corners agree.
fn uniform_value(s: &Surfaces, c: &[Corner; 4]) -> f32 {
    let k = c[0].key;
    if k != 0 && (k & 0xff) as u8 == class::IMAGE {
        let i = (k >> 8) as usize - 1;
        if let Some(f) = s.footprint(i, *c) {
            let t = s.textures[i].image_value(f.centre, f.du, f.dv);
            return s.image_reflectance(i, t);
        }
    }
    s.value_of(k)
}

/// True when the centre and the side midpoints of the pixel see what its corners see.
fn probe_is_uniform(
    s: &Surfaces,
    x: usize,
    y: usize,
    c: &[Corner; 4],
    st: &mut RasterStats,
) -> bool {
    let (xf, yf) = (x as f64, y as f64);
    let start = Start::new(c);
    for o in [
        Vector2::new(0.0, 0.0),
        Vector2::new(0.0, -0.5),
        Vector2::new(-0.5, 0.0),
        Vector2::new(0.5, 0.0),
        Vector2::new(0.0, 0.5),
    ] {
        st.rays += 1;
        let ray = match &s.grid {
            // o is 0 or ±½: the probe is grid point (2x + 1 + 2·o.x, 2y + 1 + 2·o.y).
            Some(g) => g.ray(
                (2 * x + 1).wrapping_add_signed((2.0 * o.x) as isize),
                (2 * y + 1).wrapping_add_signed((2.0 * o.y) as isize),
            ),
            None => {
                let q = Point2::new(xf + o.x, yf + o.y);
                s.ray(q, &start.at(s, q, o))
            }
        };
        let k = match ray {
            Some(v) => s.classify(&s.trace(&v)),
            None => 0,
        };
        if k != c[0].key {
            return false;
        }
    }
    true
}

/// Newton starts inside a pixel: the bilinear interpolation of its corner rays (within
/// f32 rounding of the solution, so one step converges), or the distorted point itself where
/// a corner has no ray.
struct Start {
    corners: Option<[Vector2<f64>; 4]>,
}

impl Start {
    fn new(c: &[Corner; 4]) -> Self {
        let v = |k: &Corner| Vector2::new(k.ray[0] as f64, k.ray[1] as f64);
        let all = c.iter().all(|k| k.ray[0].is_finite());
        Start {
            corners: all.then(|| [v(&c[0]), v(&c[1]), v(&c[2]), v(&c[3])]),
        }
    }

    /// The start for pixel position `q`, offset `o` from the pixel centre.
    #[inline]
    fn at(&self, s: &Surfaces, q: Point2<f64>, o: Vector2<f64>) -> Point2<f64> {
        match &self.corners {
            Some(c) => {
                let (fx, fy) = (o.x + 0.5, o.y + 0.5);
                let top = c[0] * (1.0 - fx) + c[1] * fx;
                let bottom = c[2] * (1.0 - fx) + c[3] * fx;
                Point2::from(top * (1.0 - fy) + bottom * fy)
            }
            None => s.camera.pixel_to_normalized(&q),
        }
    }
}

/// The mean of the `N×N` samples of pixel `(x, y)`.
fn supersample(
    s: &Surfaces,
    x: usize,
    y: usize,
    c: &[Corner; 4],
    pattern: &[Vector2<f64>],
    st: &mut RasterStats,
) -> f32 {
    let centre = Point2::new(x as f64, y as f64);
    let start = Start::new(c);
    let inv_n = 1.0 / (pattern.len() as f64).sqrt();
    // The footprint of the pixel on the last image plane seen, scaled to one sample.
    let mut cached: Option<(usize, Option<Footprint>)> = None;
    let mut sum = 0.0f64;
    for o in pattern {
        let q = centre + o;
        let guess = start.at(s, q, *o);
        // Newton started from the interpolation moves it by ~1e-4 px at most (the lens is
        // smooth over a pixel): the fast path takes the interpolation as the ray.
        let ray = match (s.fast, &start.corners) {
            (true, Some(_)) => Some(Vector3::new(guess.x, guess.y, 1.0)),
            _ => s.ray(q, &guess),
        };
        let v = match ray {
            Some(v) => v,
            None => {
                sum += s.background as f64;
                continue;
            }
        };
        let hit = s.trace(&v);
        let value = match hit {
            Some((i, h)) if h.front => {
                let t = s.textures[i];
                let cl = t.class_at(h.local);
                if cl == class::IMAGE {
                    let fp = match cached {
                        Some((j, f)) if j == i => f,
                        _ => {
                            let f = s.footprint(i, *c);
                            cached = Some((i, f));
                            f
                        }
                    };
                    let texel = t.to_texel(h.local).unwrap_or(Point2::origin());
                    let (du, dv) = fp.map_or((Vector2::zeros(), Vector2::zeros()), |f| {
                        (f.du * inv_n, f.dv * inv_n)
                    });
                    s.image_reflectance(i, t.image_value(texel, du, dv))
                } else {
                    s.values[i][cl as usize]
                }
            }
            other => s.value_of(s.classify(&other)),
        };
        sum += value as f64;
    }
    st.rays += pattern.len() as u64;
    (sum / pattern.len() as f64) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rooks_pattern_has_distinct_offsets_and_is_centred() {
        for n in 1..=8 {
            let p = Antialias {
                samples: n,
                adaptive: true,
            }
            .pattern();
            assert_eq!(p.len(), n * n);
            let mut xs: Vec<f64> = p.iter().map(|o| o.x).collect();
            xs.sort_by(f64::total_cmp);
            for (k, x) in xs.iter().enumerate() {
                let want = (k as f64 + 0.5) / (n * n) as f64 - 0.5;
                assert!(
                    (x - want).abs() < 1e-12,
                    "n {n}: x offsets are the N² strata"
                );
            }
            let mean: Vector2<f64> = p.iter().sum::<Vector2<f64>>() / p.len() as f64;
            assert!(mean.norm() < 1e-12);
        }
        assert!(
            Antialias {
                samples: 0,
                adaptive: true
            }
            .validate()
            .is_err()
        );
        assert!(
            Antialias {
                samples: 17,
                adaptive: true
            }
            .validate()
            .is_err()
        );
    }
}
