//! The rule-based master: picks the skill [`crate::handoff::rule_after`] calls for.

use super::sensing::sense;
use crate::executor::Master;
use crate::policy::{Context, PolicyError};
use crate::skill::Skill;

/// Chooses skills by the robot's place relative to the next bend (privileged state), with
/// hysteresis in favour of the skill it chose last.
#[derive(Clone, Copy, Debug, Default)]
pub struct ScriptedMaster {
    last: Option<Skill>,
}

impl Master for ScriptedMaster {
    fn reset(&mut self, _seed: u64) {
        self.last = None;
    }

    fn choose(&mut self, ctx: &Context) -> Result<Skill, PolicyError> {
        let skill = crate::handoff::rule_after(&sense(super::world(ctx)?), self.last);
        self.last = Some(skill);
        Ok(skill)
    }
}
