//! PPO (the paper's Eq. 1: clipped surrogate) with GAE, a value loss, an entropy bonus,
//! advantage normalisation, gradient clipping and observation normalisation. One
//! [`Trainer::update`] collects a batch from the vectorised envs and runs the SGD passes.

use std::collections::VecDeque;
use std::time::Instant;

use candle_core::{Device, Tensor};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::adam::Adam;
use super::config::TrainConfig;
use super::env::{ActionSpace, TrainEnv};
use super::net::ActorCritic;
use super::normalizer::Normalizer;
use super::vec_env::{EpisodeStats, VecEnv};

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
}

/// A PPO learner and its environments.
pub struct Trainer {
    /// The run's configuration.
    pub config: TrainConfig,
    /// The actor-critic.
    pub net: ActorCritic,
    /// Its optimiser.
    pub opt: Adam,
    /// Observation statistics.
    pub norm: Normalizer,
    /// The environments.
    pub envs: VecEnv,
    /// Sampling and shuffling RNG.
    pub rng: ChaCha8Rng,
    /// Environment steps so far.
    pub steps: u64,
    /// Updates so far.
    pub updates: u64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// The last [`CURVE_WINDOW`] finished episodes.
    pub recent: VecDeque<EpisodeStats>,
}

type Fallible<T> = Result<T, String>;

fn ce(e: candle_core::Error) -> String {
    format!("candle: {e}")
}

/// A batch of collected transitions, flattened env-major.
struct Batch {
    obs: Vec<f32>,
    actions: Vec<f32>,
    logp: Vec<f32>,
    adv: Vec<f32>,
    ret: Vec<f32>,
}

impl Trainer {
    /// A fresh learner over `envs` (all with the same observation length and action space);
    /// `depth` is the depth image size for a visual network.
    pub fn new(
        config: TrainConfig,
        envs: Vec<Box<dyn TrainEnv>>,
        depth: Option<(usize, usize)>,
    ) -> Fallible<Self> {
        config.validate()?;
        let first = envs.first().ok_or("no environments")?;
        let (obs_len, space) = (first.obs_len(), first.action_space());
        let net = ActorCritic::new(
            obs_len,
            depth,
            space,
            &config.net,
            config.ppo.init_log_std,
            config.seed,
        )
        .map_err(ce)?;
        let opt = Adam::new(net.params.vars(), config.ppo.lr).map_err(ce)?;
        let envs = VecEnv::new(envs, config.seed, config.env.seed_offset);
        Ok(Self {
            norm: Normalizer::new(obs_len, config.ppo.obs_clip),
            rng: ChaCha8Rng::seed_from_u64(config.seed ^ 0x7070_6f00),
            net,
            opt,
            envs,
            steps: 0,
            updates: 0,
            episodes: 0,
            recent: VecDeque::new(),
            config,
        })
    }

    fn normalised(&self, rows: &[Vec<f32>]) -> Vec<f32> {
        let mut out = Vec::with_capacity(rows.len() * self.net.obs_len);
        for r in rows {
            self.norm.apply(r, &mut out);
        }
        out
    }

    fn tensor(data: Vec<f32>, rows: usize) -> Fallible<Tensor> {
        let cols = data.len() / rows.max(1);
        Tensor::from_vec(data, (rows, cols), &Device::Cpu).map_err(ce)
    }

    /// Values of raw observations.
    fn values(&self, rows: &[Vec<f32>]) -> Fallible<Vec<f32>> {
        let x = Self::tensor(self.normalised(rows), rows.len())?;
        let (_, v) = self.net.forward(&x).map_err(ce)?;
        v.to_vec1().map_err(ce)
    }

