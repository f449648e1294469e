//! What the demo films: one phone-like camera (about 65° across, real distortion, noise), a
//! hand-held sweep over the built-in arena to calibrate it, then a tripod and four robots
//! whose driving is designed so that the right ranking is known in advance.

use tagtrail_evaluate::synth::{Bump, SynthRun, synth_trace};
use tagtrail_evaluate::{EvaluateConfig, Evaluator, GraphOptions, TrackGraph};
use tagtrail_geometry::{CameraModel, Distortion};
use tagtrail_markers::Layout;
use tagtrail_markers::builtin::builtin_arena;
use tagtrail_render::SequenceSpec;

use crate::DemoError;

/// The four designed runs, in the order a judge must rank them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunKind {
    /// Follows the line closely (sub-centimetre sway) to the finish.
    Good,
    /// Finishes, but swings 2.5 cm to either side of the line again and again.
    Wobbling,
    /// Finishes, but leaves the line and cuts straight across the loop.
    Shortcut,
    /// Follows the line well and stops at 60 % of the route.
    Stops,
}

impl RunKind {
    /// All four, in the designed ranking order.
    pub const ALL: [RunKind; 4] = [
        RunKind::Good,
        RunKind::Wobbling,
        RunKind::Shortcut,
        RunKind::Stops,
    ];

    /// Short name, used in file names.
    pub fn name(self) -> &'static str {
        match self {
            RunKind::Good => "good",
            RunKind::Wobbling => "wobbling",
            RunKind::Shortcut => "shortcut",
            RunKind::Stops => "stops",
        }
    }

    /// What the robot does.
    pub fn describe(self) -> &'static str {
        match self {
            RunKind::Good => "follows the line to the finish",
            RunKind::Wobbling => "wobbles 2.5 cm either side of the line, finishes",
            RunKind::Shortcut => "cuts across the loop, finishes",
            RunKind::Stops => "stops at 60 % of the route",
        }
    }
}

/// The camera, the frame rates and the speed of one demo.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The phone's true camera (what calibration must find).
    pub camera: CameraModel,
    /// Frame rate of the run videos.
    pub fps: f64,
    /// Robot speed along its path, m/s.
    pub speed: f64,
    /// Frames of the calibration sweep.
    pub sweep_frames: usize,
    /// Frames the stopped robot stays filmed after it stops, seconds.
    pub linger_s: f64,
    /// Seed of everything random (noise, sweep shake).
    pub seed: u64,
}

impl Scenario {
    /// The quick demo (960x540, 4 fps, a fast robot: 0.45 m/s) or the full one (1280x720, 10 fps).
    pub fn new(quick: bool) -> Self {
        let (w, h) = if quick { (960, 540) } else { (1280, 720) };
        // 65° across: fx = (w/2) / tan(32.5°).
        let fx = w as f64 / 2.0 / 32.5f64.to_radians().tan();
        // A phone lens: a little barrel distortion, principal point a few pixels off centre.
        let camera = CameraModel {
            width: w,
            height: h,
            fx,
            fy: fx * 1.002,
            cx: w as f64 / 2.0 - 0.5 + 3.2,
            cy: h as f64 / 2.0 - 0.5 - 2.1,
            distortion: Distortion::brown_conrady(0.09, -0.22, 0.0004, -0.0003, 0.09),
        };
        Scenario {
            camera,
            fps: if quick { 4.0 } else { 10.0 },
            speed: if quick { 0.45 } else { 0.25 },
            sweep_frames: if quick { 40 } else { 60 },
            linger_s: 2.0,
            seed: 2026,
        }
    }

    /// The arena: the built-in one.
    pub fn layout(&self) -> Layout {
        builtin_arena()
    }

