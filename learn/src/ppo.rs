//! The single-agent PPO trainer: one [`Learner`] and its vectorised environments. One
//! [`Trainer::update`] collects a batch, computes GAE advantages, and runs the SGD passes.

use std::collections::VecDeque;
use std::ops::Range;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::TrainConfig;
use super::env::TrainEnv;
use super::error::{Fallible, LearnError};
use super::held_noise::HeldNoise;
use super::learner::{gae, Acted, Batch, Learner, LossParts};
use super::vec_env::{EpisodeStats, VecEnv};
use serde::{Deserialize, Serialize};

/// The groups of envs that [`Trainer::collect`] pipelines: two halves (one group per env
/// when there are two), or one group of a single env.
pub fn pipeline_groups(n: usize) -> Vec<Range<usize>> {
    let half = n / 2;
    [0..half, half..n]
        .into_iter()
        .filter(|r| !r.is_empty())
        .collect()
}

/// One batch's transitions as [`Trainer::collect`] gathers them, per env.
struct Collecting {
    seqs: Vec<Batch>,
    values: Vec<Vec<f32>>,
    rewards: Vec<Vec<f32>>,
    dones: Vec<Vec<bool>>,
    raw: Vec<Vec<f32>>,
}

impl Collecting {
    fn new(n: usize, t_len: usize) -> Self {
        Self {
            seqs: vec![Batch::default(); n],
            values: vec![Vec::new(); n],
            rewards: vec![Vec::new(); n],
            dones: vec![Vec::new(); n],
            raw: Vec::with_capacity(n * t_len),
        }
    }
}

/// Episodes the learning curve averages over.
pub const CURVE_WINDOW: usize = 20;

/// What one update did, for the learning curve and the progress bar.
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateStats {
    /// Updates done so far (this one included).
    pub update: u64,
    /// Environment steps so far.
    pub steps: u64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// Mean reward of the last [`CURVE_WINDOW`] episodes (NaN before the first ends).
    pub mean_reward: f32,
    /// Mean final distance of those episodes (m).
    pub mean_distance_m: f32,
    /// Their success rate.
    pub success_rate: f32,
    /// The success rate of the last [`CURVE_WINDOW`] stretches lining the robot up for a
    /// climbing bend (NaN before the first ends).
    pub climb_success_rate: f32,
    /// Mean clipped surrogate loss of the last epoch.
    pub policy_loss: f32,
    /// Mean value loss of the last epoch.
    pub value_loss: f32,
    /// Mean entropy of the last epoch.
    pub entropy: f32,
    /// Approximate KL between the old and the new policy (last epoch).
    pub approx_kl: f32,
    /// Fraction of samples whose ratio was clipped (last epoch).
    pub clip_frac: f32,
    /// Environment steps per second of this update (collection and learning).
    pub steps_per_s: f32,
    /// Fraction of this update's wall time spent learning (the rest is collection).
    pub learn_frac: f32,
    /// Mean reward of the recent episodes by term, in `RewardTerms::NAMES` order (NaN
    /// before the first ends).
    pub mean_terms: [f32; 6],
}

/// A PPO learner and its environments.
pub struct Trainer {
    /// The run's configuration.
    pub config: TrainConfig,
    /// The network, its optimiser and observation statistics.
    pub learner: Learner,
    /// The environments.
    pub envs: VecEnv,
    /// Sampling and shuffling RNG.
    pub rng: ChaCha8Rng,
    /// How far it has got.
    pub progress: Progress,
    /// Each env's held exploration noise ([`crate::config::PpoConfig::noise_hold`] above 1;
    /// empty otherwise).
    pub held: Vec<HeldNoise>,
}

/// How far a run has got: counters, and the recent episodes the learning curve averages.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Environment (control) steps so far.
    pub steps: u64,
    /// Updates so far.
    pub updates: u64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// The last [`CURVE_WINDOW`] finished episodes.
    pub recent: VecDeque<EpisodeStats>,
    /// Whether each of the last [`CURVE_WINDOW`] finished stretches lining the robot up for a
    /// climbing bend succeeded: few enough of the episodes to be counted apart.
    #[serde(default)]
    pub recent_climbs: VecDeque<bool>,
    /// Steps of the earlier curriculum stages the run started from
    /// ([`crate::config::TrainConfig::start_from`]).
    #[serde(default)]
    pub earlier_steps: u64,
}

