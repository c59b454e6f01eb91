//! The rule-based master: picks the skill [`super::rule`] calls for.

use super::sensing::sense;
use crate::executor::Master;
use crate::policy::{Context, PolicyError};
use crate::skill::Skill;

/// Chooses skills by the robot's place relative to the next bend (privileged state).
#[derive(Clone, Copy, Debug, Default)]
pub struct ScriptedMaster;

impl Master for ScriptedMaster {
    fn choose(&mut self, ctx: &Context) -> Result<Skill, PolicyError> {
        Ok(super::rule(&sense(super::world(ctx)?)))
    }
}