    /// The judge's view of the arena's track (for designing the runs).
    pub fn evaluator(&self) -> Result<Evaluator, DemoError> {
        let design = |message: String| DemoError::Design {
            run: "all",
            message,
        };
        let track = self
            .layout()
            .track
            .ok_or_else(|| design("the built-in arena has no track".into()))?;
        let graph = TrackGraph::from_track(&track, None, GraphOptions::default())
            .map_err(|e| design(e.to_string()))?;
        Evaluator::new(graph, EvaluateConfig::default()).map_err(|e| design(e.to_string()))
    }

    fn camera_toml(&self) -> String {
        let c = &self.camera;
        // OpenCV order: k1, k2, p1, p2, k3 (the demo lens has no rational terms).
        let k = c.distortion.coefficients();
        let d = format!(
            "{{ model = \"brown_conrady\", k1 = {}, k2 = {}, p1 = {}, p2 = {}, k3 = {} }}",
            k[0], k[1], k[2], k[3], k[4]
        );
        format!(
            "[scene.camera]\nwidth = {}\nheight = {}\nfx = {}\nfy = {}\ncx = {}\ncy = {}\ndistortion = {d}\n",
            c.width, c.height, c.fx, c.fy, c.cx, c.cy
        )
    }

    /// The hand-held calibration sweep: the arena seen from all round, 1.6–2.6 m away.
    pub fn sweep_spec(&self) -> SequenceSpec {
        let text = format!(
            "fps = 10\nframes = {frames}\n[scene]\nseed = {seed}\nt_world_camera = {{ eye = [0.9, -1.0, 1.5], target = [0.9, 0.9, 0.0] }}\n{camera}[scene.degradations]\nnoise_sigma = 1.5\nblur_sigma = 0.4\n[[scene.plane]]\nname = \"floor\"\nt_world_plane = {{ rvec = [0, 0, 0], tvec = [0, 0, 0] }}\ntexture = {{ kind = \"layout\", layout = \"builtin\" }}\n[motion]\nkind = \"sweep\"\ntarget = [0.9144, 0.9144, 0.0]\ndistance = [1.6, 2.6]\nelevation = [0.7, 1.3]\nturns = 0.75\nseed = {sweep_seed}\n",
            frames = self.sweep_frames,
            seed = self.seed,
            camera = self.camera_toml(),
            sweep_seed = self.seed + 1,
        );
        SequenceSpec::from_toml_str(&text).expect("the demo's sweep is valid")
    }

    /// The tripod, 1.8 m up behind the arena's bottom edge, filming a robot that drives `path`
    /// (metres, arena frame) for `frames` frames.
    pub fn tripod_spec(&self, path: &[[f64; 2]], frames: usize, run: usize) -> SequenceSpec {
        let pts: Vec<String> = path
            .iter()
            .map(|p| format!("[{:.5}, {:.5}]", p[0], p[1]))
            .collect();
        let text = format!(
            "fps = {fps}\nframes = {frames}\n[scene]\nseed = {seed}\nt_world_camera = {{ eye = [0.92, -1.0, 1.8], target = [0.92, 0.85, 0.0] }}\n{camera}[scene.degradations]\nnoise_sigma = 1.5\nblur_sigma = 0.4\nmotion_length = 1.0\n[[scene.plane]]\nname = \"floor\"\nt_world_plane = {{ rvec = [0, 0, 0], tvec = [0, 0, 0] }}\ntexture = {{ kind = \"layout\", layout = \"builtin\" }}\n[motion]\nkind = \"tripod\"\nspeed = {speed}\npath = [{pts}]\n",
            fps = self.fps,
            seed = self.seed + 10 + run as u64,
            camera = self.camera_toml(),
            speed = self.speed,
            pts = pts.join(", "),
        );
        SequenceSpec::from_toml_str(&text).expect("the demo's tripod is valid")
    }

