//! A training run's configuration, read from TOML: what to train, in which environment, with
//! which PPO hyperparameters (defaults: the paper's Table III) and which network.

use serde::{Deserialize, Serialize};

use pirate_policies::onnx::card::DepthSize;
use pirate_policies::skill::Skill;
use pirate_sim::env::layout::{Frame, StateSet};
use pirate_sim::sensors::DepthCameraConfig;

use super::error::{read_text, Fallible, LearnError};
use super::stretch::StretchConfig;

/// What a run trains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Regime {
    /// One flat Gaussian policy on the 12-D action space (the paper's SRL / single PPO).
    Srl,
    /// One skill in its specialised environment, with the skill's action mask and modes.
    Skill,
    /// A categorical master over frozen skills (the second stage of HRL VISUAL).
    Master,
    /// HRL SIMUL: the master and the three skills optimised at the same time, in the same
    /// environment.
    HrlSimul,
}

/// The whole configuration of one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Name of the agent the run produces (the model card's name).
    pub name: String,
    /// What is trained.
    pub regime: Regime,
    /// The skill trained (regime `skill`) .
    #[serde(default)]
    pub skill: Option<Skill>,
    /// Where the master's frozen skills come from (regime `master`): `scripted`, or the
    /// prefix of skill model cards `PREFIX-clamp-drive`, … in the models directory.
    #[serde(default)]
    pub skills_from: Option<String>,
    /// Seed of the run: network initialisation, sampling and episode seeds derive from it.
    #[serde(default)]
    pub seed: u64,
    /// Environment steps to train for (control steps of the trained policy).
    pub total_steps: u64,
    /// Environments stepped in parallel, one thread each.
    #[serde(default = "default_num_envs")]
    pub num_envs: usize,
    /// Save a checkpoint every this many updates (and always at the end).
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: u64,
    /// The environment.
    pub env: EnvSection,
    /// PPO hyperparameters.
    #[serde(default)]
    pub ppo: PpoConfig,
    /// Network sizes.
    #[serde(default)]
    pub net: NetConfig,
    /// HRL SIMUL: the master learns once it has this many decisions (the skills learn from
    /// every batch of `ppo.train_batch` control steps).
    #[serde(default = "default_master_batch")]
    pub master_batch: usize,
    /// Behaviour cloning from an expert before PPO (an additional, clearly named agent; the
    /// paper's rows train from scratch).
    #[serde(default)]
    pub warm_start: Option<WarmStartConfig>,
    /// A curriculum stage: a fresh run starts from the policy's weights and observation
    /// statistics in the checkpoint of this run directory (a run of the same regime, skill,
    /// observation and network); its optimiser, counters and sampling start afresh, and its
    /// card counts the earlier stage's steps and wall time.
    #[serde(default)]
    pub start_from: Option<String>,
}

/// Behaviour cloning (DAgger) as a warm start: round 0 records the expert driving, with
/// Gaussian noise on its actions (or random choices for a master); later rounds let the clone
/// drive by its mean action while the expert labels every state; after each round the
/// network is fitted to all labels so far (policy log-likelihood and Monte-Carlo value).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WarmStartConfig {
    /// The agent whose actions are cloned; `scripted` (the privileged scripted experts).
    pub expert: String,
    /// Labelled steps (decisions for a master) over all rounds and envs.
    pub steps: u64,
    /// Rounds of collection and fitting; round 0 is the expert's, the rest the clone's.
    #[serde(default = "default_rounds")]
    pub rounds: u32,
    /// Standard deviation of the noise on the expert's executed actions in round 0; for a
    /// master, the probability of a random choice instead.
    #[serde(default)]
    pub noise: f32,
    /// Passes over the data after each round.
    #[serde(default = "default_bc_epochs")]
    pub epochs: usize,
    /// Adam learning rate of the fit.
    #[serde(default = "default_bc_lr")]
    pub lr: f64,
    /// Minibatch size of the fit.
    #[serde(default = "default_bc_minibatch")]
    pub minibatch: usize,
}

fn default_rounds() -> u32 {
    3
}

fn default_bc_epochs() -> usize {
    10
}

fn default_bc_lr() -> f64 {
    1e-3
}

fn default_bc_minibatch() -> usize {
    256
}

fn default_master_batch() -> usize {
    200
}

