//! [`Driver`]: what drives a session's robot, built from its [`Controller`] — a human sending
//! 12-D actions, an agent from the registry, or a human picking the skills of a hierarchical
//! agent ("human as master").

use crate::protocol::{Controller, ErrorCode};
use pirate_policies::executor::{Hierarchical, Master};
use pirate_policies::registry::{Registry, RegistryError};
use pirate_policies::skill::Skill;
use pirate_policies::{Command, Context, Policy, PolicyError};
use pirate_sim::env::Action;
use pirate_sim::robot::layout::NUM_WHEELS;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A human controller whose last action is older than this has its wheels stopped.
pub const DEAD_MAN: Duration = Duration::from_millis(500);

/// The skill a human master has picked, shared between the session and its master.
#[derive(Clone, Debug)]
pub struct SkillChoice(Arc<Mutex<Skill>>);

impl SkillChoice {
    fn new() -> Self {
        Self(Arc::new(Mutex::new(Skill::ClampDrive)))
    }

    /// Picks `skill` for the next decision point.
    pub fn set(&self, skill: Skill) {
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = skill;
    }

    fn get(&self) -> Skill {
        *self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// A master that runs whatever skill the human last picked.
struct HumanMaster(SkillChoice);

impl Master for HumanMaster {
    fn choose(&mut self, _ctx: &Context) -> Result<Skill, PolicyError> {
        Ok(self.0.get())
    }
}

/// What drives the robot of one session.
pub enum Driver {
    /// A human's 12-D actions (Table I modes), with the time each arrived.
    Human {
        /// The last action and when it arrived.
        last: Option<(Action, Instant)>,
    },
    /// A registered agent.
    Agent(Box<dyn Policy>),
    /// A hierarchical agent's skills under a human master.
    HumanMaster {
        /// The agent's skills under the human master.
        agent: Hierarchical,
        /// The human's current pick.
        choice: SkillChoice,
    },
}

impl Driver {
    /// The driver of `controller`. Errors carry the API error code: `unknown_agent`, or
    /// `conflict` for a human master over a human or an agent that has no skills.
    pub fn build(controller: &Controller, agents: &Registry) -> Result<Self, (ErrorCode, String)> {
        match controller {
            Controller::Human => Ok(Self::Human { last: None }),
            Controller::HumanMaster { agent } if agent == crate::protocol::HUMAN_CONTROLLER => {
                Err((
                    ErrorCode::Conflict,
                    "human_master needs a hierarchical agent as controller, not `human`".into(),
                ))
            }
            Controller::HumanMaster { agent } => {
                let skills = agents.skills(agent).map_err(|e| match e {
                    RegistryError::NotHierarchical { .. } => (ErrorCode::Conflict, e.to_string()),
                    _ => (ErrorCode::UnknownAgent, e.to_string()),
                })?;
                let choice = SkillChoice::new();
                let agent = Hierarchical::new(Box::new(HumanMaster(choice.clone())), skills);
                Ok(Self::HumanMaster { agent, choice })
            }
            Controller::Agent { agent } => agents
                .agent(agent)
                .map(Self::Agent)
                .map_err(|e| (ErrorCode::UnknownAgent, e.to_string())),
        }
    }

    /// Whether a human sends the actions.
    pub fn takes_actions(&self) -> bool {
        matches!(self, Self::Human { .. })
    }

    /// Whether a human picks the skills.
    pub fn takes_skills(&self) -> bool {
        matches!(self, Self::HumanMaster { .. })
    }

    /// Prepares for a new episode.
    pub fn reset(&mut self, seed: u64) {
        match self {
            Self::Human { last } => *last = None,
            Self::Agent(p) => p.reset(seed),
            Self::HumanMaster { agent, choice } => {
                choice.set(Skill::ClampDrive);
                agent.reset(seed);
            }
        }
    }

    /// Takes a human's action.
    pub fn set_action(&mut self, action: Action, now: Instant) {
        if let Self::Human { last } = self {
            *last = Some((action, now));
        }
    }

    /// Stops a human's wheels at once, as the dead-man would (joints keep their command).
    pub fn stop_wheels(&mut self) {
        if let Self::Human { last: Some((a, _)) } = self {
            a[..NUM_WHEELS].fill(0.0);
        }
    }

    /// Takes a human master's skill pick.
    pub fn set_skill(&mut self, skill: Skill) {
        if let Self::HumanMaster { choice, .. } = self {
            choice.set(skill);
        }
    }

    /// The command for this control step; a human's goes to zero wheel speed once it is
    /// older than [`DEAD_MAN`] (joints keep the last command).
    pub fn act(&mut self, ctx: &Context, now: Instant) -> Result<Command, PolicyError> {
        match self {
            Self::Human { last } => {
                let mut action = last.map_or([0.0; 12], |(a, _)| a);
                let stale = last.is_none_or(|(_, at)| now.duration_since(at) > DEAD_MAN);
                if stale {
                    action[..NUM_WHEELS].fill(0.0);
                }
                Ok(Command::flat(action))
            }
            Self::Agent(p) => p.act(ctx),
            Self::HumanMaster { agent, .. } => agent.act(ctx),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_sim::env::{Env, EnvConfig};
    use pirate_sim::scenario;

    #[test]
    fn a_human_action_holds_until_released_or_stale() {
        let env = Env::new(scenario::find("straight-2m").unwrap(), EnvConfig::default()).unwrap();
        let obs = vec![0.0; 90];
        let ctx = Context {
            obs: &obs,
            env: &env,
        };
        let mut c = Driver::build(&Controller::Human, Registry::bundled()).unwrap();
        let t0 = Instant::now();
        let action = [0.5; 12];
        c.set_action(action, t0);
        assert_eq!(*c.act(&ctx, t0).unwrap().action(), action);
        let stale = *c.act(&ctx, t0 + DEAD_MAN * 2).unwrap().action();
        assert_eq!(stale[..NUM_WHEELS], [0.0; NUM_WHEELS]);
        assert_eq!(stale[NUM_WHEELS..], action[NUM_WHEELS..]);
        c.set_action(action, t0);
        c.stop_wheels();
        let released = *c.act(&ctx, t0).unwrap().action();
        assert_eq!(released[..NUM_WHEELS], [0.0; NUM_WHEELS]);
        assert_eq!(released[NUM_WHEELS..], action[NUM_WHEELS..]);
    }
}
