//! Behaviour cloning as a warm start, by DAgger: round 0 records the expert driving (with
//! noise on what it executes, so the data covers small mistakes); each later round lets the
//! clone drive by its deterministic action while the expert labels every state it visits.
//! After each round the network is fitted to all labels so far: the policy by the
//! log-likelihood of the expert's actions, the value by the Monte-Carlo return of the driven
//! episodes. PPO then goes on from the fitted network.

use candle_core::{Device, Tensor};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use super::adam::Adam;
use super::config::WarmStartConfig;
use super::env::{ActionSpace, TrainEnv};
use super::error::{Fallible, LearnError};
use super::learner::Learner;
use super::vec_env::episode_seed;

/// What one round of collection and fitting gave.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RoundReport {
    /// Round number (0: the expert drove).
    pub round: u32,
    /// Who drove: `expert` or `clone`.
    pub driver: &'static str,
    /// Labelled steps collected in the round.
    pub steps: usize,
    /// Episodes finished in the round.
    pub episodes: usize,
    /// Of those, episodes that reached the goal.
    pub successes: usize,
    /// Mean distance along the pipe at the end of the finished episodes (m).
    pub mean_distance_m: f32,
    /// Negative log-likelihood of the expert's actions after the fit (last pass).
    pub nll: f32,
    /// Value loss after the fit (last pass).
    pub value_loss: f32,
}

/// Labelled states: raw observations, the expert's actions and the driven returns.
#[derive(Default)]
struct Demos {
    obs: Vec<Vec<f32>>,
    actions: Vec<f32>,
    returns: Vec<f32>,
    episodes: usize,
    successes: usize,
    distance_sum: f32,
}

impl Demos {
    fn extend(&mut self, other: Demos) {
        self.obs.extend(other.obs);
        self.actions.extend(other.actions);
        self.returns.extend(other.returns);
        self.episodes += other.episodes;
        self.successes += other.successes;
        self.distance_sum += other.distance_sum;
    }
}

/// Warm-starts `learner` by DAgger with the experts of `envs` (each must answer
/// [`TrainEnv::expert_action`]); episode seeds derive from `seed` and `offset` (kept apart
/// from the PPO episodes that follow). Episodes run on across rounds, so long tasks are
/// covered to their end. Returns one report per round.
pub fn warm_start(
    learner: &mut Learner,
    envs: &mut [Box<dyn TrainEnv>],
    w: &WarmStartConfig,
    seed: u64,
    offset: u64,
) -> Fallible<Vec<RoundReport>> {
    let per_round = w.steps / u64::from(w.rounds);
    let per_env = (per_round as usize).div_ceil(envs.len());
    let mut opt = Adam::new(learner.net.params.vars(), w.lr)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0b0c_1011);
    let offset = offset ^ 0xda66_e700;
    let mut drivers: Vec<Driver> = envs
        .iter_mut()
        .enumerate()
        .map(|(index, env)| Driver::new(env.as_mut(), seed, offset, index))
        .collect();
    let mut all = Demos::default();
    let mut reports = Vec::new();
    for round in 0..w.rounds {
        let clone = (round > 0).then_some(&*learner);
        let gamma = learner.ppo.gamma;
        let demos = collect(&mut drivers, clone, per_env, w.noise, gamma)?;
        learner.norm.update(&demos.obs);
        let mut report = RoundReport {
            round,
            driver: if round == 0 { "expert" } else { "clone" },
            steps: demos.obs.len(),
            episodes: demos.episodes,
            successes: demos.successes,
            mean_distance_m: demos.distance_sum / demos.episodes.max(1) as f32,
            nll: 0.0,
            value_loss: 0.0,
        };
        all.extend(demos);
        (report.nll, report.value_loss) = fit(learner, &mut opt, &all, w, &mut rng)?;
        tracing::info!(
            "warm start round {}/{} ({} drove): {} labelled steps, {} episodes ({} reached the goal), fitted to NLL {:.3}",
            round + 1,
            w.rounds,
            report.driver,
            report.steps,
            report.episodes,
            report.successes,
            report.nll
        );
        reports.push(report);
    }
    Ok(reports)
}

/// One env with its running episode, its episode count and its noise.
struct Driver<'a> {
    env: &'a mut dyn TrainEnv,
    seed: u64,
    offset: u64,
    index: usize,
    episode: u64,
    obs: Vec<f32>,
    rng: ChaCha8Rng,
}

impl<'a> Driver<'a> {
    fn new(env: &'a mut dyn TrainEnv, seed: u64, offset: u64, index: usize) -> Self {
        let obs = env.reset(episode_seed(seed, offset, index, 0)).0;
        Self {
            env,
            seed,
            offset,
            index,
            episode: 0,
            obs,
            rng: ChaCha8Rng::seed_from_u64(seed ^ offset ^ ((index as u64) << 48)),
        }
    }

