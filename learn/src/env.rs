//! What PPO trains on: [`TrainEnv`], the one environment API ([`Environment`]) stepped with
//! sampled values, and its pipe wrappers — the robot under a flat policy or one skill
//! ([`PipeEnv`]), a master's decision process over frozen skills ([`MasterEnv`]) and HRL
//! SIMUL's skill-and-actions env ([`SimulEnv`]). Each holds `sim::Env`s and steps them with
//! an [`Actuation`]; none is a second environment type.

use pirate_sim::env::{
    Action, Actuation, EndReason, Env, EnvConfig, Environment, Info, ResetNeeded, RewardTerms, Step,
};
use pirate_sim::scenario::{self, Scenario};

use pirate_policies::executor::{Master, SkillSet, OPTION_STEPS};
use pirate_policies::policy::{Context, Policy};
use pirate_policies::skill::Skill;

use super::error::{Fallible, LearnError};

pub use pirate_sim::env::ActionSpace;

/// An environment PPO can train on: an [`Environment`] over sampled values (continuous values
/// may leave [−1, 1]; a discrete choice is one value `k as f32`), with an optional expert.
pub trait TrainEnv: Environment<Action = [f32]> {
    /// The expert's action for the current state, for behaviour cloning; call it once per
    /// step, before `step` (an expert may keep state). Fails if the env has no expert.
    fn expert_action(&mut self) -> Fallible<Vec<f32>> {
        Err(LearnError::NoExpert)
    }

    /// How many episodes in a row start from one task (one reset's network and host run);
    /// 1, the default, gives each episode its own task.
    fn episodes_per_task(&self) -> u64 {
        1
    }

    /// Starts episode `part` (0-based, below [`TrainEnv::episodes_per_task`]) of the task
    /// `seed`; the same `(seed, part)` always gives the same episode start.
    fn reset_part(&mut self, seed: u64, part: u64) -> (Vec<f32>, Info) {
        debug_assert!(part < self.episodes_per_task());
        self.reset(seed)
    }

    /// Whether the running (or just ended) episode is a stretch lining the robot up for a
    /// climbing bend, which the learning curve counts apart; false, the default, elsewhere.
    fn lines_up_for_climb(&self) -> bool {
        false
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
    pub(super) fn new(scenarios: &[String], config: &EnvConfig) -> Fallible<Self> {
        let envs = scenarios
            .iter()
            .map(|name| {
                let s: Scenario = scenario::find(name)?;
                Env::new(s, config.clone()).map_err(|message| LearnError::Env {
                    scenario: name.clone(),
                    message: message.to_string(),
                })
            })
            .collect::<Fallible<Vec<_>>>()?;
        if envs.is_empty() {
            return Err(LearnError::NoEnvironments);
        }
        Ok(Self { envs, current: 0 })
    }

    /// The environment of the running episode.
    pub(super) fn env(&self) -> &Env {
        &self.envs[self.current]
    }

    /// Starts an episode on the env `seed` picks; returns its first observation.
    pub(super) fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
        self.current = (seed % self.envs.len() as u64) as usize;
        self.envs[self.current].reset(seed)
    }
}

/// One control step of `env` under `skill`'s mask and modes (Table II), or the flat Table I
/// modes without a skill.
pub(super) fn step_as(
    env: &mut Env,
    skill: Option<Skill>,
    action: &Action,
) -> Result<Step, ResetNeeded> {
    let actuation = skill.map_or_else(|| Actuation::flat(*action), |s| s.command(action));
    env.step(&actuation)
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
) -> Fallible<(&'a mut E, Context<'a>)> {
    let expert = expert.as_deref_mut().ok_or(LearnError::NoExpert)?;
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
    pub fn new(scenarios: &[String], config: &EnvConfig, skill: Option<Skill>) -> Fallible<Self> {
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

    /// The robot's environment of the running episode (its world, camera and configuration).
    pub fn env(&self) -> &Env {
        self.pipes.env()
    }
}

impl Environment for PipeEnv {
    type Action = [f32];

    fn observation_len(&self) -> usize {
        self.pipes.env().observation_len()
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous {
            mask: self.skill.map_or(vec![true; 12], |s| s.mask().to_vec()),
        }
    }

    fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
        let (obs, info) = self.pipes.reset(seed);
        self.obs = obs;
        if let Some(expert) = &mut self.expert {
            expert.reset(seed);
            expert.activate(&Context {
                obs: &self.obs,
                env: self.pipes.env(),
            });
        }
        (self.obs.clone(), info)
    }

    fn step(&mut self, values: &[f32]) -> Result<Step, ResetNeeded> {
        let env = self.pipes.env_mut();
        let step = step_as(env, self.skill, &to_action(values))?;
        if self.expert.is_some() {
            self.obs.clone_from(&step.obs);
        }
        Ok(step)
    }
}

