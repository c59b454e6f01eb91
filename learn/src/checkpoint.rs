//! Checkpoints of a run: the weights and Adam moments (safetensors), and everything else that
//! the next update depends on (JSON: counters, RNG position, observation statistics, each
//! env's running episode). Resuming from one continues the run exactly.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::config::TrainConfig;
use super::error::{create_dir, read_text, write_file, Fallible, FileOp, LearnError};
use super::held_noise::HeldNoise;
use super::learner::Learner;
use super::normalizer::Normalizer;
use super::ppo::{Progress, Trainer};
use super::vec_env::SlotState;

/// File of the tensors in a run directory.
pub const TENSORS_FILE: &str = "checkpoint.safetensors";
/// File of the rest of the state in a run directory.
pub const STATE_FILE: &str = "checkpoint.json";

/// A checkpoint's tensors by name.
pub type Tensors = HashMap<String, candle_core::Tensor>;

/// The non-tensor state of a run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainState {
    /// The run's configuration.
    pub config: TrainConfig,
    /// How far the run has got.
    #[serde(flatten)]
    pub progress: Progress,
    /// Adam steps taken so far.
    pub adam_step: u64,
    /// Wall time spent training so far, over all sessions (s).
    pub wall_s: f64,
    /// Seed and word position of the sampling RNG.
    pub rng: ([u8; 32], u128),
    /// Observation statistics.
    pub norm: Normalizer,
    /// Each env's running episode.
    pub envs: Vec<SlotState>,
    /// Each env's held exploration noise (empty unless `ppo.noise_hold` is above 1).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub held: Vec<HeldNoise>,
}

/// Writes a file through a temporary beside it, so a crash never leaves half a checkpoint.
fn write_atomic(path: &Path, write: impl FnOnce(&Path) -> Fallible<()>) -> Fallible<()> {
    let tmp = path.with_extension("tmp");
    write(&tmp)?;
    std::fs::rename(&tmp, path).map_err(LearnError::io(FileOp::Replace, path))
}

/// A candle error about the safetensors file at `path`.
fn tensors_error(path: &Path) -> impl Fn(candle_core::Error) -> LearnError + '_ {
    move |source| LearnError::Tensors {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes a checkpoint into `dir`: `tensors` to [`TENSORS_FILE`], `state` to [`STATE_FILE`].
pub(crate) fn write(dir: &Path, tensors: &Tensors, state: &impl Serialize) -> Fallible<()> {
    create_dir(dir)?;
    write_atomic(&dir.join(TENSORS_FILE), |p| {
        candle_core::safetensors::save(tensors, p).map_err(tensors_error(p))
    })?;
    let path = dir.join(STATE_FILE);
    let json = serde_json::to_string(state).map_err(|source| LearnError::Json {
        path: path.clone(),
        source,
    })?;
    write_atomic(&path, |p| write_file(p, json))
}

/// Reads the checkpoint in `dir`: its state and its tensors, once `accept` has taken the
/// state (it refuses, for example, a checkpoint of another configuration).
pub(crate) fn read<S: DeserializeOwned>(
    dir: &Path,
    accept: impl Fn(&S) -> Fallible<()>,
) -> Fallible<(S, Tensors, PathBuf)> {
    let path = dir.join(STATE_FILE);
    let state: S = serde_json::from_str(&read_text(&path)?)
        .map_err(|source| LearnError::Json { path, source })?;
    accept(&state)?;
    let path = dir.join(TENSORS_FILE);
    let tensors = candle_core::safetensors::load(&path, &candle_core::Device::Cpu)
        .map_err(tensors_error(&path))?;
    Ok((state, tensors, path))
}

/// Accepts a checkpoint in `dir` made under `made` for a run under `config` to continue.
pub(crate) fn continues(config: &TrainConfig, made: &TrainConfig, dir: &Path) -> Fallible<()> {
    if config.continues(made) {
        Ok(())
    } else {
        Err(LearnError::CheckpointMismatch {
            dir: dir.to_path_buf(),
        })
    }
}

/// Puts `learner`'s weights and Adam moments into `tensors`, their names after `prefix`.
pub(crate) fn put_learner(tensors: &mut Tensors, prefix: &str, learner: &Learner) {
    for (k, v) in learner.net.params.tensors() {
        tensors.insert(format!("{prefix}{k}"), v);
    }
    for (k, v) in learner.opt.state() {
        tensors.insert(format!("{prefix}adam.{k}"), v);
    }
}

/// Restores `learner`'s weights and Adam moments (at `adam_step`) from the `prefix`ed entries
/// of `tensors`, read from `path`.
pub(crate) fn take_learner(
    tensors: &Tensors,
    prefix: &str,
    learner: &mut Learner,
    adam_step: u64,
    path: &Path,
) -> Fallible<()> {
    let mine = |prefix: &str| -> Tensors {
        tensors
            .iter()
            .filter_map(|(k, v)| k.strip_prefix(prefix).map(|k| (k.to_string(), v.clone())))
            .collect()
    };
    learner
        .net
        .params
        .load(&mine(prefix))
        .map_err(tensors_error(path))?;
    learner
        .opt
        .load(&mine(&format!("{prefix}adam.")), adam_step)
        .map_err(tensors_error(path))
}

/// The seed and word position of `rng`, to save.
pub(crate) fn rng_state(rng: &ChaCha8Rng) -> ([u8; 32], u128) {
    (rng.get_seed(), rng.get_word_pos())
}

/// The RNG [`rng_state`] saved.
pub(crate) fn rng_from(state: ([u8; 32], u128)) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::from_seed(state.0);
    rng.set_word_pos(state.1);
    rng
}