    /// `steps` labelled steps: the expert labels each state, the expert (perturbed) or the
    /// clone acts.
    fn drive(
        &mut self,
        clone: Option<&Learner>,
        steps: usize,
        noise: f32,
        gamma: f32,
    ) -> Fallible<Demos> {
        let space = self.env.action_space();
        let mut demos = Demos::default();
        let (mut rewards, mut ends) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
        for _ in 0..steps {
            let target = self.env.expert_action()?;
            let act = match clone {
                Some(l) => l.greedy(std::slice::from_ref(&self.obs))?.remove(0),
                None => perturb(&target, &space, noise, &mut self.rng),
            };
            demos.actions.extend(label(&target, &space)?);
            let step = self.env.step(&act)?;
            demos.obs.push(std::mem::replace(&mut self.obs, step.obs));
            rewards.push(step.reward);
            let end = step.terminated || step.truncated;
            ends.push(end);
            if end {
                demos.episodes += 1;
                demos.successes += usize::from(step.info.succeeded());
                demos.distance_sum += step.info.progress_m;
                self.episode += 1;
                let s = episode_seed(self.seed, self.offset, self.index, self.episode);
                self.obs = self.env.reset(s).0;
            }
        }
        demos.returns = discounted(&rewards, &ends, gamma);
        Ok(demos)
    }
}

