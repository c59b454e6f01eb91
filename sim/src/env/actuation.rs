//! [`Actuation`]: what drives the robot for one control step — the 12-D action and the
//! control mode of every actuator. The one input of [`super::Env::step`]; flat policies use
//! the paper's Table I modes, skills their Table II modes.

use crate::robot::{ControlMode, DEFAULT_MODES, NUM_ACTUATORS};
use rapier3d::math::Real;

/// An action: one value per actuator in [`crate::robot::ACTUATOR_NAMES`] order.
pub type Action = [Real; NUM_ACTUATORS];

/// One control step's input to the robot: set-points and the mode each is read in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuation {
    /// 12 values in [−1, 1], in action order (out-of-range values are clamped by the robot).
    pub action: Action,
    /// Control mode per actuator, in action order (wheels are always in velocity mode).
    pub modes: [ControlMode; NUM_ACTUATORS],
}

impl Actuation {
    /// `action` in the paper's Table I modes (a flat policy's actuation).
    pub fn flat(action: Action) -> Self {
        Self {
            action,
            modes: DEFAULT_MODES,
        }
    }

    /// `action` with every actuator in its `modes` entry.
    pub fn with_modes(action: Action, modes: [ControlMode; NUM_ACTUATORS]) -> Self {
        Self { action, modes }
    }
}