fn default_num_envs() -> usize {
    2
}

fn default_checkpoint_every() -> u64 {
    10
}

/// The training environment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvSection {
    /// Scenario names; each episode draws one of them (a dynamic scenario draws a new
    /// network per episode from the episode seed).
    pub scenarios: Vec<String>,
    /// Kinematic or visual observations.
    pub state_set: StateSet,
    /// The frame of the kinematic poses (`world`, the default, or `robot`).
    #[serde(default)]
    pub frame: Frame,
    /// Depth image size (visual only); absent: the env default.
    #[serde(default)]
    pub depth: Option<DepthSize>,
    /// Step limit per episode; absent: the scenario's.
    #[serde(default)]
    pub max_steps: Option<u32>,
    /// Weight of the progress reward (paper Eq. 2).
    #[serde(default = "one")]
    pub progress_weight: f32,
    /// Weight of the clamping auxiliary reward.
    #[serde(default)]
    pub clamping_weight: f32,
    /// Weight of the camera-alignment auxiliary reward.
    #[serde(default)]
    pub camera_alignment_weight: f32,
    /// Regime `master`: reward subtracted at every decision (the `penalty` term), so that a
    /// choice the skill ends at once, its goal already reached, is not nearly free and a
    /// deterministic master does not repeat it until the step limit.
    #[serde(default)]
    pub decision_cost: f32,
    /// First episode seed; episode `k` of env `i` uses a seed derived from it, the run seed,
    /// `i` and `k` (training seeds, from `pirate_sim::scenario::seeds::TRAINING_FROM` up).
    #[serde(default)]
    pub seed_offset: u64,
    /// Regime `skill`: train the skill inside whole tasks run by this hierarchical agent
    /// (`scripted`), which acts whenever its master picks another skill; absent: the skill
    /// acts for the whole episode (its specialised environment).
    #[serde(default)]
    pub within: Option<String>,
    /// With `within`: the host's other skills are the skill cards `PREFIX-clamp-drive`, … of
    /// the models directory instead of its own (a second DAgger pass, among earlier clones).
    #[serde(default)]
    pub within_skills_from: Option<String>,
    /// With `within`: each episode is one stretch of the skill, from where the host hands it
    /// control to its goal or its failure (`[env.stretch]`); absent: the whole task.
    #[serde(default)]
    pub stretch: Option<StretchConfig>,
}

fn one() -> f32 {
    1.0
}

impl EnvSection {
    /// The depth camera this section asks for (the env default with its size overridden).
    pub fn camera(&self) -> DepthCameraConfig {
        let mut camera = DepthCameraConfig::default();
        if let Some(d) = self.depth {
            camera.width = d.width;
            camera.height = d.height;
        }
        camera
    }
}

/// PPO hyperparameters; defaults are the paper's Table III where it gives one, RLlib's
/// defaults (the paper's trainer) otherwise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// Adam learning rate (Table III: 1e-5).
    pub lr: f64,
    /// Clip range ε of the probability ratio (Table III: 0.2).
    pub clip: f32,
    /// Discount factor γ.
    pub gamma: f32,
    /// GAE λ (Table III: 0.99).
    pub gae_lambda: f32,
    /// Entropy bonus coefficient (Table III: 0.005).
    pub entropy: f32,
    /// Value loss coefficient.
    pub value_coef: f32,
    /// Environment steps per update, over all envs (Table III: 1000).
    pub train_batch: usize,
    /// Minibatch size of the SGD passes (Table III: 300).
    pub minibatch: usize,
    /// SGD passes over each batch.
    pub epochs: usize,
    /// Global gradient-norm clip.
    pub max_grad_norm: f32,
    /// Normalised observations are clipped to ±this.
    pub obs_clip: f32,
    /// Initial log standard deviation of the Gaussian policy.
    pub init_log_std: f32,
    /// KL target: an update stops its SGD passes early once a minibatch's approximate KL
    /// between the collecting and the current policy exceeds 1.5 × this (absent: every
    /// epoch runs, as in the paper's trainer).
    pub target_kl: Option<f32>,
    /// Control steps for which a continuous policy's exploration noise is held
    /// (`held_noise.rs`; drawn again at each episode's start): 1 draws it every step, as the
    /// paper's trainer does; above 1 a sustained deviation from the mean is explored.
    /// Regimes `srl` and `skill` only.
    pub noise_hold: u32,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            lr: 1e-5,
            clip: 0.2,
            gamma: 0.99,
            gae_lambda: 0.99,
            entropy: 0.005,
            value_coef: 0.5,
            train_batch: 1000,
            minibatch: 300,
            epochs: 10,
            max_grad_norm: 0.5,
            obs_clip: 10.0,
            init_log_std: -0.5,
            target_kl: None,
            noise_hold: 1,
        }
    }
}

