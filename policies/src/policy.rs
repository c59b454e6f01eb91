//! The one trait for everything that acts: scripted, learned (ONNX), human, hierarchical.

use pirate_sim::env::{Action, Actuation, Env};

use crate::skill::Skill;

/// What a policy sees when it acts: the observation and, read-only, the environment.
///
/// Learned policies must use `obs` only; scripted experts may read privileged state through
/// `env` (and document what they read).
#[derive(Clone, Copy)]
pub struct Context<'a> {
    /// The current observation, in the environment's state-set layout.
    pub obs: &'a [f32],
    /// The environment after its last step.
    pub env: &'a Env,
}

/// One control step's decision: what drives the robot ([`Actuation`]: the action and each
/// actuator's mode) and the skill that produced it (skills and hierarchical agents only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// The action and control modes the environment is stepped with.
    pub actuation: Actuation,
    /// The active skill, if the command came from a skill.
    pub skill: Option<Skill>,
}

impl Command {
    /// A command in the paper's Table I modes (flat policies).
    pub fn flat(action: Action) -> Self {
        Self {
            actuation: Actuation::flat(action),
            skill: None,
        }
    }

    /// `skill`'s command for `action`: its Table II mask and modes applied.
    pub fn of_skill(skill: Skill, action: &Action) -> Self {
        Self {
            actuation: skill.command(action),
            skill: Some(skill),
        }
    }

    /// The 12 set-points, in action order.
    pub fn action(&self) -> &Action {
        &self.actuation.action
    }
}

/// Why a policy could not act.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum PolicyError {
    /// The observation does not have the length the policy expects.
    #[error("observation has {got} values, the policy expects {want}")]
    ObservationLength {
        /// Expected length.
        want: usize,
        /// Actual length.
        got: usize,
    },
    /// A model failed to run.
    #[error("model {model}: {message}")]
    Model {
        /// Model name.
        model: String,
        /// What went wrong.
        message: String,
    },
    /// Anything else, with a message naming the problem.
    #[error("{0}")]
    Other(String),
}

/// Anything that acts on the robot, one control step at a time.
pub trait Policy: Send {
    /// Prepares for a new episode (seeded, for stochastic policies).
    fn reset(&mut self, _seed: u64) {}

    /// Called by the hierarchical executor when this policy, as a skill, is chosen.
    fn activate(&mut self, _ctx: &Context) {}

    /// The command for the current step.
    fn act(&mut self, ctx: &Context) -> Result<Command, PolicyError>;

    /// Whether this policy, run as a skill, has reached its own end condition; the
    /// hierarchical executor then hands control back to the master early.
    fn done(&self, _ctx: &Context) -> bool {
        false
    }

    /// What the policy is doing now, for failure reports: the active skill and its phase
    /// (`enter-turn: clamp_front`); `None` for policies without such a state.
    fn activity(&self) -> Option<String> {
        None
    }
}
