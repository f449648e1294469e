//! The goal filter of `best`: each sighting gives the goal in the odometry frame
//! (`T_odom_goal = T_odom_robot(capture) · T_robot_goal`), which stays put while the robot
//! moves; a weighted mean over a short window smooths detection noise, near sightings weigh
//! more (pose error grows with the square of the range), and outliers (an IPPE flip) are
//! gated out unless they persist.

use std::collections::VecDeque;

use crate::frames::{Se2, wrap};

/// Sightings that disagree with the estimate in a row before the estimate is restarted.
const RESTART_AFTER: u32 = 3;

/// The filter's state.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GoalFilter {
    samples: VecDeque<(Se2, f64)>,
    rejected: u32,
}

impl GoalFilter {
    /// Adds `T_odom_goal` measured at camera range `range` with IPPE ambiguity `ambiguity`;
    /// returns whether it was accepted.
    pub fn add(&mut self, goal: Se2, range: f64, ambiguity: f64, window: usize) -> bool {
        let range = range.max(0.05);
        if let Some(est) = self.estimate() {
            let dpos = (goal.x - est.x).hypot(goal.y - est.y);
            let dtheta = wrap(goal.theta - est.theta).abs();
            if dpos > 0.02 + 0.05 * range || dtheta > 0.15 {
                self.rejected += 1;
                if self.rejected < RESTART_AFTER {
                    return false;
                }
                self.samples.clear();
            }
        }
        self.rejected = 0;
        // An ambiguous square (ratio near 1) may have picked the mirrored pose: trust it less.
        let trust = if ambiguity < 2.0 { 0.3 } else { 1.0 };
        self.samples.push_back((goal, trust / (range * range)));
        while self.samples.len() > window {
            self.samples.pop_front();
        }
        true
    }

    /// The weighted mean `T_odom_goal`, once anything was added.
    pub fn estimate(&self) -> Option<Se2> {
        if self.samples.is_empty() {
            return None;
        }
        let (mut x, mut y, mut s, mut c, mut wsum) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (g, w) in &self.samples {
            x += w * g.x;
            y += w * g.y;
            s += w * g.theta.sin();
            c += w * g.theta.cos();
            wsum += w;
        }
        Some(Se2::new(x / wsum, y / wsum, s.atan2(c)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_and_rejects_a_single_outlier() {
        let mut f = GoalFilter::default();
        assert!(f.add(Se2::new(1.0, 0.0, 0.0), 0.5, 10.0, 6));
        assert!(f.add(Se2::new(1.002, 0.0, 0.0), 0.5, 10.0, 6));
        assert!(!f.add(Se2::new(1.3, 0.0, 0.0), 0.5, 10.0, 6));
        let e = f.estimate().unwrap();
        assert!((e.x - 1.001).abs() < 1e-9);
        // A persistent change restarts the estimate.
        f.add(Se2::new(1.3, 0.0, 0.0), 0.5, 10.0, 6);
        assert!(f.add(Se2::new(1.3, 0.0, 0.0), 0.5, 10.0, 6));
        assert!((f.estimate().unwrap().x - 1.3).abs() < 1e-9);
    }
}
