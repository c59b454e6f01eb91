//! The one trait for everything that acts: scripted, learned (ONNX), human, hierarchical.

use pirate_sim::env::{Action, Env};
use pirate_sim::robot::{ControlMode, DEFAULT_MODES, NUM_ACTUATORS};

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

/// One control step's decision: the action, the control mode of each actuator, and the skill
/// that produced it (hierarchical agents only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// 12 values in [−1, 1], in action order.
    pub action: Action,
    /// Control mode per actuator, in action order.
    pub modes: [ControlMode; NUM_ACTUATORS],
    /// The active skill, if the command came from a hierarchical agent.
    pub skill: Option<Skill>,
}

impl Command {
    /// A command in the paper's Table I modes (flat policies).
    pub fn flat(action: Action) -> Self {
        Self {
            action,
            modes: DEFAULT_MODES,
            skill: None,
        }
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
}
