//! A training run from its configuration to its outputs: builds the environments of the
//! regime, resumes from the run directory's checkpoint if there is one, updates until
//! `total_steps`, appends the learning curve (`curve.csv`), checkpoints, and exports the ONNX
//! model with its card.

use std::path::{Path, PathBuf};
use std::time::Instant;

use pirate_sim::env::{EnvConfig, RewardWeights, StateSet};
use pirate_sim::robot::{ControlMode, DEFAULT_MODES, NUM_ACTUATORS};

use super::checkpoint;
use super::config::{Regime, TrainConfig, WarmStartConfig};
use super::curve::{self, CurveRow, CurveWriter, CURVE_FILE};
use super::env::{MasterEnv, PipeEnv, TrainEnv};
use super::error::{create_dir, write_file, write_pretty_json, Fallible, LearnError};
use super::export;
use super::heap;
use super::hold;
use super::hosted::HostedSkillEnv;
use super::imitation;
use super::learner::Learner;
use super::ppo::{Trainer, UpdateStats};
use super::run_lock::RunLock;
use super::simul::{self, SimulTrainer};
use pirate_policies::executor::SkillSet;
use pirate_policies::onnx::card::{DepthSize, ModelCard, Role, Training, SCRIPTED};
use pirate_policies::registry;
use pirate_policies::scripted::{EnterTurn, ScriptedMaster};
use pirate_policies::skill::Skill;
use std::collections::BTreeMap;

/// The environment configuration a run's `[env]` section describes.
pub fn env_config(config: &TrainConfig) -> EnvConfig {
    let e = &config.env;
    EnvConfig {
        state_set: e.state_set,
        frame: e.frame,
        max_steps: e.max_steps,
        reward: RewardWeights {
            progress: e.progress_weight,
            clamping: e.clamping_weight,
            camera_alignment: e.camera_alignment_weight,
        },
        camera: e.camera(),
        ..EnvConfig::default()
    }
}

/// The depth image size of a visual run.
pub fn depth_size(config: &TrainConfig) -> Option<DepthSize> {
    (config.env.state_set == StateSet::Visual).then(|| {
        let c = config.env.camera();
        DepthSize {
            width: c.width,
            height: c.height,
        }
    })
}

/// The frozen skills a master trains over: the scripted ones, or the skill agents
/// `PREFIX-clamp-drive`, `PREFIX-enter-turn`, `PREFIX-exit-turn` of the registry.
pub fn frozen_skills(from: &str) -> Fallible<SkillSet> {
    if from == SCRIPTED {
        return Ok(registry::Registry::bundled().skills(SCRIPTED)?);
    }
    let one = |s: Skill| -> Fallible<Box<dyn pirate_policies::Policy>> {
        let name = format!("{from}-{}", s.name());
        let set = registry::Registry::bundled().skills(&name)?;
        Ok(set.into_iter().nth(s.index()).expect("three skills"))
    };
    let [a, b, c] = Skill::ALL;
    Ok([one(a)?, one(b)?, one(c)?])
}

/// The environments of a run, one per `num_envs`; with a warm start, each has the scripted
/// expert of its regime (the skill, or the rule-based master).
pub fn build_envs(config: &TrainConfig) -> Fallible<Vec<Box<dyn TrainEnv>>> {
    let env = env_config(config);
    let expert = config.warm_start.is_some();
    (0..config.num_envs)
        .map(|_| -> Fallible<Box<dyn TrainEnv>> {
            Ok(match config.regime {
                Regime::Srl => Box::new(PipeEnv::new(&config.env.scenarios, &env, None)?),
                Regime::Skill => {
                    let skill = config.trained_skill()?;
                    let scenarios = &config.env.scenarios;
                    if let Some(hosted) = hosted_skill_env(config, scenarios, &env)? {
                        return Ok(Box::new(hosted));
                    }
                    let pipe = PipeEnv::new(scenarios, &env, Some(skill))?;
                    if expert {
                        Box::new(pipe.with_expert(scripted_skill(skill)?))
                    } else {
                        Box::new(pipe)
                    }
                }
                Regime::HrlSimul => {
                    return Err(LearnError::config("HRL SIMUL builds its own environments"))
                }
                Regime::Master => {
                    let from = config.skills_from.as_deref().unwrap_or("scripted");
                    let master = MasterEnv::new(&config.env.scenarios, &env, frozen_skills(from)?)?
                        .with_decision_cost(config.env.decision_cost);
                    if expert {
                        Box::new(master.with_expert(Box::new(ScriptedMaster::default())))
                    } else {
                        Box::new(master)
                    }
                }
            })
        })
        .collect()
}