/// Network sizes; defaults are the paper's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetConfig {
    /// Width of the shared tanh layer (paper: 128).
    pub trunk: usize,
    /// Widths of each branch's tanh layers, policy and value alike (paper: 128, 64).
    pub branch: Vec<usize>,
    /// Filters of the two 5×5 stride-2 conv layers on the depth image (paper: 5, 10).
    pub conv_filters: [usize; 2],
    /// Width of the dense layer after the convolutions.
    pub conv_dense: usize,
    /// A fresh continuous policy's mean starts at the action that holds the posture of the
    /// episodes' first states (see `hold`), not at 0 (mid-range in position mode).
    pub start_holding: bool,
}

impl Default for NetConfig {
    fn default() -> Self {
        Self {
            trunk: 128,
            branch: vec![128, 64],
            conv_filters: [5, 10],
            conv_dense: 64,
            start_holding: false,
        }
    }
}

impl TrainConfig {
    /// The skill a `skill`-regime config trains; the error says it is missing.
    pub fn trained_skill(&self) -> Fallible<Skill> {
        self.skill
            .ok_or_else(|| LearnError::config("regime `skill` needs `skill`"))
    }

    /// Parses a TOML config; the error names the bad field.
    pub fn from_toml(text: &str) -> Fallible<Self> {
        let config: Self =
            toml::from_str(text).map_err(|source| LearnError::Toml { path: None, source })?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and parses a TOML config file; the error names the file and the bad field.
    pub fn load(path: &std::path::Path) -> Fallible<Self> {
        let text = read_text(path)?;
        Self::from_toml(&text).map_err(|e| e.in_config_file(path))
    }

    /// Whether a checkpoint made under `other` can continue under `self`: everything but
    /// `name`, `total_steps` and `checkpoint_every` must agree (raising `total_steps` extends
    /// a run; a new name exports the same run under it).
    pub fn continues(&self, other: &TrainConfig) -> bool {
        let strip = |c: &TrainConfig| TrainConfig {
            name: String::new(),
            total_steps: 0,
            checkpoint_every: 0,
            ..c.clone()
        };
        strip(self) == strip(other)
    }

    /// The first field, if any, in which a run under `self` cannot start from the weights of
    /// a run made under `earlier` ([`TrainConfig::start_from`]): the policy must be the same
    /// network over the same observation.
    pub fn cannot_start_from(&self, earlier: &TrainConfig) -> Option<&'static str> {
        let fields: [(bool, &'static str); 6] = [
            (self.regime == earlier.regime, "regime"),
            (self.skill == earlier.skill, "skill"),
            (self.env.state_set == earlier.env.state_set, "env.state_set"),
            (self.env.frame == earlier.env.frame, "env.frame"),
            (self.env.depth == earlier.env.depth, "env.depth"),
            (
                NetConfig {
                    start_holding: false,
                    ..self.net.clone()
                } == NetConfig {
                    start_holding: false,
                    ..earlier.net.clone()
                },
                "net",
            ),
        ];
        fields.iter().find(|(same, _)| !same).map(|(_, f)| *f)
    }

    /// Checks values that TOML types cannot; names the first bad field.
    pub fn validate(&self) -> Fallible<()> {
        let p = &self.ppo;
        let checks: [(bool, &str); 17] = [
            (!self.name.is_empty(), "`name` is empty"),
            (self.total_steps > 0, "`total_steps` must be positive"),
            (self.num_envs > 0, "`num_envs` must be positive"),
            (!self.env.scenarios.is_empty(), "`env.scenarios` is empty"),
            (p.lr > 0.0 && p.lr.is_finite(), "`ppo.lr` must be positive"),
            (p.clip > 0.0, "`ppo.clip` must be positive"),
            (
                (0.0..=1.0).contains(&p.gamma),
                "`ppo.gamma` must be in [0, 1]",
            ),
            (
                (0.0..=1.0).contains(&p.gae_lambda),
                "`ppo.gae_lambda` must be in [0, 1]",
            ),
            (
                p.train_batch >= self.num_envs,
                "`ppo.train_batch` must be at least `num_envs`",
            ),
            (
                p.minibatch > 0 && p.minibatch <= p.train_batch,
                "`ppo.minibatch` must be in 1..=train_batch",
            ),
            (p.epochs > 0, "`ppo.epochs` must be positive"),
            (p.noise_hold > 0, "`ppo.noise_hold` must be positive"),
            (
                p.noise_hold == 1 || matches!(self.regime, Regime::Srl | Regime::Skill),
                "`ppo.noise_hold` above 1 is for regimes `srl` and `skill`",
            ),
            (
                p.target_kl.is_none_or(|k| k > 0.0 && k.is_finite()),
                "`ppo.target_kl` must be positive",
            ),
            (
                self.env.decision_cost >= 0.0 && self.env.decision_cost.is_finite(),
                "`env.decision_cost` must be non-negative",
            ),
            (
                self.env.decision_cost == 0.0 || self.regime == Regime::Master,
                "`env.decision_cost` is for regime `master`",
            ),
            (
                self.net.trunk > 0 && self.net.branch.iter().all(|w| *w > 0),
                "`net` widths must be positive",
            ),
        ];
        if let Some((_, why)) = checks.iter().find(|(ok, _)| !ok) {
            return Err(LearnError::config(*why));
        }
        if let Some(w) = &self.warm_start {
            let checks: [(bool, &str); 6] = [
                (
                    w.expert == pirate_policies::onnx::card::SCRIPTED,
                    "`warm_start.expert` must be `scripted`",
                ),
                (
                    matches!(self.regime, Regime::Skill | Regime::Master),
                    "`warm_start` is for regimes `skill` and `master`",
                ),
                (
                    w.rounds > 0 && w.steps >= u64::from(w.rounds) * self.num_envs as u64,
                    "`warm_start.steps` must give every round and env a step",
                ),
                (
                    w.noise >= 0.0 && w.noise.is_finite(),
                    "`warm_start.noise` must be non-negative",
                ),
                (w.epochs > 0, "`warm_start.epochs` must be positive"),
                (
                    w.lr > 0.0 && w.lr.is_finite() && w.minibatch > 0,
                    "`warm_start.lr` and `warm_start.minibatch` must be positive",
                ),
            ];
            if let Some((_, why)) = checks.iter().find(|(ok, _)| !ok) {
                return Err(LearnError::config(*why));
            }
        }
        if self.start_from.is_some()
            && (self.warm_start.is_some() || self.regime == Regime::HrlSimul)
        {
            return Err(LearnError::config(
                "`start_from` is for regimes `srl`, `skill` and `master` without `warm_start`",
            ));
        }
        if self.env.within_skills_from.is_some() && self.env.within.is_none() {
            return Err(LearnError::config(
                "`env.within_skills_from` needs `env.within`",
            ));
        }
        if let Some(stretch) = &self.env.stretch {
            if self.env.within.is_none() {
                return Err(LearnError::config("`env.stretch` needs `env.within`"));
            }
            stretch.check().map_err(LearnError::config)?;
            if stretch.episodes_per_task > 1 && self.warm_start.is_some() {
                return Err(LearnError::NoExpertInSnapshots);
            }
        }
        if self.env.within.is_some() && self.regime != Regime::Skill {
            return Err(LearnError::config(
                "`env.within` is only for regime `skill`",
            ));
        }
        if self
            .env
            .within
            .as_deref()
            .is_some_and(|w| w != pirate_policies::onnx::card::SCRIPTED)
        {
            return Err(LearnError::config("`env.within` must be `scripted`"));
        }
        match (self.regime, self.skill, &self.skills_from) {
            (Regime::Skill, None, _) => Err(LearnError::config("regime `skill` needs `skill`")),
            (Regime::Master, _, None) => {
                Err(LearnError::config("regime `master` needs `skills_from`"))
            }
            (Regime::Srl | Regime::Master | Regime::HrlSimul, Some(_), _) => {
                Err(LearnError::config("`skill` is only for regime `skill`"))
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
name = "srl-kinematic"
regime = "srl"
total_steps = 1000
[env]
scenarios = ["static-3-junction"]
state_set = "kinematic"
"#;

    #[test]
    fn defaults_are_the_papers_table_iii() {
        let c = TrainConfig::from_toml(MINIMAL).unwrap();
        assert_eq!(
            (c.ppo.lr, c.ppo.clip, c.ppo.gae_lambda, c.ppo.entropy),
            (1e-5, 0.2, 0.99, 0.005)
        );
        assert_eq!((c.ppo.train_batch, c.ppo.minibatch), (1000, 300));
        assert_eq!((c.net.trunk, c.net.branch.clone()), (128, vec![128, 64]));
        assert_eq!(c.net.conv_filters, [5, 10]);
    }

    #[test]
    fn bad_configs_name_the_field() {
        let typo = MINIMAL.replace("total_steps", "total_step");
        assert!(TrainConfig::from_toml(&typo)
            .unwrap_err()
            .to_string()
            .contains("total_step"));
        let skill = MINIMAL.replace("\"srl\"", "\"skill\"");
        assert!(TrainConfig::from_toml(&skill)
            .unwrap_err()
            .to_string()
            .contains("needs `skill`"));
        let batch = format!("{MINIMAL}[ppo]\nminibatch = 5000\n");
        assert!(TrainConfig::from_toml(&batch)
            .unwrap_err()
            .to_string()
            .contains("ppo.minibatch"));
        let warm = format!("{MINIMAL}[warm_start]\nexpert = \"scripted\"\nsteps = 100\n");
        assert!(TrainConfig::from_toml(&warm)
            .unwrap_err()
            .to_string()
            .contains("regimes `skill` and `master`"));
        let cost = MINIMAL.replace("[env]", "[env]\ndecision_cost = 0.1");
        assert!(TrainConfig::from_toml(&cost)
            .unwrap_err()
            .to_string()
            .contains("for regime `master`"));
        let within = MINIMAL.replace("[env]", "[env]\nwithin_skills_from = \"x\"");
        assert!(TrainConfig::from_toml(&within)
            .unwrap_err()
            .to_string()
            .contains("needs `env.within`"));
        let stretch = MINIMAL.replace("[env]", "[env.stretch]\nbonus = 2.0\n[env]");
        assert!(TrainConfig::from_toml(&stretch)
            .unwrap_err()
            .to_string()
            .contains("`env.stretch` needs `env.within`"));
        let simul_stage = MINIMAL.replacen("[env]", "start_from = \"runs/earlier\"\n[env]", 1);
        let simul_stage = simul_stage.replacen("regime = \"srl\"", "regime = \"hrl-simul\"", 1);
        assert!(TrainConfig::from_toml(&simul_stage)
            .unwrap_err()
            .to_string()
            .contains("`start_from` is for regimes"));
        let base = TrainConfig::from_toml(MINIMAL).unwrap();
        let renamed = TrainConfig {
            name: "other".into(),
            total_steps: base.total_steps * 2,
            ..base.clone()
        };
        assert!(renamed.continues(&base));
        let reseeded = TrainConfig {
            seed: base.seed + 1,
            ..base.clone()
        };
        assert!(!reseeded.continues(&base));
        let snapshots = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../policies/configs/experiments/enter-turn-snapshots-visual-robot.toml"
        ))
        .unwrap();
        assert!(TrainConfig::from_toml(&snapshots).is_ok());
        let cloned = format!("{snapshots}\n[warm_start]\nexpert = \"scripted\"\nsteps = 100\n");
        assert!(matches!(
            TrainConfig::from_toml(&cloned),
            Err(LearnError::NoExpertInSnapshots)
        ));
    }

    /// Every config file under `dir`, its subdirectories included.
    fn config_files(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
        let mut files = Vec::new();
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                files.extend(config_files(&path));
            } else if path.extension().is_some_and(|e| e == "toml") {
                files.push(path);
            }
        }
        files
    }

    #[test]
    fn every_committed_config_parses() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../policies/configs");
        let files = config_files(&dir);
        assert!(files.len() > 10, "{files:?}");
        for f in files {
            TrainConfig::load(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        }
    }
}
