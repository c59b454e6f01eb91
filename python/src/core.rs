//! [`Core`]: one environment as Python drives it — the Rust training environment, the seed
//! stream, the action check, and the episode's phase (stepping before `reset` or after the
//! episode ended is refused, as is stepping after a panic until the next `reset`).

use pirate_learn::env::{MasterEnv, PipeEnv, SimulEnv, TrainEnv};
use pirate_learn::hosted::HostedSkillEnv;
use pirate_policies::skill::Skill;
use pirate_sim::env::layout::kinematic_len;
use pirate_sim::env::{Env, EnvConfig, Environment, Info, StateSet};
use pirate_sim::sensors::DepthCamera;

use crate::action::ActionKind;
use crate::error::{guarded, Error, Fallible};
use crate::seeds::SeedStream;
use crate::spec::{Built, EnvSpec};

/// The Rust environment a [`Core`] holds.
pub enum Inner {
    /// The robot, flat or under one skill.
    Pipe(PipeEnv),
    /// One skill inside whole tasks run by the scripted agent (a skill config with
    /// `env.within`), one stretch per episode with `env.stretch`.
    Hosted(Box<HostedSkillEnv>),
    /// A master's decision process over three skills.
    Master(MasterEnv),
    /// HRL SIMUL's robot under the skill each step names.
    Simul(SimulEnv),
}

impl Inner {
    /// The one environment API of the held env.
    fn environment(&mut self) -> &mut dyn Environment<Action = [f32]> {
        match self {
            Self::Pipe(e) => e,
            Self::Hosted(e) => e.as_mut(),
            Self::Master(e) => e,
            Self::Simul(e) => e,
        }
    }

    /// Episodes in a row that start from one task (several for stretches of a hosted skill).
    fn parts_per_task(&self) -> u64 {
        match self {
            Self::Hosted(e) => e.episodes_per_task(),
            _ => 1,
        }
    }

    /// Starts episode `part` of the task `seed`.
    fn reset(&mut self, seed: u64, part: u64) -> (Vec<f32>, Info) {
        match self {
            Self::Hosted(e) => e.reset_part(seed, part),
            other => other.environment().reset(seed),
        }
    }

    /// The robot environment of the running episode.
    fn robot(&self) -> &Env {
        match self {
            Self::Pipe(e) => e.env(),
            Self::Hosted(e) => e.env(),
            Self::Master(e) => e.env(),
            Self::Simul(e) => e.env(),
        }
    }
}

/// One step's (or a reset's) outcome.
#[derive(Clone, Debug)]
pub struct Transition {
    /// The observation.
    pub obs: Vec<f32>,
    /// The reward (0 for a reset).
    pub reward: f32,
    /// The episode ended for good (success, divergence).
    pub terminated: bool,
    /// The episode was cut by its step limit.
    pub truncated: bool,
    /// Diagnostics.
    pub info: Info,
    /// The skill the action named (master and HRL SIMUL envs).
    pub skill: Option<Skill>,
}

/// Where the episode is.
#[derive(Clone, Debug, PartialEq)]
enum Phase {
    /// Never reset.
    Unreset,
    /// Running.
    Running,
    /// Ended: why, for the message.
    Ended(String),
    /// A call panicked; only `reset` is allowed.
    Broken,
}

/// One environment driven from Python.
pub struct Core {
    inner: Inner,
    action: ActionKind,
    config: EnvConfig,
    scenario: String,
    seeds: SeedStream,
    phase: Phase,
    obs: Vec<f32>,
}

impl Core {
    /// Builds the environment `spec` describes.
    pub fn new(spec: &EnvSpec) -> Fallible<Self> {
        let Built {
            inner,
            action,
            config,
            scenario,
        } = guarded(|| spec.build())?;
        Ok(Self {
            inner,
            action,
            config,
            scenario,
            seeds: SeedStream::default(),
            phase: Phase::Unreset,
            obs: Vec::new(),
        })
    }

    /// What one step takes.
    pub fn action(&self) -> ActionKind {
        self.action
    }

    /// The robot environment's configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The scenario's name or path.
    pub fn scenario(&self) -> &str {
        &self.scenario
    }

    /// Length of an observation.
    pub fn observation_len(&self) -> usize {
        self.inner.robot().observation_len()
    }

    /// Starts an episode: the first of task `seed`, or the stream's next episode.
    pub fn reset(&mut self, seed: Option<u64>) -> Fallible<Transition> {
        let (seed, part) = self.seeds.next(seed, self.inner.parts_per_task());
        self.phase = Phase::Broken;
        let (obs, info) = guarded(|| Ok(self.inner.reset(seed, part)))?;
        self.phase = Phase::Running;
        self.obs.clone_from(&obs);
        Ok(Transition {
            obs,
            reward: 0.0,
            terminated: false,
            truncated: false,
            info,
            skill: None,
        })
    }

    /// One step with `values` (checked first).
    pub fn step(&mut self, values: &[f32]) -> Fallible<Transition> {
        match &self.phase {
            Phase::Running => {}
            Phase::Unreset => {
                return Err(Error::ResetNeeded(
                    "step() before reset(): reset the environment first".into(),
                ))
            }
            Phase::Ended(why) => {
                return Err(Error::ResetNeeded(format!(
                    "step() after the episode ended ({why}): reset the environment first"
                )))
            }
            Phase::Broken => {
                return Err(Error::ResetNeeded(
                    "step() after an internal error: reset the environment first".into(),
                ))
            }
        }
        self.action.check(values)?;
        let skill = self
            .action
            .names_skill()
            .then(|| self.action.skill(values))
            .transpose()?;
        self.phase = Phase::Broken;
        let step = guarded(|| {
            self.inner
                .environment()
                .step(values)
                .map_err(|e| Error::ResetNeeded(e.to_string()))
        })?;
        self.phase = match (step.terminated || step.truncated, step.info.end) {
            (true, Some(end)) => Phase::Ended(end.with_detail(step.info.end_detail.as_deref())),
            (true, None) => Phase::Ended("ended".into()),
            (false, _) => Phase::Running,
        };
        self.obs.clone_from(&step.obs);
        Ok(Transition {
            obs: step.obs,
            reward: step.reward,
            terminated: step.terminated,
            truncated: step.truncated,
            info: step.info,
            skill,
        })
    }

    /// The depth image as the camera sees it now (the observation's own for the visual state
    /// set; rendered noise-free for the kinematic one), row-major, row 0 on top, in [0, 1].
    pub fn depth_image(&self) -> Fallible<Vec<f32>> {
        if self.phase == Phase::Unreset {
            return Err(Error::ResetNeeded(
                "render() before reset(): reset the environment first".into(),
            ));
        }
        if self.config.state_set == StateSet::Visual {
            return Ok(self.obs[kinematic_len(self.config.frame)..].to_vec());
        }
        guarded(|| {
            let camera = DepthCamera::new(self.config.camera)
                .map_err(|e| Error::invalid(format!("camera: {e}")))?;
            let world = self
                .inner
                .robot()
                .world()
                .ok_or_else(|| Error::ResetNeeded("render() before reset()".into()))?;
            let pose = world.pose(world.robot.handles.camera);
            let mut out = vec![1.0; self.config.camera.pixels()];
            camera.render_network(&world.network, &pose, &mut out);
            Ok(out)
        })
    }
}
