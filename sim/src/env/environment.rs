//! [`Environment`]: the one environment API (Gymnasium's `reset`/`step`). [`super::Env`]
//! implements it over the robot's [`super::Actuation`]; training, skill and master
//! environments are wrappers that hold an `Env` and implement it over their own actions.

use super::{Info, Step};
use rapier3d::math::Real;

/// What one step of an [`Environment`] takes.
#[derive(Clone, Debug, PartialEq)]
pub enum ActionSpace {
    /// Real values in [−1, 1]; `mask[i]` is false for components the environment ignores.
    Continuous {
        /// Which components act.
        mask: Vec<bool>,
    },
    /// One of `n` choices, passed to `step` as a single value `k as f32`.
    Discrete(usize),
}

impl ActionSpace {
    /// Width of a policy head for this space: action dimensions or choices.
    pub fn width(&self) -> usize {
        match self {
            Self::Continuous { mask } => mask.len(),
            Self::Discrete(n) => *n,
        }
    }
}

/// `step` was called before the first `reset` (Gymnasium's `ResetNeeded`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the environment was stepped before reset(seed): reset it first")]
pub struct ResetNeeded;

/// An environment with Gymnasium semantics: `reset(seed)` starts an episode, `step(action)`
/// advances it by one of its own steps.
pub trait Environment: Send {
    /// What one step takes.
    type Action: ?Sized;

    /// Length of the observation vector.
    fn observation_len(&self) -> usize;

    /// What `step` takes.
    fn action_space(&self) -> ActionSpace;

    /// Starts an episode from `seed`: the first observation and its diagnostics.
    fn reset(&mut self, seed: u64) -> (Vec<Real>, Info);

    /// Applies `action` for one step; an error if no episode was started.
    fn step(&mut self, action: &Self::Action) -> Result<Step, ResetNeeded>;
}
