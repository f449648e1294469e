//! A hand-held calibration sweep: the camera circles a target (an arena's or a board's
//! centre) at varying distance and elevation, looking at it with a wandering aim, a rolling
//! wrist and a little shake. Every wander is a sum of sinusoids with random frequencies and
//! phases fixed by the seed, so the path is smooth and the same for a seed.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tagtrail_geometry::pose::look_at;
use tagtrail_geometry::{Pose, Rng};

use crate::error::{RenderError, non_negative, positive, within};

/// Parameters of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Point the camera looks at, world metres.
    pub target: [f64; 3],
    /// Range of distances from the target `[min, max]`, metres (default `[0.8, 1.6]`).
    #[serde(default = "default_distance")]
    pub distance: [f64; 2],
    /// Range of elevations above the floor `[min, max]`, radians (default `[0.6, 1.35]`,
    /// 34°-77°: oblique views constrain calibration, overhead ones show the whole floor).
    #[serde(default = "default_elevation")]
    pub elevation: [f64; 2],
    /// Azimuth revolutions over the sequence (default 1).
    #[serde(default = "one")]
    pub turns: f64,
    /// Wander of the aim point around the target, metres (default 0.1).
    #[serde(default = "default_aim")]
    pub aim_jitter: f64,
    /// Wander of the roll about the optical axis, radians (default 0.2).
    #[serde(default = "default_roll")]
    pub roll_jitter: f64,
    /// Fast hand shake of the camera position, metres (default 0.002).
    #[serde(default = "default_shake")]
    pub shake: f64,
    /// Seed of the wanders.
    #[serde(default)]
    pub seed: u64,
}

fn default_distance() -> [f64; 2] {
    [0.8, 1.6]
}
fn default_elevation() -> [f64; 2] {
    [0.6, 1.35]
}
fn one() -> f64 {
    1.0
}
fn default_aim() -> f64 {
    0.1
}
fn default_roll() -> f64 {
    0.2
}
fn default_shake() -> f64 {
    0.002
}

/// Sinusoids per wander: enough to look irregular, few enough to stay smooth.
const COMPONENTS: usize = 3;

/// A smooth random function on `[0, 1]` with values in `[-1, 1]`.
#[derive(Debug, Clone)]
struct Wander {
    terms: [(f64, f64); COMPONENTS],
}

impl Wander {
    /// Frequencies in `[lo, hi)` cycles over the sequence.
    fn new(rng: &mut Rng, lo: f64, hi: f64) -> Self {
        let terms =
            std::array::from_fn(|_| (rng.range(lo, hi), rng.range(0.0, std::f64::consts::TAU)));
        Wander { terms }
    }

    fn at(&self, u: f64) -> f64 {
        let s: f64 = self
            .terms
            .iter()
            .map(|&(f, phase)| (std::f64::consts::TAU * f * u + phase).sin())
            .sum();
        s / COMPONENTS as f64
    }
}

/// A sweep prepared for evaluation.
#[derive(Debug, Clone)]
pub struct Sweep {
    spec: SweepSpec,
    distance: Wander,
    elevation: Wander,
    azimuth0: f64,
    aim: [Wander; 3],
    roll: Wander,
    shake: [Wander; 3],
}

impl SweepSpec {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), RenderError> {
        for (i, v) in self.target.iter().enumerate() {
            within(format!("motion.target[{i}]"), *v, -1e6, 1e6)?;
        }
        positive("motion.distance[0]", self.distance[0])?;
        if !(self.distance[1] >= self.distance[0] && self.distance[1].is_finite()) {
            return Err(RenderError::invalid(
                "motion.distance[1]",
                "finite and >= distance[0]",
                self.distance[1],
            ));
        }
        within("motion.elevation[0]", self.elevation[0], -1.5, 1.5)?;
        within(
            "motion.elevation[1]",
            self.elevation[1],
            self.elevation[0],
            1.5,
        )?;
        within("motion.turns", self.turns, -100.0, 100.0)?;
        non_negative("motion.aim_jitter", self.aim_jitter)?;
        non_negative("motion.roll_jitter", self.roll_jitter)?;
        non_negative("motion.shake", self.shake)?;
        Ok(())
    }
}

impl Sweep {
    /// Draws the wanders of `spec` (validated).
    pub fn new(spec: SweepSpec) -> Self {
        let mut rng = Rng::new(spec.seed);
        Sweep {
            distance: Wander::new(&mut rng, 0.5, 2.0),
            elevation: Wander::new(&mut rng, 0.7, 2.5),
            azimuth0: rng.range(0.0, std::f64::consts::TAU),
            aim: std::array::from_fn(|_| Wander::new(&mut rng, 1.0, 4.0)),
            roll: Wander::new(&mut rng, 0.5, 3.0),
            shake: std::array::from_fn(|_| Wander::new(&mut rng, 20.0, 40.0)),
            spec,
        }
    }

    /// `T_world_camera` at `u` ∈ [0, 1] along the sweep.
    pub fn pose_at(&self, u: f64) -> Pose {
        let s = &self.spec;
        let mid = |r: [f64; 2], w: &Wander| (r[0] + r[1]) / 2.0 + (r[1] - r[0]) / 2.0 * w.at(u);
        let d = mid(s.distance, &self.distance);
        let el = mid(s.elevation, &self.elevation);
        let az = self.azimuth0 + std::f64::consts::TAU * s.turns * u;
        let target = Vector3::from(s.target);
        let shake = Vector3::new(
            self.shake[0].at(u),
            self.shake[1].at(u),
            self.shake[2].at(u),
        ) * s.shake;
        let eye =
            target + d * Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()) + shake;
        let aim = target
            + Vector3::new(self.aim[0].at(u), self.aim[1].at(u), self.aim[2].at(u)) * s.aim_jitter;
        let roll =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.roll.at(u) * s.roll_jitter);
        look_at(&eye, &aim, &Vector3::z()) * Pose::from_parts(Translation3::identity(), roll)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> SweepSpec {
        toml::from_str("target = [0.9, 0.9, 0.0]\nseed = 4").unwrap()
    }

    #[test]
    fn sweep_is_smooth_varied_deterministic_and_looks_at_the_target() {
        let a = Sweep::new(spec());
        let b = Sweep::new(spec());
        let target = nalgebra::Point3::new(0.9, 0.9, 0.0);
        let mut prev: Option<Pose> = None;
        let mut heights = vec![];
        for k in 0..=200 {
            let u = k as f64 / 200.0;
            let p = a.pose_at(u);
            assert_eq!(p, b.pose_at(u));
            // The target stays near the optical axis: within the aim jitter's angle.
            let t = p.inverse() * target;
            assert!(t.z > 0.5 && (t.x.hypot(t.y) / t.z) < 0.2, "{t}");
            heights.push(p.translation.vector.z);
            if let Some(q) = prev {
                // Smooth: under 5 cm and 5° between consecutive poses of 200.
                assert!((p.translation.vector - q.translation.vector).norm() < 0.05);
                assert!(p.rotation.angle_to(&q.rotation) < 0.09);
            }
            prev = Some(p);
        }
        let (lo, hi) = heights
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
        assert!(hi - lo > 0.3, "varied heights {lo}..{hi}");
        let mut other = spec();
        other.seed = 5;
        assert_ne!(Sweep::new(other).pose_at(0.3), a.pose_at(0.3));
        let mut bad = spec();
        bad.distance = [1.0, 0.5];
        assert!(bad.validate().is_err());
    }
}
