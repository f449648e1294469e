//! Sequences: a scene whose poses change with time, rendered frame by frame as an iterator so
//! that memory does not grow with the length. Two motions:
//! - `sweep`: a hand-held camera sweeping over the scene ([`SweepSpec`]);
//! - `tripod`: the scene's camera stays put while a robot carrying a marker drives a route
//!   along a layout's track at constant speed, its marker at the robot's height, heading
//!   along the route.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tagtrail_geometry::Pose;
use tagtrail_image::GrayImage;
use tagtrail_markers::layout::{Forward, RobotMarker};

use crate::error::{RenderError, non_negative, positive};
use crate::raster::RasterStats;
use crate::renderer::Renderer;
use crate::route::Route;
use crate::scene::{MarkerTexture, Plane, Scene, Texture};
use crate::sweep::{Sweep, SweepSpec};
use crate::texture::Assets;
use crate::truth::{RobotTruth, Truth};

/// A sequence file: a base scene, a frame rate and a motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SequenceSpec {
    /// The scene at time 0 (for `tripod`, its camera is the tripod).
    pub scene: Scene,
    /// Frames per second (default 30).
    #[serde(default = "default_fps")]
    pub fps: f64,
    /// Number of frames; a tripod sequence defaults to the end of its route.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<usize>,
    /// How things move.
    pub motion: Motion,
}

fn default_fps() -> f64 {
    30.0
}

/// What moves during a sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Motion {
    /// A hand-held camera sweep.
    Sweep(SweepSpec),
    /// A fixed camera and a robot marker driving a track.
    Tripod(TripodSpec),
}

/// A robot driving a route while the camera stays fixed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TripodSpec {
    /// Plane whose layout holds the track (default: the first layout plane).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout_plane: Option<usize>,
    /// Branches of the track, by index in the layout's `path` list, driven in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub branches: Vec<usize>,
    /// Or an explicit route: a polyline in the layout plane's frame, metres (for runs that
    /// leave the line: a wobble, a shortcut, a stop). Exactly one of the two is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<Vec<[f64; 2]>>,
    /// Speed along the route, m/s (default 0.1).
    #[serde(default = "default_speed")]
    pub speed: f64,
    /// Distance along the route at time 0, metres.
    #[serde(default)]
    pub start: f64,
    /// The robot's marker (default: the layout's `robot`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotMarker>,
    /// White margin around the robot marker, metres (default 0.01).
    #[serde(default = "default_margin")]
    pub margin: f64,
}

fn default_speed() -> f64 {
    0.1
}
fn default_margin() -> f64 {
    0.01
}

/// Longest sequence accepted, frames (a day at 60 fps).
const MAX_FRAMES: usize = 5_184_000;

/// One rendered frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Frame index from 0.
    pub index: u64,
    /// Time, seconds (`index / fps`).
    pub timestamp: f64,
    /// The image.
    pub image: GrayImage,
    /// Its truth.
    pub truth: Truth,
    /// Rasteriser work counts.
    pub stats: RasterStats,
}

#[derive(Debug, Clone)]
enum State {
    Sweep(Box<Sweep>),
    Tripod {
        route: Route,
        layout_plane: usize,
        robot_plane: usize,
        t_robot_marker: Pose,
        speed: f64,
        start: f64,
    },
}

/// An iterator of rendered frames.
#[derive(Debug, Clone)]
pub struct Sequence {
    renderer: Renderer,
    state: State,
    fps: f64,
    frames: usize,
    next: usize,
}

impl SequenceSpec {
    /// Parses a sequence from TOML text (see `docs/render.md`).
    pub fn from_toml_str(text: &str) -> Result<Self, RenderError> {
        toml::from_str(text).map_err(|e| RenderError::Parse {
            format: "TOML",
            message: e.to_string(),
        })
    }

    /// Parses a sequence from JSON text.
    pub fn from_json_str(text: &str) -> Result<Self, RenderError> {
        serde_json::from_str(text).map_err(|e| RenderError::Parse {
            format: "JSON",
            message: e.to_string(),
        })
    }
}

impl Sequence {
    /// Prepares the scene (once) and the motion.
    pub fn new(spec: SequenceSpec, assets: &Assets) -> Result<Self, RenderError> {
        positive("fps", spec.fps)?;
        let mut scene = spec.scene;
        scene.validate()?;
        let (state, default_frames) = match spec.motion {
            Motion::Sweep(s) => {
                s.validate()?;
                (State::Sweep(Box::new(Sweep::new(s))), None)
            }
            Motion::Tripod(t) => {
                let (state, frames) = tripod(&mut scene, t, spec.fps)?;
                (state, Some(frames))
            }
        };
        let frames = spec
            .frames
            .or(default_frames)
            .ok_or_else(|| RenderError::Sequence("a sweep needs `frames`".into()))?;
        if frames == 0 || frames > MAX_FRAMES {
            return Err(RenderError::invalid(
                "frames",
                format!("in 1..={MAX_FRAMES}"),
                frames,
            ));
        }
        Ok(Sequence {
            renderer: Renderer::new(scene, assets)?,
            state,
            fps: spec.fps,
            frames,
            next: 0,
        })
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Renders rows on the rayon pool (the frames are the same).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.renderer.set_parallel(parallel);
    }

