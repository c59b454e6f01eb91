//! Turning the 12-D action into motor set-points, in velocity or position mode.

use super::build::JointInfo;
use super::layout::{ActuatorKind, ControlMode, ACTUATOR_KINDS, NUM_ACTUATORS};
use super::params::{ActuatorLimits, RobotParams};
use rapier3d::prelude::*;

/// The limits of the actuator at action index `i`.
pub fn limits(params: &RobotParams, i: usize) -> ActuatorLimits {
    match ACTUATOR_KINDS[i] {
        ActuatorKind::Wheel => params.wheel,
        ActuatorKind::Bending => params.bending,
        ActuatorKind::Rotation => params.rotation,
        ActuatorKind::Camera => params.camera,
    }
}

/// Maps an action component in [−1, 1] to a position set-point within the joint's range.
pub fn position_setpoint(lim: &ActuatorLimits, a: Real) -> Real {
    let a = a.clamp(-1.0, 1.0);
    let mid = 0.5 * (lim.min_pos + lim.max_pos);
    let half = 0.5 * (lim.max_pos - lim.min_pos);
    mid + a * half
}

/// Inverse of [`position_setpoint`]: the action that asks for joint position `q`.
pub fn position_action(lim: &ActuatorLimits, q: Real) -> Real {
    let mid = 0.5 * (lim.min_pos + lim.max_pos);
    let half = 0.5 * (lim.max_pos - lim.min_pos);
    ((q - mid) / half).clamp(-1.0, 1.0)
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: Real) -> Real {
    use std::f32::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// Advances a servo's reference angle by one substep of `dt` seconds.
///
/// Velocity mode integrates the commanded speed; position mode slews towards the commanded
/// position at the actuator's top speed. The reference does not run more than `max_lead`
/// ahead of the measured angle `q` (so a stalled actuator pushes instead of winding up), but
/// a position servo pushed off its set-point keeps its reference there and pushes back up to
/// its torque limit. Joint references stay within the range. Returns the new reference and the feed-forward speed.
pub fn advance_reference(
    lim: &ActuatorLimits,
    mode: ControlMode,
    a: Real,
    reference: Real,
    q: Real,
    dt: Real,
) -> (Real, Real) {
    let a = if a.is_finite() {
        a.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let (mut r, speed, target) = match mode {
        ControlMode::Velocity => {
            let v = a * lim.max_speed;
            (reference + v * dt, v, None)
        }
        ControlMode::Position => {
            let target = position_setpoint(lim, a);
            let step = (target - reference).clamp(-lim.max_speed * dt, lim.max_speed * dt);
            (reference + step, 0.0, Some(target))
        }
    };
    let lead = wrap_angle(r - q);
    if lead.abs() > lim.max_lead {
        let limited = q + lim.max_lead * lead.signum();
        // A position servo holds its set-point against a load pushing the joint away from it:
        // the lead limit only keeps the reference from running ahead towards the target.
        let towards_target = target.is_none_or(|t| (t - limited).abs() <= (t - r).abs());
        if towards_target {
            r = limited;
        }
    }
    if lim.min_pos.is_finite() {
        r = r.clamp(lim.min_pos, lim.max_pos);
    }
    (wrap_angle(r), speed)
}

/// Relative rotation angle of a revolute joint (rad), positive about its axis.
pub fn joint_angle(bodies: &RigidBodySet, j: &JointInfo) -> Real {
    let r1 = bodies[j.body1].rotation();
    let r2 = bodies[j.body2].rotation();
    let rel = r1.inverse() * *r2;
    let twist = Vector::new(rel.x, rel.y, rel.z).dot(j.axis);
    let mut angle = 2.0 * twist.atan2(rel.w);
    if angle > std::f32::consts::PI {
        angle -= 2.0 * std::f32::consts::PI;
    } else if angle < -std::f32::consts::PI {
        angle += 2.0 * std::f32::consts::PI;
    }
    angle
}

/// Relative angular speed of a revolute joint about its axis (rad/s).
pub fn joint_speed(bodies: &RigidBodySet, j: &JointInfo) -> Real {
    let b1 = &bodies[j.body1];
    let b2 = &bodies[j.body2];
    let axis_world = *b1.rotation() * j.axis;
    (b2.angvel() - b1.angvel()).dot(axis_world)
}

/// Writes one actuator's reference, feed-forward speed and torque limit into its motor.
pub fn drive(
    joints: &mut ImpulseJointSet,
    j: &JointInfo,
    lim: &ActuatorLimits,
    reference: Real,
    speed: Real,
) {
    if let Some(joint) = joints.get_mut(j.handle, false) {
        joint
            .data
            .set_motor(
                JointAxis::AngX,
                reference,
                speed,
                lim.stiffness,
                lim.damping,
            )
            .set_motor_max_force(JointAxis::AngX, lim.max_torque);
    }
}

/// Sets the hard range limits of every joint (wheels have none).
pub fn set_limits(joints: &mut ImpulseJointSet, infos: &[JointInfo], params: &RobotParams) {
    for (k, j) in infos.iter().enumerate() {
        let lim = limits(params, NUM_ACTUATORS - infos.len() + k);
        if let Some(joint) = joints.get_mut(j.handle, false) {
            joint
                .data
                .set_limits(JointAxis::AngX, [lim.min_pos, lim.max_pos]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_leads_by_at_most_max_lead() {
        let lim = RobotParams::default().bending;
        let mut r = 0.0;
        for _ in 0..1000 {
            r = advance_reference(&lim, ControlMode::Velocity, 1.0, r, 0.0, 0.005).0;
        }
        assert!((r - lim.max_lead).abs() < 1e-6);
        let (r, _) = advance_reference(&lim, ControlMode::Position, 1.0, 0.0, 0.0, 0.005);
        assert!((r - lim.max_speed * 0.005).abs() < 1e-6);
        let (r, v) = advance_reference(&lim, ControlMode::Velocity, Real::NAN, 0.3, 0.3, 0.005);
        assert!((r - 0.3).abs() < 1e-6 && v == 0.0, "{r} {v}");
    }

    #[test]
    fn wrap_angle_stays_in_range() {
        for k in -20..20 {
            let a = k as Real * 0.7;
            let w = wrap_angle(a);
            assert!(w > -std::f32::consts::PI - 1e-6 && w <= std::f32::consts::PI + 1e-6);
            assert!(
                ((a - w) / std::f32::consts::TAU).fract().abs() < 1e-4
                    || ((a - w) / std::f32::consts::TAU).fract().abs() > 1.0 - 1e-4
            );
        }
    }
}
