//! One PPO learner: an actor-critic, its optimiser and its observation statistics, with the
//! two things PPO does with them — act on a batch of observations (sample, log-probability,
//! value) and learn from a collected batch (the paper's Eq. 1, clipped surrogate, with a value
//! loss and an entropy bonus). The single-agent trainer has one; HRL SIMUL has four.

use candle_core::{Device, Tensor};
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::adam::Adam;
use super::config::{NetConfig, PpoConfig};
use super::env::ActionSpace;
use super::error::{Fallible, LearnError};
use super::net::ActorCritic;
use super::normalizer::Normalizer;

/// A batch of transitions ready to learn from, row by row.
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// Normalised observations (as the policy saw them), `rows × obs_len`.
    pub obs: Vec<f32>,
    /// Sampled actions, `rows × action width` (a choice index for discrete spaces).
    pub actions: Vec<f32>,
    /// Log-probability of each action when sampled.
    pub logp: Vec<f32>,
    /// GAE advantages.
    pub adv: Vec<f32>,
    /// Value targets (advantage + value).
    pub ret: Vec<f32>,
}

impl Batch {
    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.logp.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.logp.is_empty()
    }

    /// Appends another batch.
    pub fn extend(&mut self, other: Batch) {
        self.obs.extend(other.obs);
        self.actions.extend(other.actions);
        self.logp.extend(other.logp);
        self.adv.extend(other.adv);
        self.ret.extend(other.ret);
    }
}

/// GAE(γ, λ) over one env's consecutive transitions: `done[t]` ends an episode (or a segment)
/// after step `t` (a bootstrap value for a cut episode is already folded into its reward);
/// `last_value` is the value of the observation after the last step. Returns advantages and
/// value targets.
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    done: &[bool],
    last_value: f32,
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let n = rewards.len();
    let mut adv = vec![0.0; n];
    let mut next_adv = 0.0;
    for t in (0..n).rev() {
        let next_v = if done[t] {
            0.0
        } else if t + 1 < n {
            values[t + 1]
        } else {
            last_value
        };
        let carry = if done[t] { 0.0 } else { next_adv };
        let delta = rewards[t] + gamma * next_v - values[t];
        next_adv = delta + gamma * lambda * carry;
        adv[t] = next_adv;
    }
    let ret = adv.iter().zip(values).map(|(a, v)| a + v).collect();
    (adv, ret)
}

/// What [`Learner::act`] returns for a batch of observations.
pub struct Acted {
    /// The normalised observations, row-major.
    pub obs: Vec<f32>,
    /// One sampled action per row.
    pub actions: Vec<Vec<f32>>,
    /// Their log-probabilities.
    pub logp: Vec<f32>,
    /// The value of each observation.
    pub values: Vec<f32>,
}

/// Loss parts of the last epoch: policy loss, value loss, entropy, approximate KL, clip fraction.
pub type LossParts = [f32; 5];

/// An actor-critic with its optimiser and observation statistics.
pub struct Learner {
    /// The network.
    pub net: ActorCritic,
    /// Its optimiser.
    pub opt: Adam,
    /// Observation statistics.
    pub norm: Normalizer,
    /// Hyperparameters.
    pub ppo: PpoConfig,
}

impl Learner {
    /// A fresh learner seeded by `seed`.
    pub fn new(
        obs_len: usize,
        depth: Option<(usize, usize)>,
        space: ActionSpace,
        net: &NetConfig,
        ppo: &PpoConfig,
        seed: u64,
    ) -> Fallible<Self> {
        let net = ActorCritic::new(obs_len, depth, space, net, ppo.init_log_std, seed)?;
        let opt = Adam::new(net.params.vars(), ppo.lr)?;
        Ok(Self {
            norm: Normalizer::new(obs_len, ppo.obs_clip),
            net,
            opt,
            ppo: ppo.clone(),
        })
    }

    /// Normalised rows, concatenated.
    pub fn normalised(&self, rows: &[Vec<f32>]) -> Vec<f32> {
        self.norm.apply_rows(rows)
    }

    fn tensor(data: Vec<f32>, rows: usize) -> Fallible<Tensor> {
        let cols = data.len() / rows.max(1);
        Ok(Tensor::from_vec(data, (rows, cols), &Device::Cpu)?)
    }

    /// Values of raw observations.
    pub fn values(&self, rows: &[Vec<f32>]) -> Fallible<Vec<f32>> {
        let x = Self::tensor(self.normalised(rows), rows.len())?;
        let (_, v) = self.net.forward(&x)?;
        Ok(v.to_vec1()?)
    }

