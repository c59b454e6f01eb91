//! Small, fast environments for PPO's own tests: a contextual target (one step: act the
//! observed target), a contextual bandit (pick the arm the observation names) and a point
//! mass to steer to a goal over many steps (exercises GAE, truncation and exact resume).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::env::{ActionSpace, EnvStep, TrainEnv};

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

impl TrainEnv for Target {
    fn obs_len(&self) -> usize {
        1
    }
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous { mask: vec![true] }
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.t = self.rng.random_range(-0.8..0.8);
        vec![self.t]
    }
    fn step(&mut self, a: &[f32]) -> EnvStep {
        let reward = -(a[0].clamp(-1.0, 1.0) - self.t).powi(2);
        EnvStep {
            obs: vec![self.t],
            reward,
            terminated: true,
            truncated: false,
            distance_m: 0.0,
            success: reward > -0.01,
        }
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

impl TrainEnv for Bandit {
    fn obs_len(&self) -> usize {
        3
    }
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete(3)
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.arm = (seed % 3) as usize;
        let mut o = vec![0.0; 3];
        o[self.arm] = 1.0;
        o
    }
    fn step(&mut self, a: &[f32]) -> EnvStep {
        let hit = a[0] as usize == self.arm;
        EnvStep {
            obs: vec![0.0; 3],
            reward: f32::from(u8::from(hit)),
            terminated: true,
            truncated: false,
            distance_m: 0.0,
            success: hit,
        }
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

impl TrainEnv for PointMass {
    fn obs_len(&self) -> usize {
        2
    }
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous { mask: vec![true] }
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.p = rng.random_range(-1.0..1.0);
        self.g = rng.random_range(-1.0..1.0);
        self.steps = 0;
        vec![self.p, self.g]
    }
    fn step(&mut self, a: &[f32]) -> EnvStep {
        self.p += 0.1 * a[0].clamp(-1.0, 1.0);
        self.steps += 1;
        EnvStep {
            obs: vec![self.p, self.g],
            reward: -(self.p - self.g).abs(),
            terminated: false,
            truncated: self.steps >= 25,
            distance_m: self.p,
            success: (self.p - self.g).abs() < 0.05,
        }
    }
}
