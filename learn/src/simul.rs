//! HRL SIMUL: the master and the three skills learn at the same time in the same environment
//! (the paper's simultaneous optimisation). The master picks a skill at each decision point;
//! that skill's learner acts for up to [`OPTION_STEPS`] control steps. Each skill learns from
//! its own steps (a segment ends with its option, bootstrapped from its value), the master
//! from its decisions (reward: the sum over the option).

use std::path::Path;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::checkpoint::{self, Tensors};
use super::config::TrainConfig;
use super::env::{ActionSpace, SimulEnv, TrainEnv};
use super::error::Fallible;
use super::hold;
use super::learner::{gae, Batch, Learner, LossParts};
use super::normalizer::Normalizer;
use super::ppo::{Progress, UpdateStats};
use super::vec_env::{SlotState, VecEnv};
use pirate_policies::executor::OPTION_STEPS;
use pirate_policies::skill::Skill;
use pirate_sim::robot::RobotParams;

/// A master decision whose option is still running in one env.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OpenOption {
    /// The chosen skill's index.
    pub skill: usize,
    /// Control steps the option has run.
    pub steps: u32,
    /// The master's normalised observation at the decision.
    pub obs: Vec<f32>,
    /// The raw observation at the decision (for the master's statistics).
    pub raw: Vec<f32>,
    /// Log-probability of the choice.
    pub logp: f32,
    /// The master's value at the decision.
    pub value: f32,
    /// Reward summed over the option so far.
    pub reward: f32,
}

/// One env's closed master decisions, waiting for the master's next update.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct MasterSeq {
    obs: Vec<f32>,
    raw: Vec<Vec<f32>>,
    actions: Vec<f32>,
    logp: Vec<f32>,
    values: Vec<f32>,
    rewards: Vec<f32>,
    done: Vec<bool>,
}

/// One env's steps of one skill in the current batch.
#[derive(Clone, Default)]
struct SkillSeq {
    batch: Batch,
    values: Vec<f32>,
    rewards: Vec<f32>,
    done: Vec<bool>,
}

/// The four learners of HRL SIMUL and their environments.
pub struct SimulTrainer {
    /// The run's configuration.
    pub config: TrainConfig,
    /// The master: categorical over [`Skill::ALL`].
    pub master: Learner,
    /// The skills, in [`Skill::ALL`] order.
    pub skills: Vec<Learner>,
    /// The environments.
    pub envs: VecEnv,
    /// Sampling and shuffling RNG.
    pub rng: ChaCha8Rng,
    /// How far it has got (an update is one batch).
    pub progress: Progress,
    options: Vec<Option<OpenOption>>,
    master_seqs: Vec<MasterSeq>,
}

fn skill_space(s: Skill) -> ActionSpace {
    ActionSpace::Continuous {
        mask: s.mask().to_vec(),
    }
}