impl Progress {
    /// Counts a finished episode.
    pub fn episode(&mut self, ep: EpisodeStats) {
        self.episodes += 1;
        if ep.climb_alignment {
            self.recent_climbs.push_back(ep.success);
            if self.recent_climbs.len() > CURVE_WINDOW {
                self.recent_climbs.pop_front();
            }
        }
        self.recent.push_back(ep);
        if self.recent.len() > CURVE_WINDOW {
            self.recent.pop_front();
        }
    }

    /// The stats of the update just counted: the curve window's means, the learner's last
    /// loss parts, and the steps per second since `steps_before` at `started`, of which
    /// `learn_s` seconds were spent learning.
    pub fn stats(
        &self,
        parts: LossParts,
        steps_before: u64,
        started: Instant,
        learn_s: f32,
    ) -> UpdateStats {
        let wall = started.elapsed().as_secs_f32();
        let n = self.recent.len() as f32;
        let mean = |f: &dyn Fn(&EpisodeStats) -> f32| {
            if n == 0.0 {
                f32::NAN
            } else {
                self.recent.iter().map(f).sum::<f32>() / n
            }
        };
        UpdateStats {
            update: self.updates,
            steps: self.steps,
            episodes: self.episodes,
            mean_reward: mean(&|e| e.reward),
            mean_distance_m: mean(&|e| e.distance_m),
            success_rate: mean(&|e| f32::from(u8::from(e.success))),
            climb_success_rate: match self.recent_climbs.len() {
                0 => f32::NAN,
                n => self.recent_climbs.iter().filter(|s| **s).count() as f32 / n as f32,
            },
            policy_loss: parts[0],
            value_loss: parts[1],
            entropy: parts[2],
            approx_kl: parts[3],
            clip_frac: parts[4],
            steps_per_s: (self.steps - steps_before) as f32 / wall,
            learn_frac: learn_s / wall,
            mean_terms: std::array::from_fn(|k| mean(&|e| e.terms.values()[k])),
        }
    }
}

impl Trainer {
    /// A fresh learner over `envs` (all with the same observation length and action space);
    /// `depth` is the depth image size for a visual network.
    pub fn new(
        config: TrainConfig,
        envs: Vec<Box<dyn TrainEnv>>,
        depth: Option<(usize, usize)>,
    ) -> Fallible<Self> {
        let learner = Self::learner_for(&config, &envs, depth)?;
        Ok(Self::with_learner(config, learner, envs))
    }

    /// A fresh learner for `config` over `envs` (their observation length and action space).
    pub fn learner_for(
        config: &TrainConfig,
        envs: &[Box<dyn TrainEnv>],
        depth: Option<(usize, usize)>,
    ) -> Fallible<Learner> {
        config.validate()?;
        let first = envs.first().ok_or(LearnError::NoEnvironments)?;
        let (obs_len, space) = (first.observation_len(), first.action_space());
        Learner::new(obs_len, depth, space, &config.net, &config.ppo, config.seed)
    }

    /// A trainer that goes on from `learner` (a warm start) over `envs`.
    pub fn with_learner(
        config: TrainConfig,
        learner: Learner,
        envs: Vec<Box<dyn TrainEnv>>,
    ) -> Self {
        let envs = VecEnv::new(envs, config.seed, config.env.seed_offset);
        let held = if config.ppo.noise_hold > 1 {
            vec![HeldNoise::default(); envs.len()]
        } else {
            Vec::new()
        };
        Self {
            rng: ChaCha8Rng::seed_from_u64(config.seed ^ 0x7070_6f00),
            learner,
            envs,
            progress: Progress::default(),
            held,
            config,
        }
    }

