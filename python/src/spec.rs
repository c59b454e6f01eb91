//! [`EnvSpec`]: the environment Python asks for, parsed from JSON (unknown fields refused),
//! and how it is built from the Rust training environments of `pirate-learn`: the robot
//! under the Table I modes (`flat`: `PipeEnv` without a skill), one skill (`skill`: the
//! skill's Table II mask and modes and the episode of its Rust training config: a
//! `HostedSkillEnv` for a config trained inside the scripted agent's tasks, else `PipeEnv`), a
//! master choosing among three skills (`master`: `MasterEnv`, 30-step options), or HRL
//! SIMUL's env, where each step names a skill and its set-points (`simul`: `SimulEnv`).

use std::path::PathBuf;

use serde::Deserialize;

use pirate_learn::env::{MasterEnv, PipeEnv, SimulEnv};
use pirate_learn::run::{env_config, hosted_skill_env};
use pirate_learn::TrainConfig;
use pirate_policies::onnx::DepthSize;
use pirate_policies::registry::models_dir;
use pirate_policies::skill::Skill;
use pirate_sim::env::{EnvConfig, StateSet};
use pirate_sim::sensors::NoiseConfig;

use crate::action::ActionKind;
use crate::core::Inner;
use crate::defaults;
use crate::error::{Error, Fallible};
use crate::skills::{self, SkillSources};

/// The scenario of a flat env when none is given.
pub const DEFAULT_SCENARIO: &str = "dynamic-5-junction";

/// Which of the three environments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// The robot, 12 set-points in the Table I modes.
    Flat,
    /// One skill: 12 set-points under its Table II mask and modes.
    Skill,
    /// A master: one step picks a skill, which runs up to 30 control steps.
    Master,
    /// HRL SIMUL: one step is a skill's index and the 12 set-points it applies.
    Simul,
}

/// What Python asks for; absent fields take the kind's defaults.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvSpec {
    /// Which environment.
    pub kind: Kind,
    /// A bundled scenario's name or a `.toml` path; absent: `dynamic-5-junction` (flat), the
    /// skill's, master's or HRL SIMUL's training scenario.
    #[serde(default)]
    pub scenario: Option<String>,
    /// Kinematic or visual observations.
    pub state_set: StateSet,
    /// Sensor noise level k (`NoiseConfig::scaled(k)`); 0 is noise-free.
    #[serde(default)]
    pub noise: f32,
    /// Step limit in control steps; absent: the scenario's (flat) or the training config's.
    #[serde(default)]
    pub max_steps: Option<u32>,
    /// Depth image size (visual only); absent: 32×32.
    #[serde(default)]
    pub depth: Option<DepthSize>,
    /// The skill of a `skill` env.
    #[serde(default)]
    pub skill: Option<Skill>,
    /// The skills of a `master` env; absent: scripted.
    #[serde(default)]
    pub skills: Option<SkillSources>,
    /// Where skill model names are looked up; absent: `$PIRATE_MODELS_DIR` or the
    /// repository's `policies/models/`.
    #[serde(default)]
    pub models_dir: Option<PathBuf>,
}

/// A built environment with what describes it.
pub struct Built {
    /// The Rust environment.
    pub inner: Inner,
    /// What one step takes.
    pub action: ActionKind,
    /// The robot environment's configuration (state set, step limit, rewards, noise, camera).
    pub config: EnvConfig,
    /// The scenario (name or path).
    pub scenario: String,
}

impl EnvSpec {
    /// Parses a spec; the error names an unknown or mistyped field.
    pub fn from_json(text: &str) -> Fallible<Self> {
        let spec: Self = serde_json::from_str(text)
            .map_err(|e| Error::invalid(format!("bad environment options: {e}")))?;
        spec.check()?;
        Ok(spec)
    }

    /// Refuses options that do not belong to the kind.
    fn check(&self) -> Fallible<()> {
        let problem = match (self.kind, self.skill, &self.skills) {
            (Kind::Skill, None, _) => Some("a skill env needs `skill`"),
            (Kind::Flat | Kind::Master | Kind::Simul, Some(_), _) => {
                Some("`skill` is only for a skill env")
            }
            (Kind::Flat | Kind::Skill | Kind::Simul, _, Some(_)) => {
                Some("`skills` is only for a master env")
            }
            _ => None,
        };
        let problem = problem.or_else(|| {
            (self.depth.is_some() && self.state_set == StateSet::Kinematic)
                .then_some("`depth` is only for the visual state set")
        });
        match problem {
            Some(p) => Err(Error::invalid(p)),
            None if !self.noise.is_finite() || self.noise < 0.0 => Err(Error::invalid(format!(
                "noise must be a non-negative level, got {}",
                self.noise
            ))),
            None => Ok(()),
        }
    }

    /// Builds the environment.
    pub fn build(&self) -> Fallible<Built> {
        let (train, (config, scenario)) = match (self.kind, self.skill) {
            (Kind::Skill, Some(skill)) => {
                let train = defaults::skill(skill)?;
                (Some(train.clone()), self.trained(train))
            }
            (Kind::Master, _) => (None, self.trained(defaults::master()?)),
            (Kind::Simul, _) => (None, self.trained(defaults::simul()?)),
            _ => (None, self.flat()),
        };
        let scenarios = std::slice::from_ref(&scenario);
        let hosted = match &train {
            Some(train) => hosted_skill_env(train, scenarios, &config)?,
            None => None,
        };
        let (inner, action) = match (self.kind, hosted) {
            (Kind::Master, _) => {
                let sources = self
                    .skills
                    .clone()
                    .unwrap_or(SkillSources::Agent("scripted".into()));
                let models = self.models_dir.clone().unwrap_or_else(models_dir);
                let skills = skills::resolve(&sources, &models, &config)?;
                let env = MasterEnv::new(scenarios, &config, skills)?;
                (Inner::Master(env), ActionKind::Skill)
            }
            (Kind::Simul, _) => (
                Inner::Simul(SimulEnv::new(scenarios, &config)?),
                ActionKind::SkillAndAction,
            ),
            (_, Some(env)) => (Inner::Hosted(Box::new(env)), ActionKind::Continuous),
            (Kind::Flat | Kind::Skill, None) => {
                let env = PipeEnv::new(scenarios, &config, self.skill)?;
                (Inner::Pipe(env), ActionKind::Continuous)
            }
        };
        Ok(Built {
            inner,
            action,
            config,
            scenario,
        })
    }

    /// The env config and scenario of a flat env: the robot environment's defaults with this
    /// spec's options.
    fn flat(&self) -> (EnvConfig, String) {
        let mut config = EnvConfig {
            state_set: self.state_set,
            max_steps: self.max_steps,
            noise: NoiseConfig::scaled(self.noise),
            ..EnvConfig::default()
        };
        if let Some(d) = self.depth {
            config.camera.width = d.width;
            config.camera.height = d.height;
        }
        let scenario = self.scenario.clone().unwrap_or(DEFAULT_SCENARIO.into());
        (config, scenario)
    }

    /// The env config and scenario of a Rust training config with this spec's overrides.
    fn trained(&self, mut train: TrainConfig) -> (EnvConfig, String) {
        let env = &mut train.env;
        env.state_set = self.state_set;
        env.max_steps = self.max_steps.or(env.max_steps);
        env.depth = self.depth.or(env.depth);
        let scenario = self
            .scenario
            .clone()
            .or_else(|| env.scenarios.first().cloned())
            .unwrap_or(DEFAULT_SCENARIO.into());
        let config = EnvConfig {
            noise: NoiseConfig::scaled(self.noise),
            ..env_config(&train)
        };
        (config, scenario)
    }
}
