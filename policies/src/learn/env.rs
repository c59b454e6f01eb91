//! What PPO trains on: a small Gymnasium-like trait, and its two pipe implementations — the
//! robot under a flat policy or one skill ([`PipeEnv`]), and a master's decision process over
//! frozen skills ([`MasterEnv`]).

use pirate_sim::env::{Action, EndReason, Env, EnvConfig, Info};
use pirate_sim::robot::DEFAULT_MODES;
use pirate_sim::scenario::{self, Scenario};

use crate::executor::{Master, SkillSet, OPTION_STEPS};
use crate::policy::{Context, Policy};
use crate::skill::Skill;

/// The action space of a trained policy.
#[derive(Clone, Debug, PartialEq)]
pub enum ActionSpace {
    /// Real actions; `mask[i]` is false for components the env ignores (left out of the
    /// log-probability and the entropy).
    Continuous {
        /// Which components act.
        mask: Vec<bool>,
    },
    /// One of `n` choices, passed to `step` as a single value `k as f32`.
    Discrete(usize),
}

impl ActionSpace {
    /// Width of the policy head: action dimensions or choices.
    pub fn width(&self) -> usize {
        match self {
            Self::Continuous { mask } => mask.len(),
            Self::Discrete(n) => *n,
        }
    }
}

/// The result of one step of a [`TrainEnv`].
#[derive(Clone, Debug)]
pub struct EnvStep {
    /// Observation after the step.
    pub obs: Vec<f32>,
    /// Reward of the step.
    pub reward: f32,
    /// The episode ended for good (goal or failure): no bootstrapping.
    pub terminated: bool,
    /// The episode was cut by a step limit: the value of `obs` is bootstrapped.
    pub truncated: bool,
    /// Distance along the pipe from its entry (m), for the learning curves.
    pub distance_m: f32,
    /// Whether the goal was reached.
    pub success: bool,
}

/// An environment PPO can train on.
pub trait TrainEnv: Send {
    /// Observation length.
    fn obs_len(&self) -> usize;
    /// The action space.
    fn action_space(&self) -> ActionSpace;
    /// Starts an episode from `seed`; returns the first observation.
    fn reset(&mut self, seed: u64) -> Vec<f32>;
    /// Applies one action (already sampled; continuous values may leave [−1, 1]).
    fn step(&mut self, action: &[f32]) -> EnvStep;

    /// The expert's action for the current state, for behaviour cloning; call it once per
    /// step, before `step` (an expert may keep state). Fails if the env has no expert.
    fn expert_action(&mut self) -> Result<Vec<f32>, String> {
        Err("this environment has no expert".into())
    }
}

/// The pipe environments of a run: one [`Env`] per scenario, the episode seed choosing which.
pub(super) struct Pipes {
    envs: Vec<Env>,
    current: usize,
}

impl Pipes {
    /// The environment of the running episode, to step.
    pub(super) fn env_mut(&mut self) -> &mut Env {
        &mut self.envs[self.current]
    }