impl TrainEnv for PipeEnv {
    fn expert_action(&mut self) -> Fallible<Vec<f32>> {
        let (expert, ctx) = judged(&mut self.expert, &self.obs, &self.pipes)?;
        let command = expert.act(&ctx).map_err(LearnError::Expert)?;
        Ok(command.action().to_vec())
    }
}

/// A master's decision process: each step picks a skill, which runs up to [`OPTION_STEPS`]
/// control steps (or until it says it is done); the reward is the sum over those steps less
/// a cost per decision. Optionally an expert master labels each decision.
pub struct MasterEnv {
    pipes: Pipes,
    skills: SkillSet,
    obs: Vec<f32>,
    expert: Option<Box<dyn Master>>,
    decision_cost: f32,
}

impl MasterEnv {
    /// Environments over `scenarios` under `config`, with frozen `skills` in [`Skill::ALL`] order.
    pub fn new(scenarios: &[String], config: &EnvConfig, skills: SkillSet) -> Fallible<Self> {
        Ok(Self {
            pipes: Pipes::new(scenarios, config)?,
            skills,
            obs: Vec::new(),
            expert: None,
            decision_cost: 0.0,
        })
    }

    /// The same env with `cost` subtracted from every decision's reward (the `penalty` term).
    pub fn with_decision_cost(mut self, cost: f32) -> Self {
        self.decision_cost = cost;
        self
    }

    /// The same env with `expert` answering [`TrainEnv::expert_action`] with its choice.
    pub fn with_expert(mut self, expert: Box<dyn Master>) -> Self {
        self.expert = Some(expert);
        self
    }

    /// The robot's environment of the running episode (its world, camera and configuration).
    pub fn env(&self) -> &Env {
        self.pipes.env()
    }
}

impl Environment for MasterEnv {
    type Action = [f32];

    fn observation_len(&self) -> usize {
        self.pipes.env().observation_len()
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete(Skill::ALL.len())
    }

    fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
        let (obs, info) = self.pipes.reset(seed);
        self.obs = obs;
        for (k, s) in self.skills.iter_mut().enumerate() {
            s.reset(seed.wrapping_add(k as u64 + 1));
        }
        if let Some(expert) = &mut self.expert {
            expert.reset(seed);
        }
        (self.obs.clone(), info)
    }

    fn step(&mut self, values: &[f32]) -> Result<Step, ResetNeeded> {
        let skill = chosen_skill(values);
        let env = self.pipes.env_mut();
        let policy = &mut self.skills[skill.index()];
        policy.activate(&Context {
            obs: &self.obs,
            env,
        });
        let mut terms = RewardTerms {
            penalty: -self.decision_cost,
            ..RewardTerms::default()
        };
        let (mut terminated, mut truncated) = (false, false);
        let mut failure = None;
        for n in 0..OPTION_STEPS {
            let ctx = Context {
                obs: &self.obs,
                env,
            };
            if n > 0 && policy.done(&ctx) {
                break;
            }
            let action = match policy.act(&ctx) {
                Ok(cmd) => *cmd.action(),
                Err(e) => {
                    let detail = format!("the frozen {} skill failed: {e}", skill.name());
                    tracing::warn!("{detail}; the episode ends");
                    failure = Some(detail);
                    truncated = true;
                    break;
                }
            };
            let step = step_as(env, Some(skill), &action)?;
            terms.add(&step.info.reward_terms);
            self.obs = step.obs;
            (terminated, truncated) = (step.terminated, step.truncated);
            if terminated || truncated {
                break;
            }
        }
        let mut info = Info {
            reward_terms: terms,
            ..env.info()
        };
        // A failed skill ends the episode truncated (the master is not charged for it), the
        // end reason naming the failure.
        if failure.is_some() {
            info.end = Some(EndReason::PolicyError);
            info.end_detail = failure;
        }
        Ok(Step {
            obs: self.obs.clone(),
            reward: terms.total(),
            terminated,
            truncated,
            info,
        })
    }
}