    /// Collects `ceil(train_batch / n)` steps from each of the `n` envs. The envs are stepped
    /// in [`pipeline_groups`] groups: while one group's workers step, the main thread samples
    /// the next group's actions, so inference overlaps the env steps. Actions are drawn from
    /// the run's RNG in env order at every step whatever the grouping, so a seed gives one
    /// run.
    fn collect(&mut self) -> Fallible<Batch> {
        let n = self.envs.len();
        let t_len = self.config.ppo.train_batch.div_ceil(n);
        let (gamma, lambda) = (self.config.ppo.gamma, self.config.ppo.gae_lambda);
        let groups = pipeline_groups(n);
        let mut c = Collecting::new(n, t_len);
        let mut pending: Option<(Range<usize>, Acted, Vec<Vec<f32>>)> = None;
        for _ in 0..t_len {
            for range in &groups {
                if let Some(p) = pending.take_if(|p| p.0 == *range) {
                    self.record(&mut c, p, gamma)?;
                }
                let current = self.envs.obs()[range.clone()].to_vec();
                let acted = self.act(range.clone(), &current)?;
                self.envs.send(range.start, acted.actions.clone());
                if let Some(p) = pending.take() {
                    self.record(&mut c, p, gamma)?;
                }
                pending = Some((range.clone(), acted, current));
            }
        }
        if let Some(p) = pending.take() {
            self.record(&mut c, p, gamma)?;
        }
        let last_v = self.learner.values(self.envs.obs())?;
        let mut batch = Batch::default();
        for (k, mut seq) in c.seqs.into_iter().enumerate() {
            (seq.adv, seq.ret) = gae(
                &c.rewards[k],
                &c.values[k],
                &c.dones[k],
                last_v[k],
                gamma,
                lambda,
            );
            batch.extend(seq);
        }
        self.learner.norm.update(&c.raw);
        Ok(batch)
    }

    /// Samples the actions of the envs in `range` on their observations `current`, with the
    /// envs' held noise if the run holds it.
    fn act(&mut self, range: Range<usize>, current: &[Vec<f32>]) -> Fallible<Acted> {
        if self.held.is_empty() {
            return self.learner.act(&mut self.rng, current);
        }
        let (width, hold) = (self.learner.net.space.width(), self.config.ppo.noise_hold);
        let z: Vec<Vec<f32>> = self.held[range]
            .iter_mut()
            .map(|h| h.next(&mut self.rng, width, hold))
            .collect();
        self.learner.act_with(&mut self.rng, current, Some(&z))
    }

    /// Waits for the steps of the envs in `range` that acted as `acted` on `current`, and
    /// adds the transitions to `c`.
    fn record(
        &mut self,
        c: &mut Collecting,
        (range, acted, current): (Range<usize>, Acted, Vec<Vec<f32>>),
        gamma: f32,
    ) -> Fallible<()> {
        let width = self.learner.net.obs_len;
        let stepped = self.envs.receive(range.clone());
        for (j, (k, s)) in range.zip(stepped).enumerate() {
            let seq = &mut c.seqs[k];
            seq.obs
                .extend_from_slice(&acted.obs[j * width..(j + 1) * width]);
            seq.actions.extend_from_slice(&acted.actions[j]);
            seq.logp.push(acted.logp[j]);
            c.values[k].push(acted.values[j]);
            let mut r = s.reward;
            if let Some(last) = &s.truncated_obs {
                r += gamma * self.learner.values(std::slice::from_ref(last))?[0];
            }
            c.rewards[k].push(r);
            c.dones[k].push(s.episode.is_some());
            if let Some(ep) = s.episode {
                if let Some(h) = self.held.get_mut(k) {
                    h.end_episode();
                }
                self.progress.episode(ep);
            }
            self.progress.steps += 1;
        }
        c.raw.extend(current);
        Ok(())
    }

    /// One PPO iteration: collect a batch, then `epochs` passes of minibatch SGD.
    pub fn update(&mut self) -> Fallible<UpdateStats> {
        let started = Instant::now();
        let steps_before = self.progress.steps;
        let batch = self.collect()?;
        let at = self.progress.updates + 1;
        let learning = Instant::now();
        let parts = self.learner.learn(&mut self.rng, &batch, at)?;
        let learn_s = learning.elapsed().as_secs_f32();
        self.progress.updates = at;
        Ok(self.progress.stats(parts, steps_before, started, learn_s))
    }

