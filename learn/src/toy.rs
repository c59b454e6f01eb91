//! Small, fast environments for PPO's own tests: a contextual target (one step: act the
//! observed target), a contextual bandit (pick the arm the observation names) and a point
//! mass to steer to a goal over many steps (exercises GAE, truncation and exact resume).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use pirate_sim::env::{EndReason, Environment, Info, ResetNeeded, Step};

use super::env::{ActionSpace, TrainEnv};

/// One-step episodes: observe a target `t` in [−0.8, 0.8], reward `−(a − t)²`.
pub struct Target {
    rng: ChaCha8Rng,
    t: f32,
}

impl Target {
    /// A target env.
    pub fn new() -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(0),
            t: 0.0,
        }
    }
}

impl TrainEnv for Target {}

impl Environment for Target {
    type Action = [f32];
    fn observation_len(&self) -> usize {
        1
    }
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous { mask: vec![true] }
    }
    fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.t = self.rng.random_range(-0.8..0.8);
        (vec![self.t], Info::default())
    }
    fn step(&mut self, a: &[f32]) -> Result<Step, ResetNeeded> {
        let reward = -(a[0].clamp(-1.0, 1.0) - self.t).powi(2);
        Ok(Step {
            obs: vec![self.t],
            reward,
            terminated: true,
            truncated: false,
            info: outcome(0.0, reward > -0.01),
        })
    }
}

/// One-step episodes: the observation is a one-hot of the rewarded arm among 3.
pub struct Bandit {
    arm: usize,
}

impl Bandit {
    /// A bandit env.
    pub fn new() -> Self {
        Self { arm: 0 }
    }
}

impl TrainEnv for Bandit {}

impl Environment for Bandit {
    type Action = [f32];
    fn observation_len(&self) -> usize {
        3
    }
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete(3)
    }
    fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
        self.arm = (seed % 3) as usize;
        let mut o = vec![0.0; 3];
        o[self.arm] = 1.0;
        (o, Info::default())
    }
    fn step(&mut self, a: &[f32]) -> Result<Step, ResetNeeded> {
        let hit = a[0] as usize == self.arm;
        Ok(Step {
            obs: vec![0.0; 3],
            reward: f32::from(u8::from(hit)),
            terminated: true,
            truncated: false,
            info: outcome(0.0, hit),
        })
    }
}

/// A point on a line moved by `0.1·a` per step towards a goal; reward `−|p − g|`; episodes
/// are cut after 25 steps.
pub struct PointMass {
    p: f32,
    g: f32,
    steps: u32,
}

impl PointMass {
    /// A point-mass env.
    pub fn new() -> Self {
        Self {
            p: 0.0,
            g: 0.0,
            steps: 0,
        }
    }
}

impl TrainEnv for PointMass {}

impl Environment for PointMass {
    type Action = [f32];
    fn observation_len(&self) -> usize {
        2
    }
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous { mask: vec![true] }
    }
    fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.p = rng.random_range(-1.0..1.0);
        self.g = rng.random_range(-1.0..1.0);
        self.steps = 0;
        (vec![self.p, self.g], Info::default())
    }
    fn step(&mut self, a: &[f32]) -> Result<Step, ResetNeeded> {
        self.p += 0.1 * a[0].clamp(-1.0, 1.0);
        self.steps += 1;
        Ok(Step {
            obs: vec![self.p, self.g],
            reward: -(self.p - self.g).abs(),
            terminated: false,
            truncated: self.steps >= 25,
            info: outcome(self.p, (self.p - self.g).abs() < 0.05),
        })
    }
}

/// The diagnostics of a toy step: `distance_m` as progress, success as the end reason.
fn outcome(distance_m: f32, success: bool) -> Info {
    Info {
        progress_m: distance_m,
        end: success.then_some(EndReason::Success),
        ..Info::default()
    }
}
