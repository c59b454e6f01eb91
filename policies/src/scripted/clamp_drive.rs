//! Scripted Clamp Drive: close both Vs towards their clamp angles (stalled on the wall they
//! press) and drive forward.

use super::{clamp_speed, sensing::sense, world, Joints};
use crate::policy::{Command, Context, Policy, PolicyError};
use crate::skill::Skill;
use rapier3d::math::Real;

/// How far a bending joint may be from its hold target for the Vs to count as clamped into
/// shape (rad): the hold margin plus room for a pipe a little off its nominal diameter.
const CLAMP_TOLERANCE: Real = 0.15;

/// Clamps both Vs, holds J3 where it was when the skill started (after another skill ran;
/// a run of Clamp Drive options keeps one hold angle), and drives every wheel forward once
/// both Vs grip the wall with their outer and apex wheels or are in their clamp shape
/// (wheels pushing a half-clamped chain buckle it: their 40 N each overpower the 3 N·m
/// joints).
#[derive(Clone, Debug, Default)]
pub struct ClampDrive {
    hold_j3: Option<(Real, u32)>,
}

/// Velocity-mode action that brings a joint of one V at `q` to its hold target `target`: it
/// closes a V short of it, and opens one past it only while the other V holds the robot
/// (`other_holds`). Taking over from Exit Turn, the rear V is folded past its straight clamp
/// angles and the front V open: opened first, the rear would let go of the wall with nothing
/// else holding, and in vertical pipe the robot slid back into the bend it had left.
fn shape_speed(q: Real, target: Real, other_holds: bool) -> Real {
    let speed = clamp_speed(q, target);
    if other_holds {
        speed
    } else {
        speed.max(0.0)
    }
}

impl Policy for ClampDrive {
    fn reset(&mut self, _seed: u64) {
        self.hold_j3 = None;
    }

    fn act(&mut self, ctx: &Context) -> Result<Command, PolicyError> {
        let w = world(ctx)?;
        let j = Joints::new(w);
        let sensed = sense(w);
        let q = sensed.joints;
        let q3 = match self.hold_j3 {
            Some((q3, last)) if super::continues(ctx, last) => q3,
            _ => q[2],
        };
        self.hold_j3 = Some((q3, ctx.env.info().steps));
        let (outer_hold, inner_hold) = j.hold();
        let targets = [outer_hold, inner_hold, inner_hold, outer_hold];
        let bending = [q[0], q[1], q[3], q[4]];
        let in_shape = bending
            .iter()
            .zip(targets)
            .all(|(q, t)| (t - q).abs() < CLAMP_TOLERANCE);
        let p = &sensed.pressed;
        let gripping = p[0] && p[1] && p[4] && p[5];
        let mut a = [if in_shape || gripping { 1.0 } else { 0.0 }; 12];
        let outer = j.clamp().0;
        let (front_holds, rear_holds) = (sensed.grips(0, outer), sensed.grips(1, outer));
        a[6] = shape_speed(q[0], outer_hold, rear_holds);
        a[7] = shape_speed(q[1], inner_hold, rear_holds);
        a[8] = j.rotation(q3);
        a[9] = shape_speed(q[3], inner_hold, front_holds);
        a[10] = shape_speed(q[4], outer_hold, front_holds);
        a[11] = j.camera(0.0);
        Ok(Command::of_skill(Skill::ClampDrive, &a))
    }

    fn done(&self, ctx: &Context) -> bool {
        super::rule_moves_on(ctx, Skill::ClampDrive)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_v_past_its_target_opens_only_while_the_other_v_holds() {
        let target = 0.5;
        assert!(
            shape_speed(0.9, target, true) < 0.0,
            "folded, the other V holding"
        );
        assert_eq!(
            shape_speed(0.9, target, false),
            0.0,
            "folded, nothing else holding"
        );
        assert!(
            shape_speed(0.1, target, false) > 0.0,
            "short of it: closes regardless"
        );
        assert_eq!(
            shape_speed(0.1, target, true),
            shape_speed(0.1, target, false)
        );
    }
}