    /// Samples one action per row of the head.
    fn sample(&mut self, head: &[Vec<f32>]) -> Fallible<Vec<Vec<f32>>> {
        match &self.net.space {
            ActionSpace::Continuous { .. } => {
                let log_std: Vec<f32> = self
                    .net
                    .log_std
                    .as_ref()
                    .expect("log std")
                    .to_vec1()
                    .map_err(ce)?;
                Ok(head
                    .iter()
                    .map(|mean| {
                        mean.iter()
                            .zip(&log_std)
                            .map(|(m, ls)| {
                                let z: f32 = StandardNormal.sample(&mut self.rng);
                                m + ls.exp() * z
                            })
                            .collect()
                    })
                    .collect())
            }
            ActionSpace::Discrete(_) => Ok(head
                .iter()
                .map(|logits| {
                    let max = logits.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
                    let p: Vec<f32> = logits.iter().map(|l| (l - max).exp()).collect();
                    let u = self.rng.random::<f32>() * p.iter().sum::<f32>();
                    let mut acc = 0.0;
                    let k = p.iter().position(|pk| {
                        acc += pk;
                        u < acc
                    });
                    vec![k.unwrap_or(p.len() - 1) as f32]
                })
                .collect()),
        }
    }

    /// Collects `ceil(train_batch / n)` steps from each of the `n` envs.
    fn collect(&mut self) -> Fallible<Batch> {
        let n = self.envs.len();
        let t_len = self.config.ppo.train_batch.div_ceil(n);
        let (gamma, lambda) = (self.config.ppo.gamma, self.config.ppo.gae_lambda);
        let mut obs = vec![Vec::new(); n];
        let mut actions = vec![Vec::new(); n];
        let mut logp = vec![Vec::new(); n];
        let mut values = vec![Vec::new(); n];
        let mut rewards = vec![Vec::new(); n];
        let mut dones = vec![Vec::new(); n];
        let mut raw = Vec::with_capacity(n * t_len);
        for _ in 0..t_len {
            let current = self.envs.obs().to_vec();
            let x_data = self.normalised(&current);
            let x = Self::tensor(x_data.clone(), n)?;
            let (head, v) = self.net.forward(&x).map_err(ce)?;
            let head_rows: Vec<Vec<f32>> = head.to_vec2().map_err(ce)?;
            let v: Vec<f32> = v.to_vec1().map_err(ce)?;
            let a = self.sample(&head_rows)?;
            let a_t = Self::tensor(a.concat(), n)?;
            let (lp, _) = self.net.log_prob_entropy(&head, &a_t).map_err(ce)?;
            let lp: Vec<f32> = lp.to_vec1().map_err(ce)?;
            let stepped = self.envs.step(a.clone());
            let width = self.net.obs_len;
            for (k, s) in stepped.into_iter().enumerate() {
                obs[k].extend_from_slice(&x_data[k * width..(k + 1) * width]);
                actions[k].extend_from_slice(&a[k]);
                logp[k].push(lp[k]);
                values[k].push(v[k]);
                let mut r = s.reward;
                if let Some(last) = &s.truncated_obs {
                    r += gamma * self.values(std::slice::from_ref(last))?[0];
                }
                rewards[k].push(r);
                dones[k].push(s.episode.is_some());
                if let Some(ep) = s.episode {
                    self.episodes += 1;
                    self.recent.push_back(ep);
                    if self.recent.len() > CURVE_WINDOW {
                        self.recent.pop_front();
                    }
                }
            }
            raw.extend(current);
            self.steps += n as u64;
        }
        let last_v = self.values(self.envs.obs())?;
        let mut adv = vec![Vec::new(); n];
        let mut ret = vec![Vec::new(); n];
        for k in 0..n {
            let mut a = vec![0.0; t_len];
            let mut next_adv = 0.0;
            for t in (0..t_len).rev() {
                let next_v = if dones[k][t] {
                    0.0
                } else if t + 1 < t_len {
                    values[k][t + 1]
                } else {
                    last_v[k]
                };
                let carry = if dones[k][t] { 0.0 } else { next_adv };
                let delta = rewards[k][t] + gamma * next_v - values[k][t];
                next_adv = delta + gamma * lambda * carry;
                a[t] = next_adv;
            }
            ret[k] = a.iter().zip(&values[k]).map(|(a, v)| a + v).collect();
            adv[k] = a;
        }
        self.norm.update(&raw);
        Ok(Batch {
            obs: obs.concat(),
            actions: actions.concat(),
            logp: logp.concat(),
            adv: adv.concat(),
            ret: ret.concat(),
        })
    }

