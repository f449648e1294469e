//! Motion primitives (turn in place, drive straight) executed on odometry, as the open-loop
//! methods and the final corrections do on a real base.

use crate::command::Command;
use crate::config::DockConfig;
use crate::frames::{Se2, wrap};
use crate::method::common::clamp_with_floor;

/// Longest a primitive may run, s: a guard against a base that does not move.
const PRIMITIVE_LIMIT_S: f64 = 15.0;

/// One primitive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    /// Turn in place by this angle, radians (positive left).
    Turn(f64),
    /// Drive straight by this distance, metres (negative backwards).
    Drive(f64),
}

/// A sequence of primitives and its progress.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Plan {
    /// The primitives in order.
    pub steps: Vec<Primitive>,
    index: usize,
    origin: Option<(f64, Se2)>,
    turned: f64,
    prev_theta: f64,
}

impl Plan {
    /// A plan from its primitives (zero-length ones dropped).
    pub fn new(steps: Vec<Primitive>) -> Self {
        let steps = steps
            .into_iter()
            .filter(|p| match p {
                Primitive::Turn(a) => a.abs() > 1e-6,
                Primitive::Drive(d) => d.abs() > 1e-6,
            })
            .collect();
        Plan {
            steps,
            ..Plan::default()
        }
    }

    /// The command for now given odometry `T_odom_robot`; `None` once every primitive is done.
    pub fn step(&mut self, cfg: &DockConfig, now: f64, odom: &Se2) -> Option<Command> {
        while self.index < self.steps.len() {
            let (t0, origin) = *self.origin.get_or_insert_with(|| {
                self.turned = 0.0;
                self.prev_theta = odom.theta;
                (now, *odom)
            });
            self.turned += wrap(odom.theta - self.prev_theta);
            self.prev_theta = odom.theta;
            let cmd = match self.steps[self.index] {
                Primitive::Turn(a) => {
                    let rem = a - self.turned;
                    (rem.abs() > cfg.turn_tolerance).then(|| Command {
                        v: 0.0,
                        w: clamp_with_floor(cfg.k_turn * rem, cfg.w_min, cfg.w_max),
                    })
                }
                Primitive::Drive(d) => {
                    let (s, c) = origin.theta.sin_cos();
                    let along = c * (odom.x - origin.x) + s * (odom.y - origin.y);
                    let rem = d - along;
                    (rem.abs() > cfg.drive_tolerance).then(|| Command {
                        v: clamp_with_floor(cfg.k_drive * rem, cfg.v_min, cfg.v_max),
                        // Hold the heading, as a base's drive-straight mode does.
                        w: (cfg.k_turn * wrap(origin.theta - odom.theta))
                            .clamp(-cfg.w_max, cfg.w_max),
                    })
                }
            };
            match cmd {
                Some(c) if now - t0 < PRIMITIVE_LIMIT_S => return Some(c),
                _ => {
                    self.index += 1;
                    self.origin = None;
                }
            }
        }
        None
    }
}