    /// The path `kind` drives (arena frame, metres, every 2 mm) and its number of frames.
    pub fn design(&self, kind: RunKind) -> Result<(Vec<[f64; 2]>, usize), DemoError> {
        let ev = self.evaluator()?;
        let route_len = ev.route().length();
        let err = |message: String| DemoError::Design {
            run: kind.name(),
            message,
        };
        let progress_of = |id: u32| -> Result<f64, DemoError> {
            let g = ev.graph();
            let n = g
                .node_index(id)
                .ok_or_else(|| err(format!("node {id} is not on the track")))?;
            Ok(route_len - g.node_distance(n, g.finish()))
        };
        let mut run = SynthRun {
            speed_m_s: self.speed,
            fps: self.speed / 0.002,
            seed: self.seed,
            ..SynthRun::default()
        };
        match kind {
            RunKind::Good => {
                // Sub-centimetre sway: a real robot is never exactly on the line.
                run.bumps = sway(route_len, 0.006, 0.9);
            }
            RunKind::Wobbling => run.bumps = sway(route_len, 0.025, 0.5),
            RunKind::Shortcut => {
                run.bumps = sway(route_len, 0.006, 0.9);
                // Straight across the loop, from its entry to its exit (nodes 3 and 4).
                run.shortcut = Some((progress_of(3)? - 0.05, progress_of(4)? + 0.05));
                run.bumps.retain(|b| {
                    b.start_m + b.length_m < progress_of(3).unwrap_or(0.0) - 0.1
                        || b.start_m > progress_of(4).unwrap_or(0.0) + 0.1
                });
            }
            RunKind::Stops => {
                run.bumps = sway(route_len, 0.006, 0.9);
                run.stop_at = 0.6;
            }
        }
        let trace = synth_trace(ev.graph(), ev.route(), &run).map_err(|e| err(e.to_string()))?;
        let path: Vec<[f64; 2]> = trace.samples().iter().map(|s| [s.p.x, s.p.y]).collect();
        let length: f64 = path
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        let linger = if kind == RunKind::Stops {
            self.linger_s
        } else {
            0.5
        };
        let frames = ((length / self.speed + linger) * self.fps).ceil() as usize + 1;
        Ok((path, frames))
    }
}

/// Bumps of `height` alternating left and right, each `length` long, along the whole route
/// but its first and last 30 cm (the start and finish zones stay clean).
fn sway(route_len: f64, height: f64, length: f64) -> Vec<Bump> {
    let mut out = vec![];
    let mut s = 0.3;
    let mut sign = 1.0;
    while s + length < route_len - 0.3 {
        out.push(Bump {
            start_m: s,
            length_m: length,
            height_m: sign * height,
        });
        sign = -sign;
        s += length;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_camera_sees_65_degrees_across() {
        for quick in [true, false] {
            let c = Scenario::new(quick).camera;
            let fov = 2.0 * (c.width as f64 / 2.0 / c.fx).atan();
            assert!((fov.to_degrees() - 65.0).abs() < 1e-9);
        }
    }

    #[test]
    fn designed_paths_have_the_designed_lengths() {
        let s = Scenario::new(true);
        let route = s.evaluator().unwrap().route().length();
        let len = |k| {
            let (p, _) = s.design(k).unwrap();
            p.windows(2)
                .map(|w: &[[f64; 2]]| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                .sum::<f64>()
        };
        // Sway lengthens the path a little; the stop ends it at 60 %.
        let good = len(RunKind::Good);
        assert!(good > route && good < route * 1.01, "{good} vs {route}");
        assert!((len(RunKind::Stops) / route - 0.6).abs() < 0.01);
        // The loop's half (π·0.15 m) is replaced by a chord of 0.3 m plus the 5 cm lead-ins.
        let cut = route - len(RunKind::Shortcut);
        assert!(cut > 0.1 && cut < 0.3, "{cut}");
        // Specs parse and name the right number of frames.
        let (p, frames) = s.design(RunKind::Good).unwrap();
        let spec = s.tripod_spec(&p, frames, 0);
        assert_eq!(spec.frames, Some(frames));
        assert_eq!(s.sweep_spec().frames, Some(s.sweep_frames));
    }
}