/// The environment of a skill config trained inside whole tasks (`env.within`) over
/// `scenarios` under `env`: the host's tasks, one stretch per episode with `env.stretch`;
/// `None` for a config without a host.
pub fn hosted_skill_env(
    config: &TrainConfig,
    scenarios: &[String],
    env: &EnvConfig,
) -> Fallible<Option<HostedSkillEnv>> {
    let Some(host) = &config.env.within else {
        return Ok(None);
    };
    let skill = config.trained_skill()?;
    let skips = config.env.stretch.map_or(0.0, |c| c.host_skips_climb_turns);
    let host = host_agent(host, config.env.within_skills_from.as_deref(), skill, skips)?;
    let hosted = HostedSkillEnv::new(scenarios, env, host, skill)?;
    Ok(Some(match &config.env.stretch {
        Some(stretch) => hosted.with_stretches(*stretch, config.ppo.gamma),
        None => hosted,
    }))
}

/// The agent hosting a trained `skill`: the hierarchical agent `name`, or, with
/// `skills_from`, its master over those skill cards, with its own `skill` (the labeller) in
/// the trained skill's slot; with `skips_climb_turns` above 0, its Enter Turn takes level
/// bends into climbs without turning first in that share of tasks.
pub(crate) fn host_agent(
    name: &str,
    skills_from: Option<&str>,
    skill: Skill,
    skips_climb_turns: f32,
) -> Fallible<Box<dyn pirate_policies::Policy>> {
    if skills_from.is_none() && skips_climb_turns == 0.0 {
        return Ok(registry::Registry::bundled().agent(name)?);
    }
    if name != SCRIPTED {
        return Err(LearnError::config(format!(
            "a host with other skills, or whose Enter Turn skips the turns before climbs, must be `{SCRIPTED}`, not `{name}`"
        )));
    }
    let mut skills = frozen_skills(skills_from.unwrap_or(SCRIPTED))?;
    skills[skill.index()] = scripted_skill(skill)?;
    if skips_climb_turns > 0.0 {
        skills[Skill::EnterTurn.index()] =
            Box::new(EnterTurn::skipping_climb_turns(skips_climb_turns));
    }
    Ok(Box::new(pirate_policies::Hierarchical::new(
        Box::new(ScriptedMaster::default()),
        skills,
    )))
}

/// The scripted expert of one skill.
fn scripted_skill(skill: Skill) -> Fallible<Box<dyn pirate_policies::Policy>> {
    let set = registry::Registry::bundled().skills(SCRIPTED)?;
    Ok(set.into_iter().nth(skill.index()).expect("three skills"))
}

/// File in a run directory with the warm start's per-round report.
pub const WARM_START_FILE: &str = "warm_start.json";

