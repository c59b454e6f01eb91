//! Scripted Clamp Drive: close both Vs (stalled on the wall they press) and drive forward.

use super::{world, Joints, CLAMP_SPEED};
use crate::policy::{Command, Context, Policy, PolicyError};
use crate::skill::Skill;
use rapier3d::math::Real;

/// Clamps both Vs, holds J3 where it was when the skill started, drives every wheel forward.
#[derive(Clone, Debug, Default)]
pub struct ClampDrive {
    hold_j3: Option<Real>,
}

impl Policy for ClampDrive {
    fn reset(&mut self, _seed: u64) {
        self.hold_j3 = None;
    }

    fn activate(&mut self, _ctx: &Context) {
        self.hold_j3 = None;
    }

    fn act(&mut self, ctx: &Context) -> Result<Command, PolicyError> {
        let w = world(ctx)?;
        let j = Joints::new(w);
        let q3 = *self
            .hold_j3
            .get_or_insert_with(|| w.robot.joint_angle(&w.physics.bodies, 2));
        let mut a = [1.0; 12];
        a[6] = CLAMP_SPEED;
        a[7] = CLAMP_SPEED;
        a[8] = j.rotation(q3);
        a[9] = CLAMP_SPEED;
        a[10] = CLAMP_SPEED;
        a[11] = j.camera(0.0);
        Ok(Command {
            action: a,
            modes: Skill::ClampDrive.modes(),
            skill: Some(Skill::ClampDrive),
        })
    }

    fn done(&self, ctx: &Context) -> bool {
        super::rule_moves_on(ctx, Skill::ClampDrive)
    }
}
