//! The renderer: a scene with its textures prepared once, rendered as often as poses change.
//! A render is four steps: planes into the camera frame, rasterise reflectance, light it, and
//! degrade it to 8 bits; the truth comes from the same camera-frame planes.

use std::sync::Arc;

use tagtrail_geometry::{Pose, Rng};
use tagtrail_image::GrayImage;

use crate::Fidelity;
use crate::buffer::FloatImage;
use crate::error::RenderError;
use crate::raster::{Antialias, GridView, RasterStats, RayGrid, Surfaces, rasterize};
use crate::ray::CameraPlane;
use crate::row_hits::PlaneLanes;
use crate::scene::{Scene, Texture, check_pose};
use crate::texture::{Assets, PlaneMarkers, Prepared, class};
use crate::truth::{self, PlaneInfo, Truth};

/// One rendered image with its truth.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// The 8-bit gray image, `camera.width × camera.height`.
    pub image: GrayImage,
    /// What is exactly known about it.
    pub truth: Truth,
    /// Rasteriser work counts.
    pub stats: RasterStats,
}

/// A scene ready to render.
#[derive(Debug, Clone)]
pub struct Renderer {
    scene: Scene,
    prepared: Vec<Prepared>,
    markers: Vec<Option<PlaneMarkers>>,
    parallel: bool,
    grids: Vec<Arc<RayGrid>>,
    fidelity: Fidelity,
}

impl Renderer {
    /// Validates the scene and prepares its textures (dictionaries, layouts, clutter, image
    /// pyramids). Image textures take their pixels from `assets`.
    pub fn new(scene: Scene, assets: &Assets) -> Result<Self, RenderError> {
        scene.validate()?;
        let mut prepared = Vec::with_capacity(scene.planes.len());
        let mut markers = Vec::with_capacity(scene.planes.len());
        for (i, plane) in scene.planes.iter().enumerate() {
            let (p, m) = Prepared::new(&plane.texture, assets, &format!("planes[{i}]"))?;
            prepared.push(p);
            markers.push(m);
        }
        Ok(Renderer {
            scene,
            prepared,
            markers,
            parallel: false,
            grids: Vec::new(),
            fidelity: Fidelity::Reference,
        })
    }

    /// The scene as it stands (with the latest poses).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Renders rows on the rayon thread pool (default off: one thread). The image is the same
    /// either way.
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// Uses the rays of `grid` (solved once for a camera) for every camera that is that
    /// camera or a window of it (see [`set_camera`](Self::set_camera)); other cameras solve
    /// their own. `None` drops it (and any added). The image is the same either way, up to
    /// rays that agree to Newton's tolerance.
    pub fn set_ray_grid(&mut self, grid: Option<Arc<RayGrid>>) {
        self.grids = grid.into_iter().collect();
    }

    /// Adds a grid beside those set (another camera: a binned image of the same lens, say);
    /// a camera uses the first grid it lies in.
    pub fn add_ray_grid(&mut self, grid: Arc<RayGrid>) {
        self.grids.push(grid);
    }

    /// Chooses exact or fast rendering (default [`Fidelity::Reference`]); applies to the
    /// rasteriser and to the degradations of [`render_frame`](Self::render_frame).
    pub fn set_fidelity(&mut self, fidelity: Fidelity) {
        self.fidelity = fidelity;
    }

    /// The fidelity set.
    pub fn fidelity(&self) -> Fidelity {
        self.fidelity
    }

    /// Moves the camera.
    pub fn set_camera_pose(&mut self, t_world_camera: Pose) -> Result<(), RenderError> {
        check_pose("t_world_camera", &t_world_camera)?;
        self.scene.t_world_camera = t_world_camera;
        Ok(())
    }

