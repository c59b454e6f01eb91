//! Baseline agents that need no training: a naive clamp-and-drive and uniform random actions.
//! They bound what a learned agent must beat.

use pirate_sim::env::Action;
use pirate_sim::robot::NUM_ACTUATORS;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::policy::{Command, Context, Policy, PolicyError};

/// Closing speed of the bending joints J1, J2, J4, J5 (velocity mode, fraction of top speed).
pub const CLAMP_SPEED: f32 = 0.3;

/// The naive action: all wheels forward at full speed, both Vs closing at [`CLAMP_SPEED`],
/// J3 and J6 held at 0 (position mode).
pub const NAIVE_ACTION: Action = [
    1.0,
    1.0,
    1.0,
    1.0,
    1.0,
    1.0,
    CLAMP_SPEED,
    CLAMP_SPEED,
    0.0,
    CLAMP_SPEED,
    CLAMP_SPEED,
    0.0,
];

/// Clamps both Vs and drives every wheel forward, never turning: it gets through straight
/// pipe and stalls at the first bend.
#[derive(Clone, Copy, Debug, Default)]
pub struct NaiveDrive;

impl Policy for NaiveDrive {
    fn act(&mut self, _ctx: &Context) -> Result<Command, PolicyError> {
        Ok(Command::flat(NAIVE_ACTION))
    }
}

/// Uniform random actions in [−1, 1] in the paper's Table I modes, reproducible per seed.
#[derive(Clone, Debug)]
pub struct RandomPolicy {
    rng: ChaCha8Rng,
}

impl RandomPolicy {
    /// A random policy drawing from `seed` (until the next [`Policy::reset`]).
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl Default for RandomPolicy {
    fn default() -> Self {
        Self::new(0)
    }
}

impl Policy for RandomPolicy {
    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
    }

    fn act(&mut self, _ctx: &Context) -> Result<Command, PolicyError> {
        let action: [f32; NUM_ACTUATORS] =
            std::array::from_fn(|_| self.rng.random_range(-1.0..=1.0));
        Ok(Command::flat(action))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_sim::env::{Env, EnvConfig};
    use pirate_sim::robot::DEFAULT_MODES;
    use pirate_sim::scenario;

    fn actions(policy: &mut dyn Policy, seed: u64, n: usize) -> Vec<Command> {
        let mut env =
            Env::new(scenario::find("straight-2m").unwrap(), EnvConfig::default()).unwrap();
        let (obs, _) = env.reset(seed);
        policy.reset(seed);
        let ctx = Context {
            obs: &obs,
            env: &env,
        };
        (0..n).map(|_| policy.act(&ctx).unwrap()).collect()
    }

    #[test]
    fn naive_drive_clamps_and_drives_in_table_i_modes() {
        let cmds = actions(&mut NaiveDrive, 0, 3);
        for c in cmds {
            assert_eq!(c.actuation.modes, DEFAULT_MODES);
            assert!(c.actuation.action[..6].iter().all(|w| *w == 1.0));
            assert!([6, 7, 9, 10].iter().all(|&j| c.actuation.action[j] > 0.0));
            assert_eq!((c.actuation.action[8], c.actuation.action[11]), (0.0, 0.0));
            assert_eq!(c.skill, None);
        }
    }

    #[test]
    fn random_is_uniform_in_range_and_reproducible_per_seed() {
        let mut p = RandomPolicy::default();
        let a = actions(&mut p, 5, 200);
        let b = actions(&mut p, 5, 200);
        let c = actions(&mut p, 6, 200);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let values: Vec<f32> = a.iter().flat_map(|c| c.actuation.action).collect();
        assert!(values.iter().all(|v| (-1.0..=1.0).contains(v)));
        let mean = values.iter().sum::<f32>() / values.len() as f32;
        assert!(mean.abs() < 0.05, "mean {mean}");
        assert!(values.iter().any(|v| *v > 0.9) && values.iter().any(|v| *v < -0.9));
        assert!(a.iter().all(|c| c.actuation.modes == DEFAULT_MODES));
    }
}
