//! The simulated world seen by the robot's camera: the dock face (the marker on a panel with
//! clutter around it), a cluttered wall behind and the floor, rendered by `tagtrail-render`
//! with the camera's real distortion, sensor noise, defocus and motion blur.
//!
//! Only the window the detector will read is rendered ([`Roi`]): while the marker is tracked
//! that is a box around its last corners, otherwise the whole image. Pixels outside it are
//! never looked at, so the detector sees exactly what a full render would give it there.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tagtrail_geometry::{CameraModel, Pose, Rng};
use tagtrail_image::GrayImage;
use tagtrail_render::{
    Antialias, Assets, ClutterSpec, Degradations, Fidelity, FloatImage, MarkerTexture, Photometric,
    Plane, RayGrid, Renderer, Scene, Texture,
};

use crate::error::DockError;
use crate::frames::{Se2, marker_on_face};
use crate::perception::Roi;
use crate::sim::SimConfig;

/// Width and height of the dock's front panel, metres.
const PANEL: [f64; 2] = [0.5, 0.32];
/// White quiet zone around the marker, metres.
const QUIET_ZONE: f64 = 0.012;

/// The world at `t_world_dock` (marker normal along the dock's x).
#[derive(Clone)]
pub struct World {
    renderer: Renderer,
    camera: CameraModel,
    degradations: Degradations,
    photometric: Photometric,
    exposure_s: f64,
    /// `T_world_marker`.
    pub t_world_marker: Pose,
    /// The last window's reflectance, with its camera pose and binning: a robot standing
    /// still sees the same scene again (only the noise is drawn anew), so it is not
    /// rasterised twice.
    last: Option<(Pose, Roi, usize, FloatImage)>,
    reuse: bool,
    /// Binnings whose camera has its rays solved ([`Self::prepare_binning`]).
    binnings: Vec<usize>,
    /// Anti-aliasing samples per axis of a full-resolution pixel.
    samples: usize,
}

impl World {
    /// Builds the scene once; `camera` is the full image's camera.
    pub fn new(sim: &SimConfig, t_world_dock: &Se2) -> Result<Self, DockError> {
        let t_world_marker = marker_on_face(t_world_dock, sim.marker_height);
        let face = t_world_marker.rotation;
        // Sheets have their origin at the bottom-left corner (plane x = marker x, y = up).
        let sheet = |centre_offset_x: f64, bottom_z: f64, w: f64, back: f64| {
            let local = Vector3::new(-w / 2.0 + centre_offset_x, 0.0, -back);
            let mut p = face * local + t_world_marker.translation.vector;
            p.z = bottom_z;
            Pose::from_parts(Translation3::from(p), face)
        };
        let floor = Pose::from_parts(
            Translation3::new(t_world_dock.x - 1.0, t_world_dock.y - 2.5, 0.0),
            UnitQuaternion::identity(),
        );
        let planes = vec![
            Plane {
                name: "floor".into(),
                t_world_plane: floor,
                texture: Texture::Solid {
                    size: [5.0, 5.0],
                    level: 0.3,
                },
            },
            Plane {
                name: "wall".into(),
                t_world_plane: sheet(0.0, 0.0, 3.0, 0.05),
                texture: Texture::Clutter(ClutterSpec {
                    size: [3.0, 1.2],
                    seed: sim.scene_seed,
                    count: 40,
                    min_side: 0.04,
                    max_side: 0.25,
                }),
            },
            Plane {
                name: "dock".into(),
                t_world_plane: sheet(0.0, 0.0, PANEL[0], 0.0),
                texture: Texture::Clutter(ClutterSpec {
                    size: PANEL,
                    seed: sim.scene_seed + 1,
                    count: 14,
                    min_side: 0.015,
                    max_side: 0.06,
                }),
            },
            Plane {
                name: "marker".into(),
                t_world_plane: t_world_marker,
                texture: Texture::Marker(MarkerTexture {
                    dictionary: sim.dictionary.clone(),
                    id: sim.printed_id,
                    side: sim.marker_side,
                    border_bits: 1,
                    margin: QUIET_ZONE,
                }),
            },
        ];
        let scene = Scene {
            camera: sim.camera,
            t_world_camera: Pose::identity(),
            background: 0.55,
            planes,
            antialias: Antialias {
                samples: sim.antialias_samples,
                adaptive: true,
            },
            photometric: Photometric::default(),
            degradations: Degradations::default(),
            seed: 0,
        };
        let mut renderer = Renderer::new(scene, &Assets::new())?;
        // Every image is the full camera or a window of it: its corner and probe rays are
        // solved once here (≈0.2 s), not in every render.
        renderer.set_ray_grid(Some(std::sync::Arc::new(RayGrid::new(&sim.camera))));
        let fidelity = if sim.fast_render {
            Fidelity::Fast
        } else {
            Fidelity::Reference
        };
        renderer.set_fidelity(fidelity);
        let degradations = Degradations {
            blur_sigma: sim.blur_sigma,
            noise_sigma: sim.noise_sigma,
            shot_noise: sim.shot_noise,
            ..Degradations::default()
        };
        degradations.validate()?;
        Ok(World {
            renderer,
            camera: sim.camera,
            degradations,
            photometric: Photometric::default(),
            exposure_s: sim.exposure_s,
            t_world_marker,
            last: None,
            reuse: true,
            binnings: vec![1],
            samples: sim.antialias_samples,
        })
    }