    /// Changes the camera. A window `[x0, x0 + w) × [y0, y0 + h)` of a larger image renders
    /// exactly (same pixels) as the same camera with `cx − x0`, `cy − y0` and size `w × h`:
    /// a simulator can render only the region its detector will read.
    pub fn set_camera(
        &mut self,
        camera: tagtrail_geometry::CameraModel,
    ) -> Result<(), RenderError> {
        camera.validate()?;
        self.scene.camera = camera;
        Ok(())
    }

    /// Changes the anti-aliasing (a binned image wants more samples per axis to locate its
    /// edges as finely as the image it bins).
    pub fn set_antialias(&mut self, antialias: Antialias) -> Result<(), RenderError> {
        antialias.validate()?;
        self.scene.antialias = antialias;
        Ok(())
    }

    /// Moves plane `index`.
    pub fn set_plane_pose(&mut self, index: usize, t_world_plane: Pose) -> Result<(), RenderError> {
        let name = format!("planes[{index}].t_world_plane");
        check_pose(&name, &t_world_plane)?;
        let n = self.scene.planes.len();
        let plane = self
            .scene
            .planes
            .get_mut(index)
            .ok_or_else(|| RenderError::invalid(name, format!("an index below {n}"), index))?;
        plane.t_world_plane = t_world_plane;
        Ok(())
    }

    /// Renders frame 0 at time 0.
    pub fn render(&self) -> Result<Rendered, RenderError> {
        self.render_frame(0, 0.0)
    }

    /// Renders frame `frame` (its noise is drawn from `Rng::fork(seed, frame)`).
    pub fn render_frame(&self, frame: u64, timestamp: f64) -> Result<Rendered, RenderError> {
        let surfaces = self.surfaces();
        let (mut signal, stats) = rasterize(&surfaces, &self.scene.antialias, self.parallel);
        self.scene.photometric.apply(&mut signal, self.parallel);
        let frame_seed = Rng::fork(self.scene.seed, frame).next_u64();
        let image =
            self.scene
                .degradations
                .apply_with(signal, frame_seed, self.parallel, self.fidelity)?;
        let truth = self.truth_with(&surfaces, frame, timestamp);
        Ok(Rendered {
            image,
            truth,
            stats,
        })
    }

    /// The reflectance each pixel sees (0..1, area-averaged), before lighting and
    /// degradations: the rasteriser's exact output.
    pub fn render_reflectance(&self) -> (FloatImage, RasterStats) {
        rasterize(&self.surfaces(), &self.scene.antialias, self.parallel)
    }

    /// The truth of the current poses, without rendering.
    pub fn truth(&self, frame: u64, timestamp: f64) -> Truth {
        self.truth_with(&self.surfaces(), frame, timestamp)
    }

    fn truth_with(&self, surfaces: &Surfaces, frame: u64, timestamp: f64) -> Truth {
        let infos: Vec<PlaneInfo> = self
            .scene
            .planes
            .iter()
            .zip(&self.markers)
            .map(|(p, m)| PlaneInfo {
                name: &p.name,
                kind: kind_name(&p.texture),
                t_world_plane: p.t_world_plane,
                markers: m.as_ref(),
            })
            .collect();
        truth::compute(
            frame,
            timestamp,
            &self.scene.t_world_camera,
            &infos,
            surfaces,
        )
    }