/// A run that can be updated, checkpointed and exported: the single-agent [`Trainer`] or
/// HRL SIMUL's [`SimulTrainer`].
pub trait Run {
    /// One update.
    fn update(&mut self) -> Fallible<UpdateStats>;
    /// Whether `total_steps` is reached.
    fn finished(&self) -> bool;
    /// Steps so far.
    fn steps(&self) -> u64;
    /// Steps of the earlier run a curriculum stage started from (`start_from`), else 0.
    fn earlier_steps(&self) -> u64 {
        0
    }
    /// Updates so far.
    fn updates(&self) -> u64;
    /// Saves a checkpoint into `dir`.
    fn save(&self, wall_s: f64, dir: &Path) -> Fallible<()>;
    /// Writes the models and cards into `dir`; returns the card of the agent to run.
    fn export(&self, dir: &Path, made: &Made) -> Fallible<PathBuf>;
}

/// How the exported models were made, for their cards.
pub struct Made<'a> {
    /// The command that trained them.
    pub command: &'a str,
    /// The config file (path in the repository, or the text).
    pub config: &'a str,
    /// Wall time of training (s).
    pub wall_s: f64,
}

impl Run for Trainer {
    fn update(&mut self) -> Fallible<UpdateStats> {
        Trainer::update(self)
    }
    fn finished(&self) -> bool {
        Trainer::finished(self)
    }
    fn steps(&self) -> u64 {
        self.progress.steps
    }
    fn earlier_steps(&self) -> u64 {
        self.progress.earlier_steps
    }
    fn updates(&self) -> u64 {
        self.progress.updates
    }
    fn save(&self, wall_s: f64, dir: &Path) -> Fallible<()> {
        checkpoint::save(self, wall_s, dir)
    }
    fn export(&self, dir: &Path, made: &Made) -> Fallible<PathBuf> {
        let c = &self.config;
        let (role, skills) = match c.regime {
            Regime::Srl => (Role::Flat, None),
            Regime::Skill => (Role::Skill, None),
            _ => (Role::Master, c.skills_from.as_deref().map(skill_sources)),
        };
        let mut notes = format!(
            "{} PPO updates on {} envs",
            self.progress.updates, c.num_envs
        );
        if let Some(earlier) = &c.start_from {
            notes = format!(
                "a curriculum stage started from the policy of {earlier} ({} steps before it), then {notes}",
                self.progress.earlier_steps
            );
        }
        if let Some(w) = &c.warm_start {
            notes = format!(
                "warm-started by behaviour cloning of the `{}` expert (DAgger: {} labelled steps in {} rounds, see {WARM_START_FILE} in the run directory), then {notes}",
                w.expert, w.steps, w.rounds
            );
        }
        let card = card(
            c,
            &c.name,
            role,
            c.skill,
            self.progress.steps + self.progress.earlier_steps,
            made,
            skills,
            &notes,
        );
        write_model(&self.learner, &card, dir)
    }
}

impl Run for SimulTrainer {
    fn update(&mut self) -> Fallible<UpdateStats> {
        SimulTrainer::update(self)
    }
    fn finished(&self) -> bool {
        SimulTrainer::finished(self)
    }
    fn steps(&self) -> u64 {
        self.progress.steps
    }
    fn updates(&self) -> u64 {
        self.progress.updates
    }
    fn save(&self, wall_s: f64, dir: &Path) -> Fallible<()> {
        simul::save(self, wall_s, dir)
    }
    fn export(&self, dir: &Path, made: &Made) -> Fallible<PathBuf> {
        let c = &self.config;
        let notes = format!(
            "HRL SIMUL: master and skills trained together, {} batches on {} envs",
            self.progress.updates, c.num_envs
        );
        for s in Skill::ALL {
            let name = format!("{}-{}", c.name, s.name());
            let card = card(
                c,
                &name,
                Role::Skill,
                Some(s),
                self.progress.steps,
                made,
                None,
                &notes,
            );
            write_model(&self.skills[s.index()], &card, dir)?;
        }
        let skills = Some(skill_sources(&c.name));
        let card = card(
            c,
            &c.name,
            Role::Master,
            None,
            self.progress.steps,
            made,
            skills,
            &notes,
        );
        write_model(&self.master, &card, dir)
    }
}