    /// One env per scenario under `config`; fails naming a scenario that cannot be built.
    pub(super) fn new(scenarios: &[String], config: &EnvConfig) -> Result<Self, String> {
        let envs = scenarios
            .iter()
            .map(|name| {
                let s: Scenario = scenario::find(name).map_err(|e| e.to_string())?;
                Env::new(s, config.clone()).map_err(|e| format!("scenario `{name}`: {e}"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        if envs.is_empty() {
            return Err("no scenarios to train on".into());
        }
        Ok(Self { envs, current: 0 })
    }

    /// The environment of the running episode.
    pub(super) fn env(&self) -> &Env {
        &self.envs[self.current]
    }

    /// Starts an episode on the env `seed` picks; returns its first observation.
    pub(super) fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.current = (seed % self.envs.len() as u64) as usize;
        self.envs[self.current].reset(seed).0
    }
}

/// Distance from the entry and whether the goal was reached.
pub(super) fn outcome(info: &Info) -> (f32, bool) {
    (info.progress_m, info.end == Some(EndReason::Success))
}

/// One control step of `env` under `skill`'s mask and modes (Table II), or the flat Table I
/// modes without a skill.
pub(super) fn step_as(env: &mut Env, skill: Option<Skill>, action: &Action) -> EnvStep {
    let step = match skill {
        Some(skill) => {
            env.set_control_modes(&skill.modes());
            env.step(&skill.apply_mask(action))
        }
        None => {
            env.set_control_modes(&DEFAULT_MODES);
            env.step(action)
        }
    };
    let (distance_m, success) = outcome(&step.info);
    EnvStep {
        obs: step.obs,
        reward: step.reward,
        terminated: step.terminated,
        truncated: step.truncated,
        distance_m,
        success,
    }
}

/// The skill a discrete action names (its first value, an index into [`Skill::ALL`]).
fn chosen_skill(values: &[f32]) -> Skill {
    let k = values.first().map_or(0, |v| v.clamp(0.0, 2.0) as usize);
    Skill::ALL[k]
}

/// Clamps a sampled action into [−1, 1]; a non-finite value becomes 0.
pub(super) fn to_action(values: &[f32]) -> Action {
    let mut a = [0.0; 12];
    for (a, v) in a.iter_mut().zip(values) {
        *a = if v.is_finite() {
            v.clamp(-1.0, 1.0)
        } else {
            0.0
        };
    }
    a
}

/// An env's expert with the context it judges (the current observation and state), or an
/// error if the env has none.
fn judged<'a, E: ?Sized>(
    expert: &'a mut Option<Box<E>>,
    obs: &'a [f32],
    pipes: &'a Pipes,
) -> Result<(&'a mut E, Context<'a>), String> {
    let expert = expert
        .as_deref_mut()
        .ok_or("this environment has no expert")?;
    Ok((
        expert,
        Context {
            obs,
            env: pipes.env(),
        },
    ))
}

/// The robot under a flat policy (Table I modes) or under one skill (its Table II mask and
/// modes), optionally with an expert that labels each state.
pub struct PipeEnv {
    pipes: Pipes,
    skill: Option<Skill>,
    expert: Option<Box<dyn Policy>>,
    obs: Vec<f32>,
}

impl PipeEnv {
    /// Environments over `scenarios` under `config`; `skill` restricts the actions to a skill's.
    pub fn new(
        scenarios: &[String],
        config: &EnvConfig,
        skill: Option<Skill>,
    ) -> Result<Self, String> {
        Ok(Self {
            pipes: Pipes::new(scenarios, config)?,
            skill,
            expert: None,
            obs: Vec::new(),
        })
    }

    /// The same env with `expert` (run as the env's skill) answering [`TrainEnv::expert_action`].
    pub fn with_expert(mut self, expert: Box<dyn Policy>) -> Self {
        self.expert = Some(expert);
        self
    }
}

impl TrainEnv for PipeEnv {
    fn obs_len(&self) -> usize {
        self.pipes.env().observation_len()
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous {
            mask: self.skill.map_or(vec![true; 12], |s| s.mask().to_vec()),
        }
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.obs = self.pipes.reset(seed);
        if let Some(expert) = &mut self.expert {
            expert.reset(seed);
            expert.activate(&Context {
                obs: &self.obs,
                env: self.pipes.env(),
            });
        }
        self.obs.clone()
    }

    fn step(&mut self, values: &[f32]) -> EnvStep {
        let env = self.pipes.env_mut();
        let step = step_as(env, self.skill, &to_action(values));
        if self.expert.is_some() {
            self.obs.clone_from(&step.obs);
        }
        step
    }

    fn expert_action(&mut self) -> Result<Vec<f32>, String> {
        let (expert, ctx) = judged(&mut self.expert, &self.obs, &self.pipes)?;
        let command = expert.act(&ctx).map_err(|e| format!("expert: {e}"))?;
        Ok(command.action.to_vec())
    }
}

/// A master's decision process: each step picks a skill, which runs up to [`OPTION_STEPS`]
/// control steps (or until it says it is done); the reward is the sum over those steps.
/// Optionally an expert master labels each decision.
pub struct MasterEnv {
    pipes: Pipes,
    skills: SkillSet,
    obs: Vec<f32>,
    expert: Option<Box<dyn Master>>,
}

impl MasterEnv {
    /// Environments over `scenarios` under `config`, with frozen `skills` in [`Skill::ALL`] order.
    pub fn new(scenarios: &[String], config: &EnvConfig, skills: SkillSet) -> Result<Self, String> {
        Ok(Self {
            pipes: Pipes::new(scenarios, config)?,
            skills,
            obs: Vec::new(),
            expert: None,
        })
    }

    /// The same env with `expert` answering [`TrainEnv::expert_action`] with its choice.
    pub fn with_expert(mut self, expert: Box<dyn Master>) -> Self {
        self.expert = Some(expert);
        self
    }
}

impl TrainEnv for MasterEnv {
    fn obs_len(&self) -> usize {
        self.pipes.env().observation_len()
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete(Skill::ALL.len())
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.obs = self.pipes.reset(seed);
        for (k, s) in self.skills.iter_mut().enumerate() {
            s.reset(seed.wrapping_add(k as u64 + 1));
        }
        if let Some(expert) = &mut self.expert {
            expert.reset(seed);
        }
        self.obs.clone()
    }

    fn expert_action(&mut self) -> Result<Vec<f32>, String> {
        let (expert, ctx) = judged(&mut self.expert, &self.obs, &self.pipes)?;
        let skill = expert.choose(&ctx).map_err(|e| format!("expert: {e}"))?;
        Ok(vec![skill.index() as f32])
    }

    fn step(&mut self, values: &[f32]) -> EnvStep {
        let skill = chosen_skill(values);
        let env = self.pipes.env_mut();
        let policy = &mut self.skills[skill.index()];
        policy.activate(&Context {
            obs: &self.obs,
            env,
        });
        let mut reward = 0.0;
        let (mut terminated, mut truncated) = (false, false);
        for n in 0..OPTION_STEPS {
            let ctx = Context {
                obs: &self.obs,
                env,
            };
            if n > 0 && policy.done(&ctx) {
                break;
            }
            let action = policy.act(&ctx).map_or([0.0; 12], |cmd| cmd.action);
            let step = step_as(env, Some(skill), &action);
            reward += step.reward;
            self.obs = step.obs;
            (terminated, truncated) = (step.terminated, step.truncated);
            if terminated || truncated {
                break;
            }
        }
        let (distance_m, success) = outcome(&env.info());
        EnvStep {
            obs: self.obs.clone(),
            reward,
            terminated,
            truncated,
            distance_m,
            success,
        }
    }
}

/// The robot under whichever skill HRL SIMUL's master has chosen: an action is the skill's
/// index followed by its 12 values, and the skill's mask and modes are applied.
pub struct SimulEnv {
    pipes: Pipes,
}

impl SimulEnv {
    /// Environments over `scenarios` under `config`.
    pub fn new(scenarios: &[String], config: &EnvConfig) -> Result<Self, String> {
        Ok(Self {
            pipes: Pipes::new(scenarios, config)?,
        })
    }
}

impl TrainEnv for SimulEnv {
    fn obs_len(&self) -> usize {
        self.pipes.env().observation_len()
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous {
            mask: vec![true; 13],
        }
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.pipes.reset(seed)
    }

    fn step(&mut self, values: &[f32]) -> EnvStep {
        let skill = chosen_skill(values);
        let env = self.pipes.env_mut();
        step_as(
            env,
            Some(skill),
            &to_action(values.get(1..).unwrap_or_default()),
        )
    }
}