    /// The deterministic action for each raw observation: the Gaussian mean, or the most
    /// likely choice of a categorical head.
    pub fn greedy(&self, rows: &[Vec<f32>]) -> Fallible<Vec<Vec<f32>>> {
        let x = Self::tensor(self.normalised(rows), rows.len())?;
        let (head, _) = self.net.forward(&x)?;
        let head: Vec<Vec<f32>> = head.to_vec2()?;
        Ok(match self.net.space {
            ActionSpace::Continuous { .. } => head,
            ActionSpace::Discrete(_) => head
                .iter()
                .map(|logits| {
                    let best = logits
                        .iter()
                        .enumerate()
                        .max_by(|a, b| a.1.total_cmp(b.1))
                        .map_or(0, |(k, _)| k);
                    vec![best as f32]
                })
                .collect(),
        })
    }

    /// Samples an action for each raw observation, with its log-probability and value.
    pub fn act(&self, rng: &mut ChaCha8Rng, rows: &[Vec<f32>]) -> Fallible<Acted> {
        self.act_with(rng, rows, None)
    }

    /// [`Learner::act`], a continuous policy's standard normal draws given per row (`z`,
    /// one value per action component: held noise) instead of drawn from `rng`.
    pub fn act_with(
        &self,
        rng: &mut ChaCha8Rng,
        rows: &[Vec<f32>],
        z: Option<&[Vec<f32>]>,
    ) -> Fallible<Acted> {
        let n = rows.len();
        let obs = self.normalised(rows);
        let x = Self::tensor(obs.clone(), n)?;
        let (head, v) = self.net.forward(&x)?;
        let head_rows: Vec<Vec<f32>> = head.to_vec2()?;
        let (actions, logp) = self.sample(rng, &head_rows, z)?;
        Ok(Acted {
            obs,
            actions,
            logp,
            values: v.to_vec1()?,
        })
    }

    /// One action per head row and its log-probability, computed from the draw itself (the
    /// same density as [`ActorCritic::log_prob_entropy`], without a second pass through
    /// candle): for a Gaussian `a = μ + σz`, `log p = Σ −z²/2 − log σ − ln(2π)/2` over the
    /// unmasked components; for a categorical, the chosen logit's log-softmax. Given `z`
    /// (one row per head row), a Gaussian's draws are taken from it.
    fn sample(
        &self,
        rng: &mut ChaCha8Rng,
        head: &[Vec<f32>],
        held: Option<&[Vec<f32>]>,
    ) -> Fallible<(Vec<Vec<f32>>, Vec<f32>)> {
        let half_ln_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
        match &self.net.space {
            ActionSpace::Continuous { mask } => {
                let log_std: Vec<f32> = self
                    .net
                    .log_std
                    .as_ref()
                    .expect("a continuous net has a log std")
                    .to_vec1()?;
                Ok(head
                    .iter()
                    .enumerate()
                    .map(|(row, mean)| {
                        let mut logp = 0.0;
                        let action = mean
                            .iter()
                            .zip(&log_std)
                            .zip(mask)
                            .enumerate()
                            .map(|(k, ((m, ls), on))| {
                                let z: f32 = match held {
                                    Some(z) => z[row][k],
                                    None => StandardNormal.sample(rng),
                                };
                                if *on {
                                    logp += -0.5 * z * z - ls - half_ln_2pi;
                                }
                                m + ls.exp() * z
                            })
                            .collect();
                        (action, logp)
                    })
                    .unzip())
            }
            ActionSpace::Discrete(_) => Ok(head
                .iter()
                .map(|logits| {
                    let max = logits.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
                    let p: Vec<f32> = logits.iter().map(|l| (l - max).exp()).collect();
                    let total = p.iter().sum::<f32>();
                    let u = rng.random::<f32>() * total;
                    let mut acc = 0.0;
                    let k = p
                        .iter()
                        .position(|pk| {
                            acc += pk;
                            u < acc
                        })
                        .unwrap_or(p.len() - 1);
                    (vec![k as f32], logits[k] - max - total.ln())
                })
                .unzip()),
        }
    }

