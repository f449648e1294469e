//! Renders images with exact ground truth: markers, layouts, images and clutter on planes in
//! 3D, seen through a [`CameraModel`](tagtrail_geometry::CameraModel) with lens distortion,
//! anti-aliased, lit and degraded like a real camera. Every marker corner in the [`Truth`] is
//! projected exactly through the same model, so detectors, calibration and localisation can
//! be tested against it. No file I/O: images come in through [`Assets`], results go out as
//! values.
//!
//! Conventions as in `docs/conventions.md`; the scene schema is in `docs/render.md`.
//!
//! ```
//! use tagtrail_render::{Assets, Renderer, Scene};
//! let scene = Scene::from_toml_str(r#"
//!     t_world_camera = { eye = [0, 0, 0.5], target = [0, 0, 0], up = [0, 1, 0] }
//!     [camera]
//!     width = 80
//!     height = 60
//!     fx = 100.0
//!     fy = 100.0
//!     cx = 39.5
//!     cy = 29.5
//!     [[plane]]
//!     t_world_plane = { rvec = [0, 0, 0], tvec = [0, 0, 0] }
//!     texture = { kind = "marker", dictionary = "DICT_4X4_50", id = 7, side = 0.1, margin = 0.02 }
//! "#).unwrap();
//! let out = Renderer::new(scene, &Assets::new()).unwrap().render().unwrap();
//! assert_eq!(out.image.width(), 80);
//! assert!(out.truth.markers[0].visible);
//! ```
#![deny(missing_docs)]

/// The floating-point working image.
pub mod buffer;
/// Random non-marker shapes.
pub mod clutter;
/// Blur, noise, quantisation and JPEG.
pub mod degrade;
/// The crate's error type.
pub mod error;
/// Mip-map pyramids for area-filtered image textures.
pub mod mipmap;
/// Reflectances, exposure and lighting.
pub mod photometric;
/// How poses are written in files.
pub mod pose_format;
/// The adaptive supersampling rasteriser.
pub mod raster;
/// Rays against planes.
mod ray;
/// Renderer: prepared textures, per-frame poses, render.
pub mod renderer;
/// Routes along a layout's track.
pub mod route;
/// The nearest plane of each ray of a lattice row.
mod row_hits;
/// Scene description (plain data).
pub mod scene;
/// Camera and robot motion over time, rendered frame by frame.
pub mod sequence;
/// Hand-held calibration sweeps.
pub mod sweep;
/// Textures prepared for point queries, and the caller's images.
pub mod texture;
/// Ground truth.
pub mod truth;
/// Fast standard normal deviates.
pub mod ziggurat;

/// How a render trades exactness for speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Fidelity {
    /// The reference definitions (default): every supersample ray solved by Newton, motion
    /// blur sampled along the streak, Box–Muller noise.
    #[default]
    Reference,
    /// For simulators that render many frames: supersample rays interpolated bilinearly
    /// between the pixel's solved corner rays (well below 1e-3 px off for a lens's smooth
    /// distortion), motion blur as one precomputed kernel, Ziggurat noise. The same scene,
    /// optics and noise statistics; not the same bits.
    Fast,
}

pub use buffer::FloatImage;
pub use clutter::ClutterSpec;
pub use degrade::Degradations;
pub use error::RenderError;
pub use photometric::Photometric;
pub use raster::{Antialias, RasterStats, RayGrid};
pub use renderer::{Rendered, Renderer};
pub use scene::{LayoutSource, MarkerTexture, Plane, Scene, Texture};
pub use sequence::{Frame, Motion, Sequence, SequenceSpec};
pub use texture::Assets;
pub use truth::{CornerTruth, MarkerTruth, PlaneTruth, RobotTruth, Truth};
