//! Names and order of the robot's parts, actuators and the 12-D action.
//!
//! Action order (one place for it): `w1, w2, w3, w4, w5, w6, J1, J2, J3, J4, J5, J6`.

use serde::{Deserialize, Serialize};

/// Number of actuators, and of action components.
pub const NUM_ACTUATORS: usize = 12;
/// Number of joints J1..J6.
pub const NUM_JOINTS: usize = 6;
/// Number of wheels w1..w6.
pub const NUM_WHEELS: usize = 6;
/// Number of module links M1..M6.
pub const NUM_MODULES: usize = 6;

/// Action/actuator names in action order.
pub const ACTUATOR_NAMES: [&str; NUM_ACTUATORS] = [
    "w1", "w2", "w3", "w4", "w5", "w6", "J1", "J2", "J3", "J4", "J5", "J6",
];

/// Index of wheel `i` (0-based: w1 = 0) in the action vector.
pub const fn wheel_action(i: usize) -> usize {
    i
}

/// Index of joint `i` (0-based: J1 = 0) in the action vector.
pub const fn joint_action(i: usize) -> usize {
    NUM_WHEELS + i
}

/// What kind of actuator sits at an action index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ActuatorKind {
    /// A wheel motor (always speed-controlled by the servo; the mode picks the set-point).
    Wheel,
    /// A bending joint of a V (J1, J2, J4, J5).
    Bending,
    /// The rotation joint J3 about the long axis.
    Rotation,
    /// The camera tilt joint J6.
    Camera,
}

/// The kind of each actuator, in action order.
pub const ACTUATOR_KINDS: [ActuatorKind; NUM_ACTUATORS] = {
    use ActuatorKind::*;
    [
        Wheel, Wheel, Wheel, Wheel, Wheel, Wheel, Bending, Bending, Rotation, Bending, Bending,
        Camera,
    ]
};

/// How an actuator interprets its action component.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ControlMode {
    /// The action is a speed set-point: −1..1 maps to ±max speed.
    #[default]
    Velocity,
    /// The action is a position set-point: −1..1 maps to the joint's range.
    Position,
}

/// The paper's Table I: wheels and J1, J2, J4, J5 in velocity mode, J3 and J6 in position.
pub const DEFAULT_MODES: [ControlMode; NUM_ACTUATORS] = {
    use ControlMode::*;
    [
        Velocity, Velocity, Velocity, Velocity, Velocity, Velocity, Velocity, Velocity, Position,
        Velocity, Velocity, Position,
    ]
};
