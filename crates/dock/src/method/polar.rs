//! The polar-coordinates steering law (Astolfi 1999; Siegwart & Nourbakhsh, ch. 3.6): with
//! the goal at distance ρ, bearing α from the heading, and β the goal heading seen from the
//! line of sight, `v = k_ρ ρ`, `ω = k_α α + k_β β` brings a unicycle to the goal pose along a
//! smooth curve. Behind the robot, the same law drives backwards.

use std::f64::consts::{FRAC_PI_2, PI};

use crate::command::Command;
use crate::config::DockConfig;
use crate::frames::{Se2, wrap};

/// The command steering towards `T_robot_goal`.
pub fn polar(cfg: &DockConfig, goal: &Se2) -> Command {
    let rho = goal.distance();
    let mut alpha = goal.y.atan2(goal.x);
    let mut sign = 1.0;
    if alpha.abs() > FRAC_PI_2 {
        // The goal is behind: steer the robot turned by π, whose goal is turned by π too.
        sign = -1.0;
        alpha = wrap(alpha + PI);
    }
    let beta = wrap(goal.theta - alpha);
    // Slow down while the goal is off to the side, so the turn happens first.
    let v = (cfg.k_rho * rho).min(cfg.v_max) * alpha.cos().max(0.0);
    let w = (cfg.k_alpha * alpha + cfg.k_beta * beta).clamp(-cfg.w_max, cfg.w_max);
    Command { v: sign * v, w }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::common::integrate;

    /// Runs the law on a perfect unicycle from `start` (goal at the origin, heading 0).
    fn drive(start: Se2) -> Se2 {
        let cfg = DockConfig::default();
        let mut robot = start;
        for _ in 0..3000 {
            let goal = robot.inverse();
            if goal.distance() < 1e-3 {
                break;
            }
            robot = integrate(&robot, &polar(&cfg, &goal), 0.01);
        }
        robot
    }

    #[test]
    fn converges_from_in_front_and_from_behind() {
        for start in [
            Se2::new(-0.6, 0.2, 0.3),
            Se2::new(-0.5, -0.3, -0.4),
            Se2::new(0.4, 0.1, 0.0),
        ] {
            let end = drive(start);
            assert!(end.distance() < 2e-3, "{start:?} -> {end:?}");
            assert!(end.theta.abs() < 0.1, "{start:?} -> {end:?}");
        }
    }
}
