//! The arena as the localizer needs it: where each arena marker's corners are in the world,
//! and the robot marker (dictionary, id, side, height, forward axis, offset).

use std::collections::HashMap;

use tagtrail_geometry::nalgebra::Point3;
use tagtrail_markers::layout::{Forward, RobotMarker};
use tagtrail_markers::{Dictionary, Layout};

use crate::LocalizeError;

/// Arena markers by id, and the robot marker.
#[derive(Debug, Clone)]
pub struct ArenaMap {
    /// Layout name (for messages).
    pub name: String,
    /// Dictionary of the arena markers.
    pub dictionary: Dictionary,
    /// Dictionary of the robot marker.
    pub robot_dictionary: Dictionary,
    /// The robot marker.
    pub robot: RobotMarker,
    /// Corners TL, TR, BR, BL in the world (z = 0) by marker id.
    corners: HashMap<usize, [Point3<f64>; 4]>,
    /// Side of each marker by id, metres.
    sides: HashMap<usize, f64>,
}

impl ArenaMap {
    /// Checks the layout (markers, a robot entry whose marker cannot be confused with an arena
    /// marker, known dictionaries) and indexes its markers.
    pub fn new(layout: &Layout) -> Result<Self, LocalizeError> {
        let fail = |message: String| LocalizeError::Layout {
            layout: layout.name.clone(),
            message,
        };
        layout.validate().map_err(|e| fail(e.to_string()))?;
        let placed = layout.placed_markers();
        if placed.is_empty() {
            return Err(fail("it places no arena markers".into()));
        }
        let robot = layout
            .robot
            .clone()
            .ok_or_else(|| fail("it has no [robot] entry (dictionary, id, side, height)".into()))?;
        let dictionary =
            Dictionary::predefined(&layout.dictionary).map_err(|e| fail(e.to_string()))?;
        let robot_dictionary =
            Dictionary::predefined(&robot.dictionary).map_err(|e| fail(e.to_string()))?;
        if robot.id >= robot_dictionary.len() {
            return Err(fail(format!(
                "robot marker id {} is not in {} ({} ids)",
                robot.id,
                robot_dictionary.name(),
                robot_dictionary.len()
            )));
        }
        if robot_dictionary.name() == dictionary.name() && placed.iter().any(|m| m.id == robot.id) {
            return Err(fail(format!(
                "robot marker {} id {} is also an arena marker",
                robot.dictionary, robot.id
            )));
        }
        Ok(ArenaMap {
            name: layout.name.clone(),
            dictionary,
            robot_dictionary,
            robot,
            corners: placed.iter().map(|m| (m.id, m.corners)).collect(),
            sides: placed.iter().map(|m| (m.id, m.side)).collect(),
        })
    }

    /// World corners of arena marker `id`.
    pub fn corners(&self, id: usize) -> Option<&[Point3<f64>; 4]> {
        self.corners.get(&id)
    }

    /// Side of arena marker `id`, metres.
    pub fn side(&self, id: usize) -> Option<f64> {
        self.sides.get(&id).copied()
    }

    /// Every arena marker id, sorted.
    pub fn ids(&self) -> Vec<usize> {
        let mut ids: Vec<usize> = self.corners.keys().copied().collect();
        ids.sort_unstable();
        ids
    }

    /// Robot heading minus the marker's own x-axis angle, radians: which marker axis points
    /// forward.
    pub fn forward_turn(&self) -> f64 {
        use std::f64::consts::{FRAC_PI_2, PI};
        match self.robot.forward {
            Forward::Up => FRAC_PI_2,
            Forward::Right => 0.0,
            Forward::Down => -FRAC_PI_2,
            Forward::Left => PI,
        }
    }
}