/// A run for `config`, resumed from `run_dir` if it holds a checkpoint; also returns the
/// wall time trained so far. Sets the heap to keep the buffers each update frees
/// ([`heap::keep_freed_memory`]).
pub fn trainer(config: &TrainConfig, run_dir: &Path) -> Fallible<(Box<dyn Run>, f64)> {
    heap::keep_freed_memory();
    let depth = depth_size(config).map(|d| (d.width, d.height));
    let resume = checkpoint::exists(run_dir);
    if config.regime == Regime::HrlSimul {
        let env = env_config(config);
        let mut t = SimulTrainer::new(config.clone(), &env, depth)?;
        let wall = if resume {
            simul::load(&mut t, run_dir)?
        } else {
            if config.net.start_holding {
                t.start_holding(&env.robot)?;
            }
            0.0
        };
        return Ok((Box::new(t), wall));
    }
    let envs = build_envs(config)?;
    if let (Some(w), false) = (&config.warm_start, resume) {
        let (t, wall) = warm_started(config, w, run_dir, envs, depth)?;
        return Ok((Box::new(t), wall));
    }
    let mut t = Trainer::new(config.clone(), envs, depth)?;
    let wall = if resume {
        checkpoint::load(&mut t, run_dir)?
    } else if let Some(earlier) = &config.start_from {
        let (steps, wall) = checkpoint::start_from(&mut t, Path::new(earlier))?;
        t.progress.earlier_steps = steps;
        wall
    } else {
        if let Some(modes) = held_modes(config) {
            let action = hold::hold_action(&modes, t.envs.obs(), &env_config(config).robot);
            hold::start_at(&mut t.learner, &action)?;
        }
        0.0
    };
    Ok((Box::new(t), wall))
}

/// The control modes whose posture a fresh policy starts holding (`net.start_holding`): the
/// skill's, or Table I's for a flat policy; none for a master (HRL SIMUL starts each of its
/// skills on its own, [`SimulTrainer::start_holding`]).
fn held_modes(config: &TrainConfig) -> Option<[ControlMode; NUM_ACTUATORS]> {
    if !config.net.start_holding {
        return None;
    }
    match config.regime {
        Regime::Srl => Some(DEFAULT_MODES),
        Regime::Skill => config.skill.map(Skill::modes),
        Regime::Master | Regime::HrlSimul => None,
    }
}

/// A fresh trainer whose learner is first warm-started by behaviour cloning over `envs`; the
/// per-round report goes to `run_dir`. Also returns the warm start's wall time.
fn warm_started(
    config: &TrainConfig,
    w: &WarmStartConfig,
    run_dir: &Path,
    mut envs: Vec<Box<dyn TrainEnv>>,
    depth: Option<(usize, usize)>,
) -> Fallible<(Trainer, f64)> {
    let started = Instant::now();
    let mut learner = Trainer::learner_for(config, &envs, depth)?;
    let reports = imitation::warm_start(
        &mut learner,
        &mut envs,
        w,
        config.seed,
        config.env.seed_offset,
    )?;
    create_dir(run_dir)?;
    write_pretty_json(&run_dir.join(WARM_START_FILE), &reports)?;
    let t = Trainer::with_learner(config.clone(), learner, envs);
    Ok((t, started.elapsed().as_secs_f64()))
}

/// What a finished run produced.
#[derive(Debug)]
pub struct RunOutcome {
    /// Environment steps trained in this run.
    pub steps: u64,
    /// Steps of the earlier run a curriculum stage started from, else 0.
    pub earlier_steps: u64,
    /// Wall time over all sessions of the run, and of the earlier run a stage started from
    /// (s).
    pub wall_s: f64,
    /// The exported card, when `models_dir` was given.
    pub card: Option<PathBuf>,
}

