//! The scene: plain data a renderer is built from. The file schema is in `docs/render.md`.
//!
//! Plane frames: every plane has `T_world_plane`, with x right, y up and z out of the printed
//! face. Where the content sits in that frame is the content's own frame of
//! `docs/conventions.md`:
//! - a single marker is centred (the plane frame *is* the marker frame): the marker spans
//!   `[-side/2, side/2]²` and its white margin extends that square by `margin` on each side;
//! - a sheet (layout, image, solid, clutter) has its origin at its bottom-left corner and spans
//!   `[0, w] × [0, h]`, so a layout with `T_world_plane = identity` lies on the floor exactly
//!   as the world frame of that layout.

use serde::{Deserialize, Serialize};
use tagtrail_geometry::{CameraModel, Pose};
use tagtrail_markers::Layout;

use crate::clutter::ClutterSpec;
use crate::degrade::Degradations;
use crate::error::{RenderError, non_negative, positive, within};
use crate::photometric::Photometric;
use crate::pose_format::{self, is_finite};
use crate::raster::Antialias;

/// Everything needed to render one image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The camera: image size, intrinsics and lens distortion.
    pub camera: CameraModel,
    /// Camera pose in the world (`p_world = T_world_camera · p_camera`).
    #[serde(with = "pose_format")]
    pub t_world_camera: Pose,
    /// Reflectance seen where a ray hits no plane, 0..1 (default 0.5, a mid-gray room).
    #[serde(default = "default_background")]
    pub background: f64,
    /// Textured planes; where two overlap at the same depth the later one wins (a decal).
    #[serde(default, rename = "plane", alias = "planes")]
    pub planes: Vec<Plane>,
    /// Anti-aliasing.
    #[serde(default)]
    pub antialias: Antialias,
    /// Reflectances, exposure and lighting.
    #[serde(default)]
    pub photometric: Photometric,
    /// Blur, noise and compression applied after lighting.
    #[serde(default)]
    pub degradations: Degradations,
    /// Seed of every random choice of the render (noise); frame `k` of a sequence uses the
    /// stream `Rng::fork(seed, k)`.
    #[serde(default)]
    pub seed: u64,
}

/// Largest image rendered, pixels (16384²): the working buffers take 40 bytes a pixel.
const MAX_PIXELS: u64 = 1 << 28;

fn default_background() -> f64 {
    0.5
}

/// A textured rectangle in 3D.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plane {
    /// Free name, copied into the truth (e.g. `robot`).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// Plane pose in the world (x right, y up, z out of the printed face).
    #[serde(with = "pose_format")]
    pub t_world_plane: Pose,
    /// What is printed on it.
    pub texture: Texture,
}

/// What is printed on a plane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Texture {
    /// One marker, centred on the plane frame, with an optional white quiet zone.
    Marker(MarkerTexture),
    /// A whole layout (markers, ChArUco board, track) as printed, origin bottom-left.
    Layout {
        /// A built-in layout name or an inline layout.
        layout: LayoutSource,
    },
    /// A caller-provided gray image stretched over `[0, w] × [0, h]`; texel 0 is ink and 255
    /// paper (reflectances of [`Photometric`]), its top row at `y = h`.
    Image {
        /// Key of the image in the renderer's [`Assets`](crate::Assets) (the CLI: a path
        /// relative to the scene file).
        source: String,
        /// Physical size `[w, h]`, metres.
        size: [f64; 2],
        /// Markers printed in the image, as a layout in the same frame, so that the truth can
        /// list them (the pixels still come from the image).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        markers: Option<LayoutSource>,
    },
    /// A uniform gray rectangle `[0, w] × [0, h]`.
    Solid {
        /// Size `[w, h]`, metres.
        size: [f64; 2],
        /// Reflectance 0..1.
        level: f64,
    },
    /// Random black shapes that are not markers, on paper.
    Clutter(ClutterSpec),
}

/// A single marker texture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerTexture {
    /// OpenCV dictionary name (`DICT_5X5_250`).
    pub dictionary: String,
    /// Marker id.
    pub id: usize,
    /// Side including the black border, metres.
    pub side: f64,
    /// Black border width, in cells (OpenCV's `borderBits`, default 1).
    #[serde(default = "one")]
    pub border_bits: usize,
    /// White quiet zone around the marker, metres (default 0: the plane ends at the border).
    #[serde(default)]
    pub margin: f64,
}

fn one() -> usize {
    1
}

/// A layout by built-in name (`"builtin"`, `"eyantra2012"`) or written inline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LayoutSource {
    /// A name of `tagtrail_markers::builtin::NAMES`.
    Builtin(String),
    /// A whole layout.
    Inline(Box<Layout>),
}

impl LayoutSource {
    /// The layout, validated.
    pub fn resolve(&self) -> Result<Layout, RenderError> {
        let layout =
            match self {
                LayoutSource::Builtin(name) => tagtrail_markers::builtin::by_name(name)
                    .ok_or_else(|| RenderError::UnknownLayout {
                        name: name.clone(),
                        known: tagtrail_markers::builtin::NAMES.join(", "),
                    })?,
                LayoutSource::Inline(l) => (**l).clone(),
            };
        layout.validate()?;
        Ok(layout)
    }
}

