//! Every physical parameter of the robot, in one documented struct.
//!
//! Defaults describe a PIRATE-like robot for ~100 mm inner-diameter pipe (it clamps from
//! 80 to 125 mm). Sources of the values are given per field; where no datasheet exists the
//! value is an engineering estimate in the range a small geared DC-motor robot would have.

use super::actuators;
use super::layout::{ActuatorKind, ACTUATOR_KINDS};
use rapier3d::math::Real;
use serde::{Deserialize, Serialize};

/// Limits and servo gains of one actuated joint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActuatorLimits {
    /// Lowest joint position (rad); ignored for wheels.
    pub min_pos: Real,
    /// Highest joint position (rad); ignored for wheels.
    pub max_pos: Real,
    /// Largest speed the motor reaches (rad/s).
    pub max_speed: Real,
    /// Largest torque the motor gives (N·m).
    pub max_torque: Real,
    /// Servo stiffness (N·m/rad) pulling the joint towards its moving reference.
    pub stiffness: Real,
    /// Servo damping (N·m·s/rad) on the speed error.
    pub damping: Real,
    /// Largest lead of the reference over the measured position (rad): a stalled joint then
    /// pushes with at most `stiffness·max_lead` (capped by `max_torque`) instead of winding up.
    pub max_lead: Real,
}

/// Geometry, masses, friction and actuators of the PIRATE-like robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotParams {
    /// Nose module M1: from J1 to the centre of wheel w1 (m). The V's outer arm; long enough
    /// to span a 125 mm pipe (PIRATE modules are 50–110 mm, Dertien 2011).
    pub nose_length: Real,
    /// Apex modules M2 and M5: between the two bending joints of a V (m).
    pub apex_length: Real,
    /// Middle modules M3 and M4: from a V's inner bending joint to the rotation joint J3 (m).
    pub middle_length: Real,
    /// Radius of the module bodies, modelled as capsules (m): 32 mm body diameter.
    pub body_radius: Real,
    /// Rolling radius of a wheel's tyre (m), modelled as a ball about the wheel's centre.
    pub wheel_radius: Real,
    /// Offset of each wheel's centre from its module's axis towards the wall that wheel clamps
    /// against (m): PIRATE's wheels sit on the outer corners of the Vs, so they stick out of
    /// the body only on their clamping side (reach `wheel_offset + wheel_radius` = 25 mm
    /// against the 16 mm shell). A straight robot therefore tips onto its shell, where the
    /// wheels do not touch: it cannot drive unclamped.
    pub wheel_offset: Real,
    /// Mass of each module M1..M6 (kg); the nose carries the camera electronics.
    pub module_mass: [Real; 6],
    /// Mass of one wheel with its hub (kg).
    pub wheel_mass: Real,
    /// Rotational inertia of a wheel about its axle (kg·m²), including the motor rotor's
    /// inertia reflected through the gearbox (rotor ~2·10⁻⁹ kg·m² × 300² ≈ 2·10⁻⁴).
    pub wheel_inertia: Real,
    /// Mass of the camera head on J6 (kg).
    pub camera_mass: Real,
    /// Distance of the camera (J6) ahead of the nose wheel's centre (m).
    pub camera_offset: Real,
    /// Coulomb friction of the rubber tyres on the pipe wall (rubber on PVC: 0.6–1.0).
    pub wheel_friction: Real,
    /// Friction of the module shells on the wall (PVC/ABS on PVC: ~0.3).
    pub body_friction: Real,
    /// Bending joints J1, J2, J4, J5 (positive angles close the V: clamping). ±110° range;
    /// 3 N·m and 1.5 rad/s are typical of a 6 W micro gear-motor with a 1:300 reduction.
    pub bending: ActuatorLimits,
    /// Rotation joint J3 about the long axis: a full turn each way, 3 N·m (the bending joints'
    /// gear-motor). At 1.5 N·m a robot wedged in a bend with its wheels pushing (~250 N on
    /// the wall) twisted J3 until the V's plane turned into the bend and ground through it.
    pub rotation: ActuatorLimits,
    /// Camera tilt joint J6 (in the front V's bending plane): ±90°.
    pub camera: ActuatorLimits,
    /// Wheel motors: 10 rad/s (0.14 m/s at the tyre) and 0.6 N·m.
    pub wheel: ActuatorLimits,
}