    /// One PPO iteration: collect a batch, then `epochs` passes of minibatch SGD.
    pub fn update(&mut self) -> Fallible<UpdateStats> {
        let started = Instant::now();
        let steps_before = self.steps;
        let batch = self.collect()?;
        let p = self.config.ppo.clone();
        let rows = batch.logp.len();
        let (ow, aw) = (self.net.obs_len, batch.actions.len() / rows);
        let mut order: Vec<usize> = (0..rows).collect();
        let mut last = [0f32; 5];
        for _ in 0..p.epochs {
            order.shuffle(&mut self.rng);
            let mut sums = [0f32; 5];
            let mut count = 0f32;
            for chunk in order.chunks(p.minibatch) {
                let m = chunk.len();
                let pick = |src: &[f32], w: usize| -> Vec<f32> {
                    chunk
                        .iter()
                        .flat_map(|&i| src[i * w..(i + 1) * w].iter().copied())
                        .collect()
                };
                let x = Self::tensor(pick(&batch.obs, ow), m)?;
                let a = Self::tensor(pick(&batch.actions, aw), m)?;
                let old_lp = Tensor::from_vec(pick(&batch.logp, 1), m, &Device::Cpu).map_err(ce)?;
                let mut adv = pick(&batch.adv, 1);
                let mean = adv.iter().sum::<f32>() / m as f32;
                let sd = (adv.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / m as f32).sqrt();
                adv.iter_mut().for_each(|v| *v = (*v - mean) / (sd + 1e-8));
                let adv = Tensor::from_vec(adv, m, &Device::Cpu).map_err(ce)?;
                let ret = Tensor::from_vec(pick(&batch.ret, 1), m, &Device::Cpu).map_err(ce)?;
                let (loss, parts) = self.loss(&x, &a, &old_lp, &adv, &ret).map_err(ce)?;
                if !parts.iter().all(|v| v.is_finite()) {
                    return Err(format!(
                        "training diverged at update {}: the loss is not finite ({parts:?})",
                        self.updates + 1
                    ));
                }
                let grads = loss.backward().map_err(ce)?;
                self.opt.step(&grads, p.max_grad_norm).map_err(ce)?;
                for (s, v) in sums.iter_mut().zip(parts) {
                    *s += v;
                }
                count += 1.0;
            }
            last = sums.map(|s| s / count);
        }
        self.updates += 1;
        let n = self.recent.len() as f32;
        let mean = |f: fn(&EpisodeStats) -> f32| {
            if n == 0.0 {
                f32::NAN
            } else {
                self.recent.iter().map(f).sum::<f32>() / n
            }
        };
        Ok(UpdateStats {
            update: self.updates,
            steps: self.steps,
            episodes: self.episodes,
            mean_reward: mean(|e| e.reward),
            mean_distance_m: mean(|e| e.distance_m),
            success_rate: mean(|e| f32::from(u8::from(e.success))),
            policy_loss: last[0],
            value_loss: last[1],
            entropy: last[2],
            approx_kl: last[3],
            clip_frac: last[4],
            steps_per_s: (self.steps - steps_before) as f32 / started.elapsed().as_secs_f32(),
        })
    }

