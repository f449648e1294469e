//! A differential-drive base as the simulator moves it: motors that track their set speeds
//! with noise and an acceleration limit, wheels that are not quite the nominal size and slip
//! on the floor, and encoders that count what the wheels turned (not what the robot moved).

use serde::{Deserialize, Serialize};
use tagtrail_geometry::Rng;

use crate::command::Command;
use crate::error::DockError;
use crate::frames::Se2;

/// The base's parameters and imperfections.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaseModel {
    /// Distance between the wheels, metres (default 0.16).
    pub wheel_base: f64,
    /// Relative noise of each wheel's speed per physics step, σ (default 0.03).
    pub wheel_noise: f64,
    /// σ of each wheel's relative radius error, drawn once per run (default 0.005).
    pub radius_error: f64,
    /// σ of the relative error of the effective wheel base, once per run (default 0.01).
    pub base_error: f64,
    /// Mean relative slip of each wheel on the floor (default 0.01): the ground moves less
    /// than the wheel turned; drawn per physics step, exponentially distributed.
    pub slip: f64,
    /// Extra slip per m/s² of wheel acceleration (default 0.02 s²/m).
    pub slip_per_accel: f64,
    /// Largest wheel acceleration, m/s² (default 0.8).
    pub max_accel: f64,
}

impl Default for BaseModel {
    fn default() -> Self {
        BaseModel {
            wheel_base: 0.16,
            wheel_noise: 0.03,
            radius_error: 0.005,
            base_error: 0.01,
            slip: 0.01,
            slip_per_accel: 0.02,
            max_accel: 0.8,
        }
    }
}

impl BaseModel {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), DockError> {
        for (name, v) in [
            ("base.wheel_base", self.wheel_base),
            ("base.max_accel", self.max_accel),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DockError::invalid(name, "finite and > 0", v));
            }
        }
        for (name, v) in [
            ("base.wheel_noise", self.wheel_noise),
            ("base.radius_error", self.radius_error),
            ("base.base_error", self.base_error),
            ("base.slip", self.slip),
            ("base.slip_per_accel", self.slip_per_accel),
        ] {
            if !(v.is_finite() && (0.0..0.5).contains(&v)) {
                return Err(DockError::invalid(name, "in [0, 0.5)", v));
            }
        }
        Ok(())
    }
}

/// One run's base: true pose, odometry, wheel speeds.
#[derive(Debug, Clone)]
pub struct Base {
    model: BaseModel,
    /// True `T_world_robot`.
    pub truth: Se2,
    /// `T_odom_robot` from the encoders (odom = world at the start).
    pub odometry: Se2,
    wheel: [f64; 2],
    radius_scale: [f64; 2],
    base_scale: f64,
    rng: Rng,
}

impl Base {
    /// A base at `start` with its per-run imperfections drawn from `rng`.
    pub fn new(model: BaseModel, start: Se2, mut rng: Rng) -> Self {
        let radius_scale = [
            1.0 + model.radius_error * rng.normal(),
            1.0 + model.radius_error * rng.normal(),
        ];
        let base_scale = 1.0 + model.base_error * rng.normal();
        Base {
            model,
            truth: start,
            odometry: start,
            wheel: [0.0; 2],
            radius_scale,
            base_scale,
            rng,
        }
    }

    /// Wheel speeds (left, right) now, m/s of nominal rim.
    pub fn wheel_speeds(&self) -> [f64; 2] {
        self.wheel
    }

    /// Moves for `dt` seconds under `cmd`.
    pub fn advance(&mut self, cmd: &Command, dt: f64) {
        let m = self.model;
        let half = m.wheel_base / 2.0;
        let target = [cmd.v - cmd.w * half, cmd.v + cmd.w * half];
        let mut rim = [0.0; 2];
        let mut ground = [0.0; 2];
        for i in 0..2 {
            let dv = (target[i] - self.wheel[i]).clamp(-m.max_accel * dt, m.max_accel * dt);
            let accel = dv / dt;
            self.wheel[i] += dv;
            let turned = self.wheel[i] * (1.0 + m.wheel_noise * self.rng.normal()) * dt;
            rim[i] = turned;
            let slip_mean = m.slip + m.slip_per_accel * accel.abs();
            let slip = (-slip_mean * (1.0 - self.rng.uniform()).ln()).min(0.9);
            ground[i] = turned * self.radius_scale[i] * (1.0 - slip);
        }
        self.odometry = arc(&self.odometry, rim, m.wheel_base);
        self.truth = arc(&self.truth, ground, m.wheel_base * self.base_scale);
    }
}

/// Pose after the wheels move by `d = [left, right]` metres on a base of width `b`.
fn arc(p: &Se2, d: [f64; 2], b: f64) -> Se2 {
    let ds = (d[0] + d[1]) / 2.0;
    let dth = (d[1] - d[0]) / b;
    // Midpoint heading: second-order exact for constant curvature.
    let (s, c) = (p.theta + dth / 2.0).sin_cos();
    Se2::new(p.x + ds * c, p.y + ds * s, p.theta + dth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_base_follows_the_command_and_odometry_agrees() {
        let model = BaseModel {
            wheel_noise: 0.0,
            radius_error: 0.0,
            base_error: 0.0,
            slip: 0.0,
            slip_per_accel: 0.0,
            max_accel: 1e6,
            ..BaseModel::default()
        };
        let mut b = Base::new(model, Se2::identity(), Rng::new(1));
        for _ in 0..100 {
            b.advance(&Command { v: 0.1, w: 0.0 }, 0.01);
        }
        assert!((b.truth.x - 0.1).abs() < 1e-9 && b.truth.y.abs() < 1e-12);
        assert_eq!(b.truth, b.odometry);
    }

    #[test]
    fn slip_makes_the_robot_fall_short_of_its_odometry() {
        let mut b = Base::new(BaseModel::default(), Se2::identity(), Rng::new(2));
        for _ in 0..400 {
            b.advance(&Command { v: 0.1, w: 0.0 }, 0.01);
        }
        assert!(b.truth.x < b.odometry.x, "{:?} {:?}", b.truth, b.odometry);
        assert!((b.truth.x - b.odometry.x).abs() < 0.02);
    }
}