impl Default for RobotParams {
    fn default() -> Self {
        Self {
            nose_length: 0.11,
            apex_length: 0.10,
            middle_length: 0.06,
            body_radius: 0.016,
            wheel_radius: 0.014,
            wheel_offset: 0.011,
            module_mass: [0.35, 0.30, 0.30, 0.30, 0.30, 0.30],
            wheel_mass: 0.025,
            wheel_inertia: 2.0e-4,
            camera_mass: 0.03,
            camera_offset: 0.01,
            wheel_friction: 0.8,
            body_friction: 0.3,
            bending: ActuatorLimits {
                min_pos: -110f32.to_radians(),
                max_pos: 110f32.to_radians(),
                max_speed: 1.5,
                max_torque: 3.0,
                stiffness: 40.0,
                damping: 1.0,
                max_lead: 0.07,
            },
            rotation: ActuatorLimits {
                min_pos: -180f32.to_radians(),
                max_pos: 180f32.to_radians(),
                max_speed: 1.5,
                max_torque: 3.0,
                stiffness: 40.0,
                damping: 0.5,
                max_lead: 0.1,
            },
            camera: ActuatorLimits {
                min_pos: -90f32.to_radians(),
                max_pos: 90f32.to_radians(),
                max_speed: 2.0,
                max_torque: 0.3,
                stiffness: 5.0,
                damping: 0.05,
                max_lead: 0.1,
            },
            wheel: ActuatorLimits {
                min_pos: Real::NEG_INFINITY,
                max_pos: Real::INFINITY,
                max_speed: 10.0,
                max_torque: 0.6,
                stiffness: 5.0,
                damping: 0.2,
                max_lead: 0.15,
            },
        }
    }
}

impl RobotParams {
    /// Total mass of the robot (kg).
    pub fn total_mass(&self) -> Real {
        self.module_mass.iter().sum::<Real>() + 6.0 * self.wheel_mass + self.camera_mass
    }

    /// Robot length from the front of w1 to the back of w6 (m).
    pub fn length(&self) -> Real {
        2.0 * (self.nose_length + self.apex_length + self.middle_length + self.wheel_radius)
    }

    /// The range `[min, max]` (rad) that position mode maps −1..1 onto for the actuator at
    /// action index `i`, or `None` for a wheel (wheels take speeds only).
    pub fn position_range(&self, i: usize) -> Option<[Real; 2]> {
        let lim = actuators::limits(self, i);
        (ACTUATOR_KINDS[i] != ActuatorKind::Wheel).then_some([lim.min_pos, lim.max_pos])
    }

    /// Distance from a wheel's contact point to its module's axis (m).
    pub fn wheel_reach(&self) -> Real {
        self.wheel_radius + self.wheel_offset
    }

    /// Bending angles (J1 = outer, J2 = inner, rad) that clamp a V in a straight pipe of
    /// inner diameter `diameter`, or `None` if the V cannot span it.
    ///
    /// The middle module lies along one wall (its wheel touching it); the apex arm rises at φ
    /// until the apex wheel touches the opposite wall, and the nose arm falls at ψ until its
    /// wheel touches the first wall again. Wheel centres sit `wheel_offset` off the axes.
    pub fn clamp_angles(&self, diameter: Real) -> Option<(Real, Real)> {
        let (e, r) = (self.wheel_offset, self.wheel_radius);
        // Apex: a·sin φ + e·cos φ = D − 2r − e.
        let phi = arm_angle(self.apex_length, e, diameter - 2.0 * r - e)?;
        // Nose: l·sin ψ + e·cos ψ = D − 2r − e·cos φ.
        let psi = arm_angle(self.nose_length, e, diameter - 2.0 * r - e * phi.cos())?;
        Some((phi + psi, phi))
    }

