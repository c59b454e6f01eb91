//! [`GoalStop`]: a learned skill that hands control back where its goal is reached or the
//! rules take control from it ([`crate::handoff::hands_back`], the point past which the
//! learning environments' skill episodes never run) instead of always running its full
//! option.

use crate::handoff;
use crate::policy::{Command, Context, Policy, PolicyError};
use crate::scripted::sensing::{self, Bend};
use crate::skill::Skill;

/// A skill policy whose [`Policy::done`] also says yes once it hands back control
/// ([`handoff::hands_back`]) for the bend the rules worked on when it was activated.
pub struct GoalStop {
    skill: Skill,
    inner: Box<dyn Policy>,
    bend: Option<Bend>,
}

impl GoalStop {
    /// `inner`, run as `skill`.
    pub fn new(skill: Skill, inner: Box<dyn Policy>) -> Self {
        Self {
            skill,
            inner,
            bend: None,
        }
    }
}

impl Policy for GoalStop {
    fn reset(&mut self, seed: u64) {
        self.bend = None;
        self.inner.reset(seed);
    }

    fn activate(&mut self, ctx: &Context) {
        self.bend = ctx
            .env
            .world()
            .and_then(|w| handoff::focus(&sensing::sense(w)));
        self.inner.activate(ctx);
    }

    fn act(&mut self, ctx: &Context) -> Result<Command, PolicyError> {
        self.inner.act(ctx)
    }

    fn done(&self, ctx: &Context) -> bool {
        let handing_back = || {
            ctx.env.world().is_some_and(|world| {
                handoff::hands_back(self.skill, &sensing::sense(world), self.bend.as_ref())
            })
        };
        self.inner.done(ctx) || handing_back()
    }

    fn activity(&self) -> Option<String> {
        self.inner.activity()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::NaiveDrive;
    use crate::Hierarchical;
    use pirate_sim::env::{Env, EnvConfig};
    use pirate_sim::scenario;

    #[test]
    fn a_wrapped_skill_is_done_where_the_rules_hand_over() {
        let mut env = Env::new(scenario::find("bend-1d").unwrap(), EnvConfig::default()).unwrap();
        let mut agent = crate::scripted::agent();
        let (mut obs, _) = env.reset(0);
        agent.reset(0);
        let mut exit = GoalStop::new(Skill::ExitTurn, Box::new(NaiveDrive));
        let mut active = false;
        for _ in 0..4000 {
            let ctx = Context {
                obs: &obs,
                env: &env,
            };
            if active && exit.done(&ctx) {
                let s = sensing::sense(env.world().unwrap());
                assert_eq!(handoff::rule(&s), Skill::ClampDrive, "the tail is through");
                return;
            }
            let cmd = agent.act(&ctx).unwrap();
            if !active && running(&agent) == Some(Skill::ExitTurn) {
                exit.activate(&ctx);
                active = true;
                assert!(!exit.done(&ctx), "not done as it starts");
            }
            let step = env.step(&cmd.actuation).unwrap();
            obs = step.obs;
            assert!(
                !(step.terminated || step.truncated),
                "ended before the hand-off"
            );
        }
        panic!("Exit Turn never handed over");
    }

    fn running(agent: &Hierarchical) -> Option<Skill> {
        agent.active().map(|(s, _)| s)
    }
}