    /// Solves the rays of the whole image binned `b×b` once (≈0.2/b² s), so that binned
    /// renders ([`Self::render_binned`]) skip the solve; a clone shares them. Done on
    /// demand otherwise.
    pub fn prepare_binning(&mut self, b: usize) {
        // Binning 1 is the full camera's grid; 0 is no binning at all.
        if b > 1 && !self.binnings.contains(&b) {
            let grid = RayGrid::new(&binned_camera(&self.camera, b));
            self.renderer.add_ray_grid(std::sync::Arc::new(grid));
            self.binnings.push(b);
        }
    }

    /// Whether a render from the last window's pose reuses its reflectance (default true;
    /// a benchmark of rendering turns it off). Same images either way.
    pub fn set_reuse(&mut self, reuse: bool) {
        self.reuse = reuse;
        self.last = None;
    }

    /// Renders window `roi` of the image seen from `t_world_camera` while the robot turns at
    /// `w` rad/s and drives at `v` m/s (motion blur over the exposure); `seed` draws the
    /// noise.
    pub fn render(
        &mut self,
        t_world_camera: &Pose,
        roi: Roi,
        v: f64,
        w: f64,
        seed: u64,
    ) -> Result<GrayImage, DockError> {
        self.render_binned(t_world_camera, roi, 1, v, w, seed)
    }

    /// [`Self::render`], binned `b×b` (`roi.width / b` by `roi.height / b` pixels): each
    /// pixel is rendered over the area of the `b×b` pixels it bins, its edges located as
    /// finely, and the degradations are those of their mean
    /// ([`Degradations::apply_binned`]): about what binning a full render gives, for a
    /// quarter of the work at `b = 2` (a test compares them).
    pub fn render_binned(
        &mut self,
        t_world_camera: &Pose,
        roi: Roi,
        b: usize,
        v: f64,
        w: f64,
        seed: u64,
    ) -> Result<GrayImage, DockError> {
        if b == 0 || roi.width < b || roi.height < b {
            return Err(DockError::invalid(
                "binning",
                format!("in 1..={}", roi.width.min(roi.height)),
                b,
            ));
        }
        let mut signal = match &self.last {
            Some((pose, r, lb, img)) if pose == t_world_camera && *r == roi && *lb == b => {
                img.clone()
            }
            _ => {
                if b > 1 && roi == Roi::full(&self.camera) {
                    self.prepare_binning(b);
                }
                self.renderer
                    .set_camera(binned_camera(&roi.camera(&self.camera), b))?;
                self.renderer.set_antialias(Antialias {
                    samples: binned_samples(self.samples, b),
                    adaptive: true,
                })?;
                self.renderer.set_camera_pose(*t_world_camera)?;
                let (img, _) = self.renderer.render_reflectance();
                if self.reuse {
                    self.last = Some((*t_world_camera, roi, b, img.clone()));
                }
                img
            }
        };
        self.photometric.apply(&mut signal, false);
        // Turning smears horizontally by f·ω·exposure; driving adds a smaller radial smear,
        // approximated along the same line at the marker's typical range (0.5 m).
        let streak = self.camera.fx * (w.abs() + v.abs() / 0.5 * 0.3) * self.exposure_s;
        let mut d = self.degradations;
        if streak > 0.05 {
            d.motion_length = streak.min(50.0);
            d.motion_angle = 0.0;
        }
        let fidelity = self.renderer.fidelity();
        // Blur and streak are in full-image pixels, binned with them.
        Ok(d.apply_binned(signal, b, Rng::new(seed).next_u64(), false, fidelity)?)
    }
}

/// `camera`'s image binned `b×b`: `width / b` by `height / b` pixels, pixel `i` centred on
/// the binned ones' centre `b·i + (b − 1)/2` (`CameraModel::scaled`'s convention).
pub fn binned_camera(camera: &CameraModel, b: usize) -> CameraModel {
    if b <= 1 {
        return *camera;
    }
    CameraModel {
        width: camera.width / b as u32,
        height: camera.height / b as u32,
        ..camera.scaled(1.0 / b as f64)
    }
}

/// Samples per axis for a pixel binning `b×b` pixels sampled `n×n` each: the n-rooks
/// pattern locates an axis-aligned edge to `1/(2N²)` of a pixel, so the binned pixel's `N`
/// is the smallest with `N² ≥ b·n²`: edges are located at least as finely, in full-image
/// pixels, as in the full image (3 for 2×2 binning of 2×2 samples: 1/9 px against 1/8).
fn binned_samples(n: usize, b: usize) -> usize {
    let want = b * n * n;
    (n..=16).find(|m| m * m >= want).unwrap_or(16)
}

#[cfg(test)]
mod tests {
    use super::binned_samples;

    #[test]
    fn binned_pixels_locate_edges_at_least_as_finely() {
        // (samples, binning) → N with N² ≥ b·n².
        for (n, b, want) in [
            (2, 1, 2),
            (2, 2, 3),
            (2, 4, 4),
            (3, 2, 5),
            (6, 3, 11),
            (8, 4, 16),
        ] {
            assert_eq!(binned_samples(n, b), want, "{n} samples, binned {b}");
        }
    }
}
