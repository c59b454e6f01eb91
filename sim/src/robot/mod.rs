//! The PIRATE-like robot: parameters, part layout, rapier bodies and joints, actuators.
//!
//! ```text
//! [camera on J6] M1(w1) -J1(w2)- M2 -J2- M3(w3) -J3- M4(w4) -J4- M5 -J5(w5)- M6(w6)
//!                \______ front V ______/   rotation   \______ rear V ______/
//! ```
//! M3 and M4 run along one wall; closing J1, J2 (J4, J5) lifts the apex wheel w2 (w5) against
//! the opposite wall while w1 and w3 (w4 and w6) press on the first: that is clamping.

pub mod actuators;
pub mod build;
pub mod layout;
pub mod params;
pub mod placement;

pub use build::{Posture, RobotHandles};
pub use layout::{ActuatorKind, ControlMode, ACTUATOR_NAMES, DEFAULT_MODES, NUM_ACTUATORS};
pub use params::{ActuatorLimits, RobotParams};

use layout::{NUM_JOINTS, NUM_WHEELS};
use rapier3d::prelude::*;

/// The robot in a world: its handles, actuator modes and the current set-points.
#[derive(Clone, Debug)]
pub struct Robot {
    /// Physical parameters it was built with.
    pub params: RobotParams,
    /// Rapier handles of its parts.
    pub handles: RobotHandles,
    /// Control mode of each actuator, in action order.
    pub modes: [ControlMode; NUM_ACTUATORS],
    /// The last action applied, in action order, clamped to [−1, 1].
    pub action: [Real; NUM_ACTUATORS],
    /// Accumulated wheel rotation (rad) since reset, w1..w6.
    pub wheel_angles: [Real; NUM_WHEELS],
    /// Axle angles (rad, wrapped) at the last encoder update: the encoders count the change
    /// of the axle joints' angles, not the bodies' angular velocities, which the solver
    /// leaves a little off the motion it integrates (a braked wheel "spun" at 0.2 rad/s).
    axle_angles: [Real; NUM_WHEELS],
    /// Wheel spin speeds over the last substep (rad/s).
    wheel_rates: [Real; NUM_WHEELS],
    /// Servo references (rad, wrapped), in action order.
    pub references: [Real; NUM_ACTUATORS],
}

impl Robot {
    /// Spawns the robot in `world` at `base` in `posture`, holding that posture.
    pub fn spawn(
        world: &mut PhysicsWorld,
        params: RobotParams,
        posture: &Posture,
        base: &Pose,
    ) -> Self {
        let handles = build::spawn(world, &params, posture, base);
        actuators::set_limits(&mut world.impulse_joints, &handles.joints, &params);
        let mut action = [0.0; NUM_ACTUATORS];
        for j in 0..NUM_JOINTS {
            let i = layout::joint_action(j);
            if DEFAULT_MODES[i] == ControlMode::Position {
                action[i] =
                    actuators::position_action(&actuators::limits(&params, i), posture.joints[j]);
            }
        }
        let mut references = [0.0; NUM_ACTUATORS];
        for (j, q) in posture.joints.iter().enumerate() {
            references[layout::joint_action(j)] = *q;
        }
        Self {
            params,
            handles,
            modes: DEFAULT_MODES,
            action,
            wheel_angles: [0.0; NUM_WHEELS],
            axle_angles: [0.0; NUM_WHEELS],
            wheel_rates: [0.0; NUM_WHEELS],
            references,
        }
    }

    /// Sets the action (non-finite components become 0, others are clamped to [−1, 1]).
    pub fn set_action(&mut self, action: &[Real; NUM_ACTUATORS]) {
        for (dst, a) in self.action.iter_mut().zip(action) {
            *dst = if a.is_finite() {
                a.clamp(-1.0, 1.0)
            } else {
                0.0
            };
        }
    }

    /// Switches the control mode of the actuator at action index `i`.
    pub fn set_mode(&mut self, i: usize, mode: ControlMode) {
        if layout::ACTUATOR_KINDS[i] != ActuatorKind::Wheel {
            self.modes[i] = mode;
        }
    }

    /// Angle of joint J(i+1) (rad).
    pub fn joint_angle(&self, bodies: &RigidBodySet, i: usize) -> Real {
        actuators::joint_angle(bodies, &self.handles.joints[i])
    }

    /// Speed of joint J(i+1) (rad/s).
    pub fn joint_speed(&self, bodies: &RigidBodySet, i: usize) -> Real {
        actuators::joint_speed(bodies, &self.handles.joints[i])
    }

    /// Spin speed of wheel w(i+1) relative to its module over the last substep (rad/s),
    /// positive drives forward.
    pub fn wheel_speed(&self, i: usize) -> Real {
        self.wheel_rates[i]
    }

    /// Advances the servo references by `dt` and writes them into the motors.
    pub fn apply(&mut self, world: &mut PhysicsWorld, dt: Real) {
        for i in 0..NUM_ACTUATORS {
            let info = self.actuator(i);
            let lim = actuators::limits(&self.params, i);
            let mode = if i < NUM_WHEELS {
                ControlMode::Velocity
            } else {
                self.modes[i]
            };
            let q = actuators::joint_angle(&world.bodies, &info);
            let (r, v) =
                actuators::advance_reference(&lim, mode, self.action[i], self.references[i], q, dt);
            self.references[i] = r;
            actuators::drive(&mut world.impulse_joints, &info, &lim, r, v);
        }
    }

    /// The joint driven by the actuator at action index `i`.
    fn actuator(&self, i: usize) -> build::JointInfo {
        if i < NUM_WHEELS {
            self.handles.axles[i]
        } else {
            self.handles.joints[i - NUM_WHEELS]
        }
    }

    /// Updates the wheel encoders after a substep of `dt` seconds.
    pub fn integrate_encoders(&mut self, bodies: &RigidBodySet, dt: Real) {
        for w in 0..NUM_WHEELS {
            let q = actuators::joint_angle(bodies, &self.handles.axles[w]);
            let turned = actuators::wrap_angle(q - self.axle_angles[w]);
            self.axle_angles[w] = q;
            self.wheel_angles[w] += turned;
            self.wheel_rates[w] = turned / dt;
        }
    }

    /// Every rigid body of the robot.
    pub fn bodies(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        self.handles
            .modules
            .iter()
            .chain(self.handles.wheels.iter())
            .copied()
            .chain(std::iter::once(self.handles.camera))
    }
}