    /// Checks the parameters are physically meaningful; names the first bad field.
    pub fn validate(&self) -> Result<(), RobotParamsError> {
        let positive = [
            ("nose_length", self.nose_length),
            ("apex_length", self.apex_length),
            ("middle_length", self.middle_length),
            ("body_radius", self.body_radius),
            ("wheel_radius", self.wheel_radius),
            ("wheel_mass", self.wheel_mass),
            ("wheel_inertia", self.wheel_inertia),
            ("camera_mass", self.camera_mass),
            ("wheel_friction", self.wheel_friction),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(RobotParamsError::NotPositive { field, value });
            }
        }
        if self
            .module_mass
            .iter()
            .any(|m| !(m.is_finite() && *m > 0.0))
        {
            return Err(RobotParamsError::ModuleMass);
        }
        if !(self.wheel_offset.is_finite() && self.wheel_offset >= 0.0) {
            return Err(RobotParamsError::WheelOffset);
        }
        if self.wheel_reach() <= self.body_radius {
            return Err(RobotParamsError::WheelInsideBody);
        }
        for (actuator, a) in [
            ("bending", self.bending),
            ("rotation", self.rotation),
            ("camera", self.camera),
            ("wheel", self.wheel),
        ] {
            if !(a.max_speed > 0.0 && a.max_torque > 0.0 && a.stiffness > 0.0 && a.max_lead > 0.0) {
                return Err(RobotParamsError::ActuatorNotPositive { actuator });
            }
            if a.min_pos >= a.max_pos {
                return Err(RobotParamsError::ActuatorRange { actuator });
            }
        }
        Ok(())
    }
}

/// Why robot parameters are refused; each message names the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RobotParamsError {
    /// A length, mass, inertia or friction is not a positive number.
    #[error("robot.{field} must be a positive number, got {value}")]
    NotPositive {
        /// The field's name.
        field: &'static str,
        /// The value given.
        value: Real,
    },
    /// A module mass is not positive.
    #[error("robot.module_mass: every mass must be positive")]
    ModuleMass,
    /// The wheel offset is negative or not a number.
    #[error("robot.wheel_offset must be zero or positive")]
    WheelOffset,
    /// The wheels do not reach beyond the module shells.
    #[error("robot.wheel_radius + robot.wheel_offset must exceed robot.body_radius")]
    WheelInsideBody,
    /// An actuator's speed, torque, stiffness or lead is not positive.
    #[error("robot.{actuator}: speed, torque, stiffness and lead must be positive")]
    ActuatorNotPositive {
        /// `bending`, `rotation`, `camera` or `wheel`.
        actuator: &'static str,
    },
    /// An actuator's position range is empty.
    #[error("robot.{actuator}: min_pos must be below max_pos")]
    ActuatorRange {
        /// `bending`, `rotation`, `camera` or `wheel`.
        actuator: &'static str,
    },
}

/// The angle θ in (0, π/2) with `length·sin θ + offset·cos θ = rise`, if there is one.
fn arm_angle(length: Real, offset: Real, rise: Real) -> Option<Real> {
    let hyp = length.hypot(offset);
    if rise <= offset || rise >= hyp {
        return None;
    }
    Some((rise / hyp).asin() - offset.atan2(length))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_a_two_kilogram_robot_that_clamps_80_to_125() {
        let p = RobotParams::default();
        p.validate().unwrap();
        assert!((1.8..2.3).contains(&p.total_mass()), "{}", p.total_mass());
        for d in [0.080, 0.100, 0.125] {
            let (outer, inner) = p.clamp_angles(d).unwrap();
            assert!(
                outer < p.bending.max_pos && inner < p.bending.max_pos,
                "{d}"
            );
        }
    }

    #[test]
    fn position_ranges_are_the_joints_limits_and_wheels_have_none() {
        let p = RobotParams::default();
        assert!((0..6).all(|w| p.position_range(w).is_none()));
        let j3 = p.position_range(8).unwrap();
        assert_eq!(j3, [p.rotation.min_pos, p.rotation.max_pos]);
        assert_eq!(
            p.position_range(11),
            Some([p.camera.min_pos, p.camera.max_pos])
        );
        for i in [6, 7, 9, 10] {
            assert_eq!(
                p.position_range(i),
                Some([p.bending.min_pos, p.bending.max_pos])
            );
        }
    }
}