impl TrainEnv for MasterEnv {
    fn expert_action(&mut self) -> Fallible<Vec<f32>> {
        let (expert, ctx) = judged(&mut self.expert, &self.obs, &self.pipes)?;
        let skill = expert.choose(&ctx).map_err(LearnError::Expert)?;
        Ok(vec![skill.index() as f32])
    }
}

/// The robot under whichever skill HRL SIMUL's master has chosen: an action is the skill's
/// index followed by its 12 values, and the skill's mask and modes are applied.
pub struct SimulEnv {
    pipes: Pipes,
}

impl SimulEnv {
    /// Environments over `scenarios` under `config`.
    pub fn new(scenarios: &[String], config: &EnvConfig) -> Fallible<Self> {
        Ok(Self {
            pipes: Pipes::new(scenarios, config)?,
        })
    }

    /// The robot's environment of the running episode (its world, camera and configuration).
    pub fn env(&self) -> &Env {
        self.pipes.env()
    }
}

impl Environment for SimulEnv {
    type Action = [f32];

    fn observation_len(&self) -> usize {
        self.pipes.env().observation_len()
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous {
            mask: vec![true; 13],
        }
    }

    fn reset(&mut self, seed: u64) -> (Vec<f32>, Info) {
        self.pipes.reset(seed)
    }

    fn step(&mut self, values: &[f32]) -> Result<Step, ResetNeeded> {
        let skill = chosen_skill(values);
        let env = self.pipes.env_mut();
        step_as(
            env,
            Some(skill),
            &to_action(values.get(1..).unwrap_or_default()),
        )
    }
}

impl TrainEnv for SimulEnv {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::frozen_skills;

    #[test]
    fn every_decision_of_a_master_pays_its_cost() {
        let master = |cost| {
            MasterEnv::new(
                &["straight-2m".to_string()],
                &EnvConfig::default(),
                frozen_skills("scripted").unwrap(),
            )
            .unwrap()
            .with_decision_cost(cost)
        };
        let clamp_drive = [Skill::ClampDrive.index() as f32];
        let (mut free, mut costly) = (master(0.0), master(0.5));
        free.reset(7);
        costly.reset(7);
        for _ in 0..3 {
            let a = free.step(&clamp_drive).unwrap();
            let b = costly.step(&clamp_drive).unwrap();
            assert!(a.info.reward_terms.progress > 0.0, "Clamp Drive drives");
            assert_eq!(a.info.reward_terms.progress, b.info.reward_terms.progress);
            assert_eq!(b.info.reward_terms.penalty, -0.5);
            assert!((a.reward - 0.5 - b.reward).abs() < 1e-5);
        }
    }

    /// A skill that cannot act: it names its fault.
    struct Broken;

    impl Policy for Broken {
        fn act(
            &mut self,
            _ctx: &Context,
        ) -> Result<pirate_policies::policy::Command, pirate_policies::policy::PolicyError>
        {
            Err(pirate_policies::policy::PolicyError::ObservationLength { want: 3, got: 89 })
        }
    }

    #[test]
    fn a_skill_that_fails_ends_the_masters_episode_naming_the_failure() {
        let mut skills = frozen_skills("scripted").unwrap();
        skills[Skill::EnterTurn.index()] = Box::new(Broken);
        let mut env =
            MasterEnv::new(&["straight-2m".to_string()], &EnvConfig::default(), skills).unwrap();
        env.reset(7);
        let fine = env.step(&[Skill::ClampDrive.index() as f32]).unwrap();
        assert!(!fine.truncated && fine.info.end.is_none());
        let failed = env.step(&[Skill::EnterTurn.index() as f32]).unwrap();
        assert!(failed.truncated && !failed.terminated);
        assert_eq!(failed.info.end, Some(EndReason::PolicyError));
        let detail = failed.info.end_detail.unwrap();
        assert!(
            detail.contains("enter-turn") && detail.contains("89 values"),
            "{detail}"
        );
    }
}