/// One round: every env drives `steps` steps in its own thread, merged in env order.
fn collect(
    drivers: &mut [Driver],
    clone: Option<&Learner>,
    steps: usize,
    noise: f32,
    gamma: f32,
) -> Fallible<Demos> {
    let parts: Vec<Fallible<Demos>> = std::thread::scope(|scope| {
        let handles: Vec<_> = drivers
            .iter_mut()
            .map(|d| scope.spawn(move || d.drive(clone, steps, noise, gamma)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or(Err(LearnError::DemonstrationPanicked)))
            .collect()
    });
    let mut demos = Demos::default();
    for part in parts {
        demos.extend(part?);
    }
    Ok(demos)
}

/// The expert's action as a training label: continuous values clamped to [−1, 1], or a
/// choice index checked against the head.
fn label(target: &[f32], space: &ActionSpace) -> Fallible<Vec<f32>> {
    match space {
        ActionSpace::Continuous { mask } if target.len() == mask.len() => {
            Ok(target.iter().map(|v| v.clamp(-1.0, 1.0)).collect())
        }
        ActionSpace::Discrete(n) if target.len() == 1 && (target[0] as usize) < *n => {
            Ok(target.to_vec())
        }
        _ => Err(LearnError::ExpertAction {
            action: target.to_vec(),
            space: space.clone(),
        }),
    }
}

/// What round 0 executes: the expert's action with Gaussian noise, or for a master a random
/// choice with probability `noise`.
fn perturb(target: &[f32], space: &ActionSpace, noise: f32, rng: &mut ChaCha8Rng) -> Vec<f32> {
    match space {
        ActionSpace::Continuous { .. } => {
            let normal = Normal::new(0.0, noise).unwrap_or(Normal::new(0.0, 0.0).expect("σ 0"));
            target.iter().map(|v| v + normal.sample(rng)).collect()
        }
        ActionSpace::Discrete(n) => {
            if rng.random::<f32>() < noise {
                vec![rng.random_range(0..*n) as f32]
            } else {
                target.to_vec()
            }
        }
    }
}

/// Discounted returns of consecutive steps; `ends[t]` ends an episode after step `t`. The
/// unfinished episode at the end is not bootstrapped.
fn discounted(rewards: &[f32], ends: &[bool], gamma: f32) -> Vec<f32> {
    let mut out = vec![0.0; rewards.len()];
    let mut acc = 0.0;
    for t in (0..rewards.len()).rev() {
        if ends[t] {
            acc = 0.0;
        }
        acc = rewards[t] + gamma * acc;
        out[t] = acc;
    }
    out
}

/// `epochs` passes of minibatch Adam on the policy's negative log-likelihood of the labels
/// plus the weighted value loss; returns both (means over the last pass).
fn fit(
    learner: &mut Learner,
    opt: &mut Adam,
    data: &Demos,
    w: &WarmStartConfig,
    rng: &mut ChaCha8Rng,
) -> Fallible<(f32, f32)> {
    let rows = data.obs.len();
    let (ow, aw) = (learner.net.obs_len, data.actions.len() / rows.max(1));
    let x_all = learner.normalised(&data.obs);
    let mut order: Vec<usize> = (0..rows).collect();
    let mut last = (f32::NAN, f32::NAN);
    for _ in 0..w.epochs {
        order.shuffle(rng);
        let (mut nll_sum, mut vl_sum, mut count) = (0.0, 0.0, 0.0);
        for chunk in order.chunks(w.minibatch) {
            let m = chunk.len();
            let pick = |src: &[f32], width: usize| -> Vec<f32> {
                chunk
                    .iter()
                    .flat_map(|&i| src[i * width..(i + 1) * width].iter().copied())
                    .collect()
            };
            let t = |v: Vec<f32>, cols: usize| Tensor::from_vec(v, (m, cols), &Device::Cpu);
            let x = t(pick(&x_all, ow), ow)?;
            let a = t(pick(&data.actions, aw), aw)?;
            let ret = Tensor::from_vec(pick(&data.returns, 1), m, &Device::Cpu)?;
            let (head, v) = learner.net.forward(&x)?;
            let (lp, _) = learner.net.log_prob_entropy(&head, &a)?;
            let nll = lp.mean_all().and_then(|l| l.neg())?;
            let vl = (&v - &ret)
                .and_then(|d| d.sqr())
                .and_then(|d| d.mean_all())?;
            let loss = (&vl * f64::from(learner.ppo.value_coef)).and_then(|v| &nll + v)?;
            let (n, l) = (nll.to_scalar::<f32>()?, vl.to_scalar::<f32>()?);
            if !(n.is_finite() && l.is_finite()) {
                return Err(LearnError::CloningDiverged {
                    nll: n,
                    value_loss: l,
                });
            }
            let grads = loss.backward()?;
            opt.step(&grads, learner.ppo.max_grad_norm)?;
            (nll_sum, vl_sum, count) = (nll_sum + n, vl_sum + l, count + 1.0);
        }
        last = (nll_sum / count, vl_sum / count);
    }
    Ok(last)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{NetConfig, PpoConfig};
    use pirate_sim::env::{Environment, Info, ResetNeeded, Step};

    /// A one-step-at-a-time task whose expert acts `-obs` on the first component and
    /// picks nothing else: the clone must learn the expert's mapping, which no reward shows.
    struct Mirror {
        x: f32,
        rng: ChaCha8Rng,
        t: u32,
    }

    impl Environment for Mirror {
        type Action = [f32];
        fn observation_len(&self) -> usize {
            1
        }
        fn action_space(&self) -> ActionSpace {
            ActionSpace::Continuous {
                mask: vec![true, false],
            }
        }
        fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
            self.rng = ChaCha8Rng::seed_from_u64(seed);
            self.t = 0;
            self.x = self.rng.random_range(-1.0..1.0);
            (vec![self.x], Info::default())
        }
        fn step(&mut self, _action: &[f32]) -> Result<Step, ResetNeeded> {
            self.t += 1;
            self.x = self.rng.random_range(-1.0..1.0);
            Ok(Step {
                obs: vec![self.x],
                reward: 0.0,
                terminated: false,
                truncated: self.t >= 20,
                info: Info::default(),
            })
        }
    }

    impl TrainEnv for Mirror {
        fn expert_action(&mut self) -> Fallible<Vec<f32>> {
            Ok(vec![-0.8 * self.x, 0.0])
        }
    }

    fn mirror() -> Box<dyn TrainEnv> {
        Box::new(Mirror {
            x: 0.0,
            rng: ChaCha8Rng::seed_from_u64(0),
            t: 0,
        })
    }

    #[test]
    fn the_clone_learns_the_experts_mapping() {
        let net = NetConfig {
            trunk: 32,
            branch: vec![32],
            ..NetConfig::default()
        };
        let ppo = PpoConfig::default();
        let space = ActionSpace::Continuous {
            mask: vec![true, false],
        };
        let mut learner = Learner::new(1, None, space, &net, &ppo, 5).unwrap();
        let w = WarmStartConfig {
            expert: "scripted".into(),
            steps: 2000,
            rounds: 2,
            noise: 0.1,
            epochs: 20,
            lr: 3e-3,
            minibatch: 64,
        };
        let mut envs = vec![mirror(), mirror()];
        let reports = warm_start(&mut learner, &mut envs, &w, 1, 0).unwrap();
        assert_eq!(reports.len(), 2);
        assert_eq!(reports[0].driver, "expert");
        assert_eq!(reports[1].steps, 1000);
        assert!(reports[0].episodes >= 40, "{reports:?}");
        for x in [-0.7f32, 0.0, 0.6] {
            let a = learner.greedy(&[vec![x]]).unwrap()[0][0];
            assert!((a + 0.8 * x).abs() < 0.1, "clone acts {a} at {x}");
        }
        assert!(reports[1].nll < reports[0].nll || reports[1].nll < 0.0);
    }

    #[test]
    fn an_env_without_an_expert_is_named() {
        let mut learner = Learner::new(
            3,
            None,
            ActionSpace::Continuous {
                mask: vec![true; 1],
            },
            &NetConfig::default(),
            &PpoConfig::default(),
            1,
        )
        .unwrap();
        let w = WarmStartConfig {
            expert: "scripted".into(),
            steps: 10,
            rounds: 1,
            noise: 0.0,
            epochs: 1,
            lr: 1e-3,
            minibatch: 8,
        };
        let mut envs: Vec<Box<dyn TrainEnv>> = vec![Box::new(crate::toy::Target::new())];
        let err = warm_start(&mut learner, &mut envs, &w, 1, 0).unwrap_err();
        assert!(matches!(err, LearnError::NoExpert), "{err}");
        assert!(err.to_string().contains("no expert"), "{err}");
    }

    #[test]
    fn returns_restart_at_episode_ends() {
        let r = discounted(&[1.0, 1.0, 1.0], &[false, true, false], 0.5);
        assert_eq!(r, vec![1.5, 1.0, 1.0]);
    }
}