impl Scene {
    /// Parses a scene from TOML text (see `docs/render.md`) and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self, RenderError> {
        let scene: Scene = toml::from_str(text).map_err(|e| RenderError::Parse {
            format: "TOML",
            message: e.to_string(),
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Parses a scene from JSON text and validates it.
    pub fn from_json_str(text: &str) -> Result<Self, RenderError> {
        let scene: Scene = serde_json::from_str(text).map_err(|e| RenderError::Parse {
            format: "JSON",
            message: e.to_string(),
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Checks every number that does not need the textures prepared: camera, poses, sizes,
    /// reflectances, degradations. Texture contents (dictionary names, ids, images) are
    /// checked when the [`Renderer`](crate::Renderer) is built.
    pub fn validate(&self) -> Result<(), RenderError> {
        self.camera.validate()?;
        let pixels = self.camera.width as u64 * self.camera.height as u64;
        if pixels > MAX_PIXELS {
            return Err(RenderError::invalid(
                "camera.width × camera.height",
                format!("at most {MAX_PIXELS} pixels"),
                pixels,
            ));
        }
        check_pose("t_world_camera", &self.t_world_camera)?;
        within("background", self.background, 0.0, 1.0)?;
        for (i, p) in self.planes.iter().enumerate() {
            p.validate(&format!("planes[{i}]"))?;
        }
        self.antialias.validate()?;
        self.photometric.validate()?;
        self.degradations.validate()?;
        Ok(())
    }
}

impl Plane {
    /// Checks the pose and the texture's sizes; `at` names the plane in messages.
    pub fn validate(&self, at: &str) -> Result<(), RenderError> {
        check_pose(format!("{at}.t_world_plane"), &self.t_world_plane)?;
        let size = |name: &str, s: [f64; 2]| {
            positive(format!("{at}.texture.{name}[0]"), s[0])?;
            positive(format!("{at}.texture.{name}[1]"), s[1])
        };
        match &self.texture {
            Texture::Marker(m) => {
                positive(format!("{at}.texture.side"), m.side)?;
                non_negative(format!("{at}.texture.margin"), m.margin)?;
                if m.border_bits == 0 {
                    return Err(RenderError::invalid(
                        format!("{at}.texture.border_bits"),
                        "at least 1",
                        0,
                    ));
                }
            }
            Texture::Layout { .. } => {}
            Texture::Image { size: s, .. } => size("size", *s)?,
            Texture::Solid { size: s, level } => {
                size("size", *s)?;
                within(format!("{at}.texture.level"), *level, 0.0, 1.0)?;
            }
            Texture::Clutter(c) => c.validate(&format!("{at}.texture"))?,
        }
        Ok(())
    }
}

pub(crate) fn check_pose(name: impl Into<String>, pose: &Pose) -> Result<(), RenderError> {
    if is_finite(pose) {
        Ok(())
    } else {
        Err(RenderError::invalid(
            name,
            "a pose of finite numbers",
            format!("{pose:?}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
        t_world_camera = { eye = [0, 0, 1], target = [0, 0, 0], up = [0, 1, 0] }
        [camera]
        width = 64
        height = 48
        fx = 50.0
        fy = 50.0
        cx = 31.5
        cy = 23.5
        [[plane]]
        t_world_plane = { rvec = [0, 0, 0], tvec = [0, 0, 0] }
        texture = { kind = "marker", dictionary = "DICT_4X4_50", id = 3, side = 0.2 }
    "#;

    #[test]
    fn toml_and_json_describe_the_same_scene() {
        let s = Scene::from_toml_str(MINIMAL).unwrap();
        assert_eq!(s.background, 0.5);
        assert!(matches!(&s.planes[0].texture, Texture::Marker(m) if m.border_bits == 1));
        let json = serde_json::to_string(&s).unwrap();
        let back = Scene::from_json_str(&json).unwrap();
        assert_eq!(back.planes, s.planes);
        assert_eq!(back.camera, s.camera);
    }

    #[test]
    fn bad_values_name_their_field() {
        let e = Scene::from_toml_str(&MINIMAL.replace("side = 0.2", "side = 0.0")).unwrap_err();
        assert!(e.to_string().contains("planes[0].texture.side"), "{e}");
        let e =
            Scene::from_toml_str(&MINIMAL.replace("tvec = [0, 0, 0] }", "tvec = [nan, 0, 0] }"))
                .unwrap_err();
        assert!(e.to_string().contains("planes[0].t_world_plane"), "{e}");
        let e =
            Scene::from_toml_str(&MINIMAL.replace("id = 3,", "id = 3, colour = 1,")).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let e = Scene::from_toml_str(&MINIMAL.replace("fx = 50.0", "fx = -50.0")).unwrap_err();
        assert!(e.to_string().contains("fx"), "{e}");
        let huge = MINIMAL.replace("width = 64", "width = 4000000000");
        let e = Scene::from_toml_str(&huge).unwrap_err();
        assert!(e.to_string().contains("at most"), "{e}");
    }

    #[test]
    fn layouts_resolve_by_name_or_inline() {
        assert!(LayoutSource::Builtin("builtin".into()).resolve().is_ok());
        let e = LayoutSource::Builtin("nope".into()).resolve().unwrap_err();
        assert!(e.to_string().contains("eyantra2012"), "{e}");
    }
}