/// Saves `trainer` (with `wall_s` of training so far) into `dir`.
pub fn save(trainer: &Trainer, wall_s: f64, dir: &Path) -> Fallible<()> {
    let mut tensors = Tensors::new();
    put_learner(&mut tensors, "", &trainer.learner);
    let state = TrainState {
        config: trainer.config.clone(),
        progress: trainer.progress.clone(),
        adam_step: trainer.learner.opt.step,
        wall_s,
        rng: rng_state(&trainer.rng),
        norm: trainer.learner.norm.clone(),
        envs: trainer.envs.state(),
        held: trainer.held.clone(),
    };
    write(dir, &tensors, &state)
}

/// Whether `dir` holds a checkpoint.
pub fn exists(dir: &Path) -> bool {
    dir.join(STATE_FILE).is_file() && dir.join(TENSORS_FILE).is_file()
}

/// Loads the checkpoint in `dir` into a freshly built `trainer` of the same configuration;
/// returns the wall time trained so far.
pub fn load(trainer: &mut Trainer, dir: &Path) -> Fallible<f64> {
    let (state, tensors, path) = read(dir, |s: &TrainState| {
        continues(&trainer.config, &s.config, dir)
    })?;
    take_learner(&tensors, "", &mut trainer.learner, state.adam_step, &path)?;
    trainer.progress = state.progress;
    trainer.rng = rng_from(state.rng);
    trainer.learner.norm = state.norm;
    trainer.envs.restore(state.envs)?;
    if !trainer.held.is_empty() {
        trainer.held = state.held;
    }
    Ok(state.wall_s)
}

/// Starts a fresh `trainer` from the policy weights and observation statistics of the
/// checkpoint in `dir`, an earlier stage's ([`TrainConfig::start_from`]); its optimiser,
/// counters and sampling stay fresh. Returns the earlier stage's steps and wall time.
pub fn start_from(trainer: &mut Trainer, dir: &Path) -> Fallible<(u64, f64)> {
    let (state, tensors, path) = read(dir, |s: &TrainState| {
        match trainer.config.cannot_start_from(&s.config) {
            None => Ok(()),
            Some(field) => Err(LearnError::StageMismatch {
                dir: dir.to_path_buf(),
                field,
            }),
        }
    })?;
    trainer
        .learner
        .net
        .params
        .load(&tensors)
        .map_err(tensors_error(&path))?;
    trainer.learner.norm = state.norm;
    let steps = state.progress.steps + state.progress.earlier_steps;
    Ok((steps, state.wall_s))
}