impl SimulTrainer {
    /// Fresh learners over `config.num_envs` [`SimulEnv`]s.
    pub fn new(
        config: TrainConfig,
        env: &pirate_sim::env::EnvConfig,
        depth: Option<(usize, usize)>,
    ) -> Fallible<Self> {
        config.validate()?;
        let envs = (0..config.num_envs)
            .map(|_| {
                SimulEnv::new(&config.env.scenarios, env).map(|e| Box::new(e) as Box<dyn TrainEnv>)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let obs_len = envs[0].observation_len();
        let master = Learner::new(
            obs_len,
            depth,
            ActionSpace::Discrete(Skill::ALL.len()),
            &config.net,
            &config.ppo,
            config.seed,
        )?;
        let skills = Skill::ALL
            .iter()
            .map(|s| {
                Learner::new(
                    obs_len,
                    depth,
                    skill_space(*s),
                    &config.net,
                    &config.ppo,
                    config.seed + 1 + s.index() as u64,
                )
            })
            .collect::<Fallible<Vec<_>>>()?;
        let n = config.num_envs;
        Ok(Self {
            envs: VecEnv::new(envs, config.seed, config.env.seed_offset),
            rng: ChaCha8Rng::seed_from_u64(config.seed ^ 0x7369_6d75),
            master,
            skills,
            progress: Progress::default(),
            options: vec![None; n],
            master_seqs: vec![MasterSeq::default(); n],
            config,
        })
    }

    /// Starts each fresh skill at "hold still" under its own Table II modes
    /// ([`hold::start_at`]), for `net.start_holding`; the master keeps its uniform start.
    pub fn start_holding(&mut self, robot: &RobotParams) -> Fallible<()> {
        for (skill, learner) in Skill::ALL.iter().zip(self.skills.iter_mut()) {
            let action = hold::hold_action(&skill.modes(), self.envs.obs(), robot);
            hold::start_at(learner, &action)?;
        }
        Ok(())
    }

    /// Opens an option in every env that needs a decision.
    fn decide(&mut self) -> Fallible<()> {
        let due: Vec<usize> = (0..self.options.len())
            .filter(|k| {
                self.options[*k]
                    .as_ref()
                    .is_none_or(|o| o.steps >= OPTION_STEPS)
            })
            .collect();
        if due.is_empty() {
            return Ok(());
        }
        let rows: Vec<Vec<f32>> = due.iter().map(|k| self.envs.obs()[*k].clone()).collect();
        let acted = self.master.act(&mut self.rng, &rows)?;
        let w = self.master.net.obs_len;
        for (j, k) in due.into_iter().enumerate() {
            self.options[k] = Some(OpenOption {
                skill: acted.actions[j][0] as usize,
                steps: 0,
                obs: acted.obs[j * w..(j + 1) * w].to_vec(),
                raw: rows[j].clone(),
                logp: acted.logp[j],
                value: acted.values[j],
                reward: 0.0,
            });
        }
        Ok(())
    }

    /// Closes env `k`'s option as a master transition.
    fn close_option(&mut self, k: usize, done: bool, bootstrap: Option<&[f32]>) -> Fallible<()> {
        let Some(o) = self.options[k].take() else {
            return Ok(());
        };
        let gamma = self.config.ppo.gamma;
        let extra = match bootstrap {
            Some(obs) => gamma * self.master.values(&[obs.to_vec()])?[0],
            None => 0.0,
        };
        let m = &mut self.master_seqs[k];
        m.obs.extend(o.obs);
        m.raw.push(o.raw);
        m.actions.push(o.skill as f32);
        m.logp.push(o.logp);
        m.values.push(o.value);
        m.rewards.push(o.reward + extra);
        m.done.push(done);
        Ok(())
    }

    /// One batch: `ceil(train_batch / n)` control steps per env; every skill learns from its
    /// steps, the master once it has `master_batch` decisions.
    pub fn update(&mut self) -> Fallible<UpdateStats> {
        let started = Instant::now();
        let steps_before = self.progress.steps;
        let n = self.envs.len();
        let t_len = self.config.ppo.train_batch.div_ceil(n);
        let gamma = self.config.ppo.gamma;
        let w = self.master.net.obs_len;
        let mut seqs: Vec<Vec<SkillSeq>> = vec![vec![SkillSeq::default(); n]; 3];
        let mut raw: Vec<Vec<Vec<f32>>> = vec![Vec::new(); 3];
        for _ in 0..t_len {
            self.decide()?;
            let active: Vec<usize> = self
                .options
                .iter()
                .map(|o| o.as_ref().map_or(0, |o| o.skill))
                .collect();
            let mut actions = vec![Vec::new(); n];
            for s in 0..3 {
                let envs: Vec<usize> = (0..n).filter(|k| active[*k] == s).collect();
                if envs.is_empty() {
                    continue;
                }
                let rows: Vec<Vec<f32>> =
                    envs.iter().map(|k| self.envs.obs()[*k].clone()).collect();
                let acted = self.skills[s].act(&mut self.rng, &rows)?;
                for (j, k) in envs.iter().enumerate() {
                    let seq = &mut seqs[s][*k];
                    seq.batch
                        .obs
                        .extend_from_slice(&acted.obs[j * w..(j + 1) * w]);
                    seq.batch.actions.extend_from_slice(&acted.actions[j]);
                    seq.batch.logp.push(acted.logp[j]);
                    seq.values.push(acted.values[j]);
                    let mut a = vec![s as f32];
                    a.extend_from_slice(&acted.actions[j]);
                    actions[*k] = a;
                }
                raw[s].extend(rows);
            }
            let stepped = self.envs.step(actions);
            for (k, st) in stepped.into_iter().enumerate() {
                let s = active[k];
                let o = self.options[k]
                    .as_mut()
                    .expect("every env has an open option");
                o.steps += 1;
                o.reward += st.reward;
                let option_over = o.steps >= OPTION_STEPS;
                let mut r = st.reward;
                let ended = st.episode.is_some();
                if let Some(last) = &st.truncated_obs {
                    r += gamma * self.skills[s].values(std::slice::from_ref(last))?[0];
                } else if option_over && !ended {
                    r += gamma * self.skills[s].values(std::slice::from_ref(&st.obs))?[0];
                }
                let seq = &mut seqs[s][k];
                seq.rewards.push(r);
                seq.done.push(ended || option_over);
                if ended {
                    self.close_option(k, true, st.truncated_obs.as_deref())?;
                } else if option_over {
                    self.close_option(k, false, None)?;
                }
                if let Some(ep) = st.episode {
                    self.progress.episode(ep);
                }
            }
            self.progress.steps += n as u64;
        }
        self.progress.updates += 1;
        let (lambda, at) = (self.config.ppo.gae_lambda, self.progress.updates);
        let learning = Instant::now();
        for s in 0..3 {
            let mut batch = Batch::default();
            for (k, seq) in seqs[s].iter().enumerate() {
                if seq.rewards.is_empty() {
                    continue;
                }
                let open = !seq.done.last().copied().unwrap_or(true);
                let last_v = if open {
                    self.skills[s].values(&[self.envs.obs()[k].clone()])?[0]
                } else {
                    0.0
                };
                let mut b = seq.batch.clone();
                (b.adv, b.ret) = gae(&seq.rewards, &seq.values, &seq.done, last_v, gamma, lambda);
                batch.extend(b);
            }
            self.skills[s].learn(&mut self.rng, &batch, at)?;
            self.skills[s].norm.update(&raw[s]);
        }
        let mut parts: LossParts = [f32::NAN; 5];
        let decisions: usize = self.master_seqs.iter().map(|m| m.rewards.len()).sum();
        if decisions >= self.config.master_batch {
            let mut batch = Batch::default();
            let mut master_raw = Vec::new();
            for (k, m) in std::mem::take(&mut self.master_seqs)
                .into_iter()
                .enumerate()
            {
                if m.rewards.is_empty() {
                    continue;
                }
                let last_v = self.options[k].as_ref().map_or(0.0, |o| o.value);
                let (adv, ret) = gae(&m.rewards, &m.values, &m.done, last_v, gamma, lambda);
                batch.extend(Batch {
                    obs: m.obs,
                    actions: m.actions,
                    logp: m.logp,
                    adv,
                    ret,
                });
                master_raw.extend(m.raw);
            }
            self.master_seqs = vec![MasterSeq::default(); n];
            parts = self.master.learn(&mut self.rng, &batch, at)?;
            self.master.norm.update(&master_raw);
        }
        let learn_s = learning.elapsed().as_secs_f32();
        Ok(self.progress.stats(parts, steps_before, started, learn_s))
    }

    /// Whether the run has reached `total_steps`.
    pub fn finished(&self) -> bool {
        self.progress.steps >= self.config.total_steps
    }

    fn learners(&self) -> Vec<(String, &Learner)> {
        let mut v = vec![("master".to_string(), &self.master)];
        for s in Skill::ALL {
            v.push((s.name().to_string(), &self.skills[s.index()]));
        }
        v
    }
}

/// The non-tensor state of an HRL SIMUL run.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct SimulState {
    config: TrainConfig,
    #[serde(flatten)]
    progress: Progress,
    wall_s: f64,
    rng: ([u8; 32], u128),
    norms: Vec<Normalizer>,
    adam_steps: Vec<u64>,
    envs: Vec<SlotState>,
    options: Vec<Option<OpenOption>>,
    master_seqs: Vec<MasterSeq>,
}

/// Saves an HRL SIMUL run into `dir`.
pub fn save(t: &SimulTrainer, wall_s: f64, dir: &Path) -> Fallible<()> {
    let learners = t.learners();
    let mut tensors = Tensors::new();
    for (name, l) in &learners {
        checkpoint::put_learner(&mut tensors, &format!("{name}."), l);
    }
    let state = SimulState {
        config: t.config.clone(),
        progress: t.progress.clone(),
        wall_s,
        rng: checkpoint::rng_state(&t.rng),
        norms: learners.iter().map(|(_, l)| l.norm.clone()).collect(),
        adam_steps: learners.iter().map(|(_, l)| l.opt.step).collect(),
        envs: t.envs.state(),
        options: t.options.clone(),
        master_seqs: t.master_seqs.clone(),
    };
    checkpoint::write(dir, &tensors, &state)
}

/// Loads the HRL SIMUL checkpoint in `dir` into a fresh trainer of the same configuration;
/// returns the wall time trained so far.
pub fn load(t: &mut SimulTrainer, dir: &Path) -> Fallible<f64> {
    let (state, tensors, path) = checkpoint::read(dir, |s: &SimulState| {
        checkpoint::continues(&t.config, &s.config, dir)
    })?;
    let names: Vec<String> = t.learners().into_iter().map(|(n, _)| n).collect();
    let mut all: Vec<&mut Learner> = vec![&mut t.master];
    all.extend(t.skills.iter_mut());
    for (i, (name, l)) in names.iter().zip(all).enumerate() {
        let prefix = format!("{name}.");
        checkpoint::take_learner(&tensors, &prefix, l, state.adam_steps[i], &path)?;
        l.norm = state.norms[i].clone();
    }
    t.progress = state.progress;
    t.rng = checkpoint::rng_from(state.rng);
    t.options = state.options;
    t.master_seqs = state.master_seqs;
    t.envs.restore(state.envs)?;
    Ok(state.wall_s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env_config;

    fn config() -> TrainConfig {
        TrainConfig::from_toml(
            r#"
name = "simul-test"
regime = "hrl-simul"
seed = 5
total_steps = 100000
num_envs = 2
master_batch = 4
[env]
scenarios = ["straight-2m"]
state_set = "kinematic"
max_steps = 70
[ppo]
lr = 1e-3
train_batch = 80
minibatch = 20
epochs = 2
[net]
trunk = 16
branch = [16]
"#,
        )
        .unwrap()
    }

    fn trainer() -> SimulTrainer {
        let c = config();
        let env = env_config(&c);
        SimulTrainer::new(c, &env, None).unwrap()
    }

    fn params(l: &Learner) -> Vec<f32> {
        l.net
            .params
            .vars()
            .values()
            .flat_map(|v| {
                v.as_tensor()
                    .flatten_all()
                    .unwrap()
                    .to_vec1::<f32>()
                    .unwrap()
            })
            .collect()
    }

    #[test]
    fn all_four_policies_learn_from_one_environment() {
        let mut t = trainer();
        let before: Vec<Vec<f32>> = t.learners().iter().map(|(_, l)| params(l)).collect();
        let first = t.update().unwrap();
        // 40 steps per env: one closed option each (30 steps), two decisions < master_batch 4.
        assert!(first.policy_loss.is_nan(), "the master waits for its batch");
        let second = t.update().unwrap();
        assert!(
            second.policy_loss.is_finite(),
            "the master learned from its decisions"
        );
        assert_eq!(second.episodes, 2, "70-step episodes end at step 70");
        let after: Vec<Vec<f32>> = t.learners().iter().map(|(_, l)| params(l)).collect();
        assert_ne!(before[0], after[0], "the master changed");
        let skills_changed = (1..4).filter(|k| before[*k] != after[*k]).count();
        assert!(skills_changed >= 1, "the skills the master chose learned");
        for (k, name) in ["master", "clamp-drive", "enter-turn", "exit-turn"]
            .iter()
            .enumerate()
        {
            assert_eq!(t.learners()[k].0, *name);
        }
    }

    #[test]
    fn holding_skills_start_at_the_posture_their_modes_hold() {
        let mut t = trainer();
        let robot = env_config(&t.config).robot;
        let bias = |l: &Learner| -> Vec<f32> {
            l.net.params.vars()["pi_out.bias"]
                .as_tensor()
                .to_vec1::<f32>()
                .unwrap()
        };
        assert!(
            bias(&t.skills[0]).iter().all(|b| *b == 0.0),
            "fresh heads start at 0"
        );
        t.start_holding(&robot).unwrap();
        let mut bent = 0;
        for (skill, learner) in Skill::ALL.iter().zip(&t.skills) {
            let hold = hold::hold_action(&skill.modes(), t.envs.obs(), &robot);
            bent += usize::from(hold.iter().any(|a| a.abs() > 0.1));
            assert_eq!(bias(learner), hold, "{skill:?}");
        }
        // Clamp Drive bends its Vs in velocity mode (hold = 0); both turns hold J2 in position.
        assert_eq!(bent, 2, "the turn skills hold the clamped start posture");
    }

    #[test]
    fn a_resumed_simul_run_makes_the_same_next_update() {
        let dir = pirate_policies::onnx::testing::TempDir::new("simul-resume");
        let mut a = trainer();
        a.update().unwrap();
        assert!(
            a.options.iter().all(Option::is_some),
            "options are open mid-batch"
        );
        save(&a, 2.0, dir.path()).unwrap();
        a.update().unwrap();
        let mut b = trainer();
        assert_eq!(load(&mut b, dir.path()).unwrap(), 2.0);
        b.update().unwrap();
        let (pa, pb): (Vec<Vec<f32>>, Vec<Vec<f32>>) = (
            a.learners().iter().map(|(_, l)| params(l)).collect(),
            b.learners().iter().map(|(_, l)| params(l)).collect(),
        );
        assert_eq!(pa, pb);
        assert_eq!(a.progress, b.progress);
    }
}