    /// Whether the run has reached `total_steps`.
    pub fn finished(&self) -> bool {
        self.progress.steps >= self.config.total_steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toy::{Bandit, PointMass, Target};
    use candle_core::{Device, Tensor};

    fn config(extra: &str) -> TrainConfig {
        TrainConfig::from_toml(&format!(
            r#"
name = "toy"
regime = "srl"
seed = 3
total_steps = 100000
num_envs = 2
[env]
scenarios = ["none"]
state_set = "kinematic"
[net]
trunk = 32
branch = [32]
{extra}
"#
        ))
        .unwrap()
    }

    fn trainer(c: TrainConfig, make: fn() -> Box<dyn TrainEnv>) -> Trainer {
        let envs = (0..c.num_envs).map(|_| make()).collect();
        Trainer::new(c, envs, None).unwrap()
    }

    fn mean_action(t: &Trainer, obs: &[f32]) -> Vec<f32> {
        let mut x = Vec::new();
        t.learner.norm.apply(obs, &mut x);
        let x = Tensor::from_vec(x, (1, obs.len()), &Device::Cpu).unwrap();
        t.learner
            .net
            .forward(&x)
            .unwrap()
            .0
            .flatten_all()
            .unwrap()
            .to_vec1()
            .unwrap()
    }

    #[test]
    fn climb_alignments_are_counted_apart_over_their_own_window() {
        let episode = |climb: bool, success: bool| EpisodeStats {
            reward: 0.0,
            steps: 1,
            distance_m: 0.0,
            success,
            terms: Default::default(),
            climb_alignment: climb,
        };
        let mut p = Progress::default();
        let stats = |p: &Progress| p.stats([0.0; 5], 0, Instant::now(), 0.0);
        p.episode(episode(false, true));
        assert!(stats(&p).climb_success_rate.is_nan(), "none yet");
        p.episode(episode(true, false));
        p.episode(episode(true, true));
        for _ in 0..CURVE_WINDOW {
            p.episode(episode(false, true));
        }
        let s = stats(&p);
        assert_eq!(
            s.success_rate, 1.0,
            "the level turns fill the common window"
        );
        assert_eq!(s.climb_success_rate, 0.5, "the climbs keep theirs");
        for _ in 0..CURVE_WINDOW {
            p.episode(episode(true, true));
        }
        assert_eq!(stats(&p).climb_success_rate, 1.0);
        assert_eq!(p.recent_climbs.len(), CURVE_WINDOW);
    }

    #[test]
    fn learns_to_act_the_observed_target() {
        let c = config(
            "[ppo]\nlr = 3e-3\ntrain_batch = 256\nminibatch = 64\nepochs = 4\ninit_log_std = -0.7",
        );
        let mut t = trainer(c, || Box::new(Target::new()));
        let first = t.update().unwrap().mean_reward;
        let mut last = first;
        for _ in 0..40 {
            last = t.update().unwrap().mean_reward;
        }
        for target in [-0.6f32, 0.0, 0.5] {
            let a = mean_action(&t, &[target])[0];
            assert!(
                (a - target).abs() < 0.15,
                "mean action {a} for target {target}"
            );
        }
        assert!(last > first + 0.05, "reward {first} → {last}");
    }

    #[test]
    fn learns_which_arm_to_pull() {
        let c = config("[ppo]\nlr = 3e-3\ntrain_batch = 256\nminibatch = 64\nepochs = 4");
        let mut t = trainer(c, || Box::new(Bandit::new()));
        for _ in 0..25 {
            t.update().unwrap();
        }
        for arm in 0..3 {
            let mut obs = vec![0.0; 3];
            obs[arm] = 1.0;
            let logits = mean_action(&t, &obs);
            let best = (0..3)
                .max_by(|a, b| logits[*a].total_cmp(&logits[*b]))
                .unwrap();
            assert_eq!(best, arm, "logits {logits:?}");
        }
        assert!(t.update().unwrap().success_rate > 0.8);
    }

    #[test]
    fn steers_a_point_mass_to_its_goal() {
        let c = config("[ppo]\nlr = 3e-3\ntrain_batch = 500\nminibatch = 100\nepochs = 4\ngamma = 0.95\ngae_lambda = 0.95");
        let mut t = trainer(c, || Box::new(PointMass::new()));
        let first = t.update().unwrap().mean_reward;
        let mut last = first;
        for _ in 0..30 {
            last = t.update().unwrap().mean_reward;
        }
        assert!(last > first + 2.0, "episode reward {first} → {last}");
        // Far below the goal it pushes up, far above it pushes down.
        assert!(mean_action(&t, &[-0.8, 0.6])[0] > 0.3);
        assert!(mean_action(&t, &[0.8, -0.6])[0] < -0.3);
    }

    #[test]
    fn pipelined_groups_cover_every_env_once() {
        assert_eq!(pipeline_groups(1), vec![0..1]);
        assert_eq!(pipeline_groups(2), vec![0..1, 1..2]);
        assert_eq!(pipeline_groups(5), vec![0..2, 2..5]);
    }

    /// The pipelined collection (three envs: groups of one and two) gives one run per seed.
    #[test]
    fn the_same_seed_gives_the_same_run() {
        let run = || {
            let mut c = config("[ppo]\nlr = 1e-3\ntrain_batch = 60\nminibatch = 20\nepochs = 2");
            c.num_envs = 3;
            let mut t = trainer(c, || Box::new(PointMass::new()));
            let stats: Vec<f32> = (0..3).map(|_| t.update().unwrap().policy_loss).collect();
            let params: Vec<Vec<f32>> = t
                .learner
                .net
                .params
                .vars()
                .values()
                .map(|v| v.as_tensor().flatten_all().unwrap().to_vec1().unwrap())
                .collect();
            (stats, params, t.progress)
        };
        let (a, b) = (run(), run());
        assert_eq!(a.0, b.0);
        assert_eq!(a.1, b.1);
        assert_eq!(a.2, b.2);
        assert_eq!(a.2.steps, 180);
    }

    #[test]
    fn a_resumed_run_makes_the_same_next_update() {
        resumes_exactly("");
    }

    /// Noise held for 7 steps, across 30-step batches and 25-step episodes: the checkpoint
    /// falls inside a held draw.
    #[test]
    fn a_resumed_run_with_held_noise_makes_the_same_next_update() {
        resumes_exactly("noise_hold = 7");
    }

    #[test]
    fn held_noise_repeats_the_draw_and_white_noise_does_not() {
        let act = |extra: &str| {
            let mut t = trainer(
                config(&format!("[ppo]\ntrain_batch = 60\nminibatch = 20\n{extra}")),
                || Box::new(PointMass::new()),
            );
            let obs = vec![vec![0.2, -0.3]];
            let a = t.act(0..1, &obs).unwrap();
            let b = t.act(0..1, &obs).unwrap();
            (a.actions, b.actions, a.logp, b.logp)
        };
        let (a, b, la, lb) = act("noise_hold = 4");
        assert_eq!((a, la), (b, lb), "the same state, the same held draw");
        let (a, b, _, _) = act("");
        assert_ne!(a, b);
        let mut bad = config("");
        bad.ppo.noise_hold = 0;
        assert!(bad.validate().is_err());
        bad.ppo.noise_hold = 3;
        bad.regime = crate::config::Regime::Master;
        let err = bad.validate().unwrap_err().to_string();
        assert!(err.contains("noise_hold"), "{err}");
    }

    fn resumes_exactly(extra: &str) {
        let dir = pirate_policies::onnx::testing::TempDir::new("ppo-resume");
        let c = config(&format!(
            "[ppo]\nlr = 1e-3\ntrain_batch = 60\nminibatch = 20\nepochs = 2\n{extra}"
        ));
        let mut a = trainer(c.clone(), || Box::new(PointMass::new()));
        for _ in 0..3 {
            a.update().unwrap();
        }
        // 25-step episodes and 30-step batches: the envs are mid-episode here.
        assert!(a.envs.state().iter().any(|s| !s.actions.is_empty()));
        crate::checkpoint::save(&a, 1.5, dir.path()).unwrap();
        let next_a = a.update().unwrap();
        let mut b = trainer(c.clone(), || Box::new(PointMass::new()));
        assert_eq!(crate::checkpoint::load(&mut b, dir.path()).unwrap(), 1.5);
        let next_b = b.update().unwrap();
        let (pa, pb) = (
            a.learner.net.params.tensors(),
            b.learner.net.params.tensors(),
        );
        for (name, ta) in &pa {
            let (va, vb): (Vec<f32>, Vec<f32>) = (
                ta.flatten_all().unwrap().to_vec1().unwrap(),
                pb[name].flatten_all().unwrap().to_vec1().unwrap(),
            );
            assert_eq!(va, vb, "parameter {name} differs after resume");
        }
        assert_eq!(next_a.policy_loss, next_b.policy_loss);
        assert_eq!(a.progress, b.progress);
        // A checkpoint of another configuration is refused.
        let mut other = c;
        other.seed = 4;
        let mut d = trainer(other, || Box::new(PointMass::new()));
        let err = crate::checkpoint::load(&mut d, dir.path()).unwrap_err();
        assert!(
            matches!(err, LearnError::CheckpointMismatch { .. }),
            "{err}"
        );
        assert!(err.to_string().contains("another configuration"), "{err}");
    }
}