    /// Solves the camera's pixel rays once for all frames ([`crate::RayGrid`]: 64 bytes per
    /// pixel) instead of in every frame; the frames are the same to 1e-6 of reflectance.
    pub fn use_ray_grid(&mut self) {
        let camera = self.renderer.scene().camera;
        self.renderer
            .set_ray_grid(Some(std::sync::Arc::new(crate::RayGrid::new(&camera))));
    }

    /// The renderer with the poses of the last frame.
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// Sets the poses of frame `index` and returns the robot's truth, if any.
    fn pose_frame(&mut self, index: usize) -> Result<Option<RobotTruth>, RenderError> {
        let t = index as f64 / self.fps;
        match &self.state {
            State::Sweep(s) => {
                let u = if self.frames > 1 {
                    index as f64 / (self.frames - 1) as f64
                } else {
                    0.0
                };
                self.renderer.set_camera_pose(s.pose_at(u))?;
                Ok(None)
            }
            State::Tripod {
                route,
                layout_plane,
                robot_plane,
                t_robot_marker,
                speed,
                start,
            } => {
                let distance = (start + speed * t).min(route.length());
                let (p, heading) = route.pose_at(distance);
                let t_plane_robot = Pose::from_parts(
                    Translation3::new(p.x, p.y, 0.0),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading),
                );
                let t_world_plane = self.renderer.scene().planes[*layout_plane].t_world_plane;
                let t_world_robot = t_world_plane * t_plane_robot;
                let robot = RobotTruth {
                    plane: *robot_plane,
                    t_world_robot,
                    distance,
                };
                let (robot_plane, t_world_marker) = (*robot_plane, t_world_robot * t_robot_marker);
                self.renderer.set_plane_pose(robot_plane, t_world_marker)?;
                Ok(Some(robot))
            }
        }
    }
}

impl Iterator for Sequence {
    type Item = Result<Frame, RenderError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.frames {
            return None;
        }
        let index = self.next;
        self.next += 1;
        let timestamp = index as f64 / self.fps;
        Some(self.pose_frame(index).and_then(|robot| {
            let mut r = self.renderer.render_frame(index as u64, timestamp)?;
            r.truth.robot = robot;
            Ok(Frame {
                index: index as u64,
                timestamp,
                image: r.image,
                truth: r.truth,
                stats: r.stats,
            })
        }))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.frames - self.next;
        (left, Some(left))
    }
}

/// Adds the robot plane to the scene and prepares the route; returns the frames to the end.
fn tripod(scene: &mut Scene, t: TripodSpec, fps: f64) -> Result<(State, usize), RenderError> {
    positive("motion.speed", t.speed)?;
    non_negative("motion.start", t.start)?;
    non_negative("motion.margin", t.margin)?;
    let layout_plane = match t.layout_plane {
        Some(i) => i,
        None => scene
            .planes
            .iter()
            .position(|p| matches!(p.texture, Texture::Layout { .. }))
            .ok_or_else(|| {
                RenderError::Sequence("a tripod sequence needs a layout plane".into())
            })?,
    };
    let layout = match scene.planes.get(layout_plane).map(|p| &p.texture) {
        Some(Texture::Layout { layout }) => layout.resolve()?,
        _ => {
            return Err(RenderError::Sequence(format!(
                "motion.layout_plane {layout_plane} is not a layout plane"
            )));
        }
    };
    let route = match (&t.path, t.branches.is_empty()) {
        (Some(points), true) => Route::from_points(points)?,
        (None, _) => {
            let track = layout.track.as_ref().ok_or_else(|| {
                RenderError::Sequence(format!("layout `{}` has no track", layout.name))
            })?;
            Route::from_track(track, &t.branches)?
        }
        (Some(_), false) => {
            return Err(RenderError::Sequence(
                "give motion.branches or motion.path, not both".into(),
            ));
        }
    };
    let robot = t
        .robot
        .or(layout.robot.clone())
        .ok_or_else(|| RenderError::Sequence("no robot marker: give motion.robot".into()))?;
    positive("motion.robot.side", robot.side)?;
    non_negative("motion.robot.height", robot.height)?;
    // The marker axis that points forward, turned onto the robot's +x.
    let turn = match robot.forward {
        Forward::Up => -std::f64::consts::FRAC_PI_2,
        Forward::Right => 0.0,
        Forward::Down => std::f64::consts::FRAC_PI_2,
        Forward::Left => std::f64::consts::PI,
    };
    // `offset` is the robot's reference point seen from the marker centre.
    let t_robot_marker = Pose::from_parts(
        Translation3::new(-robot.offset[0], -robot.offset[1], robot.height),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn),
    );
    let robot_plane = scene.planes.len();
    scene.planes.push(Plane {
        name: "robot".into(),
        t_world_plane: scene.planes[layout_plane].t_world_plane,
        texture: Texture::Marker(MarkerTexture {
            dictionary: robot.dictionary.clone(),
            id: robot.id,
            side: robot.side,
            border_bits: 1,
            margin: t.margin,
        }),
    });
    let remaining = (route.length() - t.start).max(0.0);
    let frames = (remaining / t.speed * fps).floor() as usize + 1;
    Ok((
        State::Tripod {
            route,
            layout_plane,
            robot_plane,
            t_robot_marker,
            speed: t.speed,
            start: t.start,
        },
        frames,
    ))
}