    /// The planes in the camera frame, with the reflectance of each class.
    fn surfaces(&self) -> Surfaces<'_> {
        let s = &self.scene;
        let ph = &s.photometric;
        let t_camera_world = s.t_world_camera.inverse();
        let mut planes = Vec::with_capacity(s.planes.len());
        let mut ray_boxes = Vec::with_capacity(s.planes.len());
        let mut values = Vec::with_capacity(s.planes.len());
        let mut image_span = Vec::with_capacity(s.planes.len());
        for (plane, prepared) in s.planes.iter().zip(&self.prepared) {
            let t_camera_plane = t_camera_world * plane.t_world_plane;
            let bounds = prepared.bounds();
            planes.push(CameraPlane::new(&t_camera_plane, bounds));
            ray_boxes.push(ray_box(&t_camera_plane, bounds));
            let mut v = [0.0f32; class::COUNT];
            v[class::BACKGROUND as usize] = s.background as f32;
            v[class::BLACK as usize] = ph.ink as f32;
            v[class::WHITE as usize] = ph.paper as f32;
            v[class::SOLID as usize] = match plane.texture {
                Texture::Solid { level, .. } => level as f32,
                _ => ph.paper as f32,
            };
            v[class::IMAGE as usize] = ph.ink as f32;
            v[class::BACK as usize] = ph.paper as f32;
            values.push(v);
            image_span.push((ph.paper - ph.ink) as f32);
        }
        Surfaces {
            camera: &s.camera,
            lanes: PlaneLanes::new(&planes, &ray_boxes),
            planes,
            ray_boxes,
            textures: self.prepared.iter().collect(),
            values,
            image_span,
            background: s.background as f32,
            grid: self.grids.iter().find_map(|grid| {
                let (x0, y0) = grid.offset_of(&s.camera)?;
                Some(GridView { grid, x0, y0 })
            }),
            fast: self.fidelity == Fidelity::Fast,
        }
    }
}

/// The bounding box of a plane's rectangle on the `z = 1` ray plane: rays outside cannot hit
/// it. A rectangle reaching behind the camera (a floor under it) is first clipped to
/// `z ≥ z_near = d·1e-6`, `d` the plane's distance from the optical centre: the part cut off
/// projects beyond `√(d² − z_near²)/z_near ≈ 10⁶` (more than 89.9999° off the axis), where
/// no camera's ray lies. `None` (no culling) for a plane through the optical centre.
fn ray_box(t_camera_plane: &Pose, b: [f64; 4]) -> Option<[f64; 4]> {
    let corners = [(b[0], b[1]), (b[2], b[1]), (b[2], b[3]), (b[0], b[3])]
        .map(|(x, y)| t_camera_plane * nalgebra::Point3::new(x, y, 0.0));
    if corners
        .iter()
        .any(|p| !(p.coords.iter().all(|c| c.is_finite())))
    {
        return None;
    }
    let mut projected = Vec::with_capacity(5);
    if corners.iter().all(|p| p.z > 1e-12) {
        projected.extend(corners.iter().map(|p| (p.x / p.z, p.y / p.z)));
    } else {
        let normal = t_camera_plane.rotation * nalgebra::Vector3::z();
        let d = normal.dot(&t_camera_plane.translation.vector).abs();
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let z_near = d * 1e-6;
        // Sutherland–Hodgman against the one plane z = z_near.
        for k in 0..4 {
            let (p, q) = (corners[k], corners[(k + 1) % 4]);
            if p.z >= z_near {
                projected.push((p.x / p.z, p.y / p.z));
            }
            if (p.z >= z_near) != (q.z >= z_near) {
                let t = (z_near - p.z) / (q.z - p.z);
                let c = p + (q - p) * t;
                projected.push((c.x / z_near, c.y / z_near));
            }
        }
    }
    let mut bx = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for (u, v) in projected {
        bx = [bx[0].min(u), bx[1].min(v), bx[2].max(u), bx[3].max(v)];
    }
    // Widened by a relative hair so that rays on the very edge are still tested exactly.
    // (An empty box, the plane wholly behind, stays empty: no ray is tested.)
    let pad = 1e-12 * (1.0 + bx.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    Some([bx[0] - pad, bx[1] - pad, bx[2] + pad, bx[3] + pad])
}

fn kind_name(t: &Texture) -> &'static str {
    match t {
        Texture::Marker(_) => "marker",
        Texture::Layout { .. } => "layout",
        Texture::Image { .. } => "image",
        Texture::Solid { .. } => "solid",
        Texture::Clutter(_) => "clutter",
    }
}