    /// The PPO loss of a minibatch and its parts: policy loss, value loss, entropy,
    /// approximate KL, clip fraction.
    fn loss(
        &self,
        x: &Tensor,
        a: &Tensor,
        old_lp: &Tensor,
        adv: &Tensor,
        ret: &Tensor,
    ) -> candle_core::Result<(Tensor, [f32; 5])> {
        let p = &self.config.ppo;
        let (head, v) = self.net.forward(x)?;
        let (lp, ent) = self.net.log_prob_entropy(&head, a)?;
        let log_ratio = (&lp - old_lp)?;
        let ratio = log_ratio.exp()?;
        let surr1 = (&ratio * adv)?;
        let surr2 = (ratio.clamp(1.0 - p.clip, 1.0 + p.clip)? * adv)?;
        let policy_loss = surr1.minimum(&surr2)?.mean_all()?.neg()?;
        let value_loss = (&v - ret)?.sqr()?.mean_all()?;
        let entropy = ent.mean_all()?;
        let loss = ((&policy_loss + (&value_loss * p.value_coef as f64)?)?
            - (&entropy * p.entropy as f64)?)?;
        let kl = ((ratio.affine(1.0, -1.0)? - &log_ratio)?).mean_all()?;
        let clipped = ratio
            .affine(1.0, -1.0)?
            .abs()?
            .gt(p.clip as f64)?
            .to_dtype(candle_core::DType::F32)?;
        let parts = [
            policy_loss.to_scalar::<f32>()?,
            value_loss.to_scalar::<f32>()?,
            entropy.to_scalar::<f32>()?,
            kl.to_scalar::<f32>()?,
            clipped.mean_all()?.to_scalar::<f32>()?,
        ];
        Ok((loss, parts))
    }

    /// Whether the run has reached `total_steps`.
    pub fn finished(&self) -> bool {
        self.steps >= self.config.total_steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::toy::{Bandit, PointMass, Target};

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
        t.norm.apply(obs, &mut x);
        let x = Tensor::from_vec(x, (1, obs.len()), &Device::Cpu).unwrap();
        t.net
            .forward(&x)
            .unwrap()
            .0
            .flatten_all()
            .unwrap()
            .to_vec1()
            .unwrap()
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
    fn a_resumed_run_makes_the_same_next_update() {
        let dir = crate::onnx::testing::TempDir::new("ppo-resume");
        let c = config("[ppo]\nlr = 1e-3\ntrain_batch = 60\nminibatch = 20\nepochs = 2");
        let mut a = trainer(c.clone(), || Box::new(PointMass::new()));
        for _ in 0..3 {
            a.update().unwrap();
        }
        // 25-step episodes and 30-step batches: the envs are mid-episode here.
        assert!(a.envs.state().iter().any(|s| !s.actions.is_empty()));
        crate::learn::checkpoint::save(&a, 1.5, dir.path()).unwrap();
        let next_a = a.update().unwrap();
        let mut b = trainer(c.clone(), || Box::new(PointMass::new()));
        assert_eq!(
            crate::learn::checkpoint::load(&mut b, dir.path()).unwrap(),
            1.5
        );
        let next_b = b.update().unwrap();
        let (pa, pb) = (a.net.params.tensors(), b.net.params.tensors());
        for (name, ta) in &pa {
            let (va, vb): (Vec<f32>, Vec<f32>) = (
                ta.flatten_all().unwrap().to_vec1().unwrap(),
                pb[name].flatten_all().unwrap().to_vec1().unwrap(),
            );
            assert_eq!(va, vb, "parameter {name} differs after resume");
        }
        assert_eq!(next_a.policy_loss, next_b.policy_loss);
        assert_eq!((a.steps, a.episodes), (b.steps, b.episodes));
        // A checkpoint of another configuration is refused.
        let mut other = c;
        other.seed = 4;
        let mut d = trainer(other, || Box::new(PointMass::new()));
        let err = crate::learn::checkpoint::load(&mut d, dir.path()).unwrap_err();
        assert!(err.contains("another configuration"), "{err}");
    }
}