/// Runs (or resumes) `config` in `run_dir` until `total_steps` or until `stop()` says so;
/// `on_update` sees each update's stats. When finished and `export_to` is given, exports the
/// model and its card there, recording `command` in the card. Refuses a run directory in
/// which another process is training ([`RunLock`]).
pub fn train(
    config: &TrainConfig,
    run_dir: &Path,
    export_to: Option<&Path>,
    command: &str,
    config_ref: &str,
    mut on_update: impl FnMut(&UpdateStats, f64),
    stop: impl Fn() -> bool,
) -> Fallible<RunOutcome> {
    create_dir(run_dir)?;
    let _lock = RunLock::take(run_dir)?;
    let (mut t, wall_before) = trainer(config, run_dir)?;
    let path = run_dir.join(CURVE_FILE);
    curve::trim(&path, t.updates())?;
    let mut curve = CurveWriter::append(&path)?;
    let started = Instant::now();
    let wall = || wall_before + started.elapsed().as_secs_f64();
    while !t.finished() && !stop() {
        let stats = t.update()?;
        curve.push(&CurveRow::new(&stats, wall()))?;
        on_update(&stats, wall());
        if t.updates().is_multiple_of(config.checkpoint_every) {
            t.save(wall(), run_dir)?;
        }
    }
    t.save(wall(), run_dir)?;
    let made = Made {
        command,
        config: config_ref,
        wall_s: wall(),
    };
    let card = match (export_to, t.finished()) {
        (Some(dir), true) => Some(t.export(dir, &made)?),
        _ => None,
    };
    Ok(RunOutcome {
        steps: t.steps(),
        earlier_steps: t.earlier_steps(),
        wall_s: wall(),
        card,
    })
}

/// A master's `skills` map: `scripted`, or the skill cards `FROM-clamp-drive`, ….
fn skill_sources(from: &str) -> BTreeMap<String, String> {
    Skill::ALL
        .iter()
        .map(|s| {
            let source = if from == SCRIPTED {
                from.to_string()
            } else {
                format!("{from}-{}", s.name())
            };
            (s.name().to_string(), source)
        })
        .collect()
}

/// The card of one exported model of a run.
#[allow(clippy::too_many_arguments)]
fn card(
    c: &TrainConfig,
    name: &str,
    role: Role,
    skill: Option<Skill>,
    steps: u64,
    made: &Made,
    skills: Option<BTreeMap<String, String>>,
    notes: &str,
) -> ModelCard {
    ModelCard {
        name: name.to_string(),
        role,
        skill,
        state_set: c.env.state_set,
        frame: c.env.frame,
        obs_len: 0,
        depth: depth_size(c),
        training: Training {
            command: made.command.to_string(),
            seed: c.seed,
            steps,
            config: made.config.to_string(),
        },
        skills,
        notes: Some(format!(
            "PPO in pirate-learn (candle): {notes}, {:.0} s wall time.",
            made.wall_s
        )),
    }
}

/// Writes `NAME.onnx` and `NAME.json` for `learner` into `dir`; returns the card's path.
pub fn write_model(learner: &Learner, card: &ModelCard, dir: &Path) -> Fallible<PathBuf> {
    let card = ModelCard {
        obs_len: learner.net.obs_len,
        ..card.clone()
    };
    let model = export::to_onnx(&learner.net, &learner.norm)?;
    create_dir(dir)?;
    let onnx = dir.join(format!("{}.onnx", card.name));
    write_file(&onnx, prost::Message::encode_to_vec(&model))?;
    let card_path = dir.join(format!("{}.json", card.name));
    write_pretty_json(&card_path, &card)?;
    Ok(card_path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_scripted_host_can_skip_the_turns_before_climbs() {
        assert!(host_agent(SCRIPTED, None, Skill::EnterTurn, 0.5).is_ok());
        let err = host_agent("naive-drive", None, Skill::EnterTurn, 0.5)
            .err()
            .expect("refused");
        assert!(err.to_string().contains("must be `scripted`"), "{err}");
        assert!(host_agent("naive-drive", None, Skill::EnterTurn, 0.0).is_ok());
    }
}