    /// `epochs` passes of minibatch SGD on `batch`; `at_update` names the update in errors.
    pub fn learn(
        &mut self,
        rng: &mut ChaCha8Rng,
        batch: &Batch,
        at_update: u64,
    ) -> Fallible<LossParts> {
        let rows = batch.len();
        if rows == 0 {
            return Ok([f32::NAN; 5]);
        }
        let p = self.ppo.clone();
        let (ow, aw) = (self.net.obs_len, batch.actions.len() / rows);
        let mut order: Vec<usize> = (0..rows).collect();
        let mut last = [0f32; 5];
        let kl_limit = p.target_kl.map(|k| 1.5 * k);
        let mut stopped = false;
        for _ in 0..p.epochs {
            if stopped {
                break;
            }
            order.shuffle(rng);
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
                let old_lp = Tensor::from_vec(pick(&batch.logp, 1), m, &Device::Cpu)?;
                let mut adv = pick(&batch.adv, 1);
                let mean = adv.iter().sum::<f32>() / m as f32;
                let sd = (adv.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / m as f32).sqrt();
                adv.iter_mut().for_each(|v| *v = (*v - mean) / (sd + 1e-8));
                let adv = Tensor::from_vec(adv, m, &Device::Cpu)?;
                let ret = Tensor::from_vec(pick(&batch.ret, 1), m, &Device::Cpu)?;
                let (loss, parts) = self.loss(&x, &a, &old_lp, &adv, &ret)?;
                if !parts.iter().all(|v| v.is_finite()) {
                    return Err(LearnError::Diverged {
                        update: at_update,
                        losses: parts,
                    });
                }
                if kl_limit.is_some_and(|limit| parts[3] > limit) {
                    // Too far from the collecting policy: this step is not taken.
                    stopped = true;
                    break;
                }
                let grads = loss.backward()?;
                self.opt.step(&grads, p.max_grad_norm)?;
                for (s, v) in sums.iter_mut().zip(parts) {
                    *s += v;
                }
                count += 1.0;
            }
            if count > 0.0 {
                last = sums.map(|s| s / count);
            }
        }
        Ok(last)
    }

    /// The PPO loss of a minibatch and its [`LossParts`].
    fn loss(
        &self,
        x: &Tensor,
        a: &Tensor,
        old_lp: &Tensor,
        adv: &Tensor,
        ret: &Tensor,
    ) -> candle_core::Result<(Tensor, LossParts)> {
        let p = &self.ppo;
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
        let kl = (ratio.affine(1.0, -1.0)? - &log_ratio)?.mean_all()?;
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn learner(space: ActionSpace) -> Learner {
        let net = NetConfig {
            trunk: 16,
            branch: vec![16],
            ..NetConfig::default()
        };
        let ppo = PpoConfig {
            init_log_std: -0.3,
            ..PpoConfig::default()
        };
        Learner::new(4, None, space, &net, &ppo, 9).unwrap()
    }

    /// The log-probability `act` computes from its draw is the one the loss computes.
    #[test]
    fn acting_gives_the_log_probability_of_the_loss() {
        let spaces = [
            ActionSpace::Continuous {
                mask: vec![true, false, true],
            },
            ActionSpace::Discrete(3),
        ];
        for space in spaces {
            let l = learner(space);
            let mut rng = ChaCha8Rng::seed_from_u64(2);
            let rows: Vec<Vec<f32>> = (0..6)
                .map(|i| (0..4).map(|j| (i * 4 + j) as f32 * 0.1 - 1.0).collect())
                .collect();
            let acted = l.act(&mut rng, &rows).unwrap();
            let x = Learner::tensor(acted.obs.clone(), rows.len()).unwrap();
            let a = Learner::tensor(acted.actions.concat(), rows.len()).unwrap();
            let (head, _) = l.net.forward(&x).unwrap();
            let (lp, _) = l.net.log_prob_entropy(&head, &a).unwrap();
            let lp: Vec<f32> = lp.to_vec1().unwrap();
            for (ours, loss) in acted.logp.iter().zip(&lp) {
                assert!((ours - loss).abs() < 1e-4, "{ours} vs {loss}");
            }
        }
    }

    /// A KL target stops the SGD passes early; without one every minibatch of every epoch
    /// takes its Adam step.
    #[test]
    fn a_kl_target_stops_the_epochs_early() {
        let steps = |target_kl: Option<f32>| {
            let mut l = learner(ActionSpace::Discrete(3));
            l.ppo = PpoConfig {
                lr: 0.05,
                epochs: 10,
                minibatch: 8,
                target_kl,
                ..l.ppo.clone()
            };
            l.opt.lr = 0.05;
            let mut rng = ChaCha8Rng::seed_from_u64(4);
            let rows: Vec<Vec<f32>> = (0..32)
                .map(|i| {
                    (0..4)
                        .map(|j| ((i * 7 + j * 3) % 11) as f32 * 0.2 - 1.0)
                        .collect()
                })
                .collect();
            let acted = l.act(&mut rng, &rows).unwrap();
            let adv: Vec<f32> = acted.actions.iter().map(|a| a[0] - 1.0).collect();
            let batch = Batch {
                obs: acted.obs,
                actions: acted.actions.concat(),
                logp: acted.logp,
                ret: adv.clone(),
                adv,
            };
            l.learn(&mut rng, &batch, 1).unwrap();
            l.opt.step
        };
        assert_eq!(steps(None), 40, "10 epochs of 4 minibatches");
        let stopped = steps(Some(1e-4));
        assert!((1..40).contains(&stopped), "{stopped} Adam steps");
    }
}
