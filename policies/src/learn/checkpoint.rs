//! Checkpoints of a run: the weights and Adam moments (safetensors), and everything else that
//! the next update depends on (JSON: counters, RNG position, observation statistics, each
//! env's running episode). Resuming from one continues the run exactly.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::config::TrainConfig;
use super::normalizer::Normalizer;
use super::ppo::{Progress, Trainer};
use super::vec_env::SlotState;

/// File of the tensors in a run directory.
pub const TENSORS_FILE: &str = "checkpoint.safetensors";
/// File of the rest of the state in a run directory.
pub const STATE_FILE: &str = "checkpoint.json";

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
}

/// Writes a file through a temporary beside it, so a crash never leaves half a checkpoint.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    write(&tmp)?;
    std::fs::rename(&tmp, path)
        .map_err(|e| format!("cannot move {} into place: {e}", tmp.display()))
}

/// Saves `trainer` (with `wall_s` of training so far) into `dir`.
pub fn save(trainer: &Trainer, wall_s: f64, dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut tensors: HashMap<String, candle_core::Tensor> = trainer.learner.net.params.tensors();
    for (k, v) in trainer.learner.opt.state() {
        tensors.insert(format!("adam.{k}"), v);
    }
    write_atomic(&dir.join(TENSORS_FILE), |p| {
        candle_core::safetensors::save(&tensors, p)
            .map_err(|e| format!("cannot write {}: {e}", p.display()))
    })?;
    let state = TrainState {
        config: trainer.config.clone(),
        progress: trainer.progress.clone(),
        adam_step: trainer.learner.opt.step,
        wall_s,
        rng: (trainer.rng.get_seed(), trainer.rng.get_word_pos()),
        norm: trainer.learner.norm.clone(),
        envs: trainer.envs.state(),
    };
    let json = serde_json::to_string(&state).map_err(|e| e.to_string())?;
    write_atomic(&dir.join(STATE_FILE), |p| {
        std::fs::write(p, json).map_err(|e| format!("cannot write {}: {e}", p.display()))
    })
}

/// Whether `dir` holds a checkpoint.
pub fn exists(dir: &Path) -> bool {
    dir.join(STATE_FILE).is_file() && dir.join(TENSORS_FILE).is_file()
}

/// Reads the state file of the checkpoint in `dir`.
pub fn read_state(dir: &Path) -> Result<TrainState, String> {
    let path: PathBuf = dir.join(STATE_FILE);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Loads the checkpoint in `dir` into a freshly built `trainer` of the same configuration;
/// returns the wall time trained so far.
pub fn load(trainer: &mut Trainer, dir: &Path) -> Result<f64, String> {
    let state = read_state(dir)?;
    if !trainer.config.continues(&state.config) {
        return Err(format!(
            "the checkpoint in {} was made with another configuration",
            dir.display()
        ));
    }
    let path = dir.join(TENSORS_FILE);
    let tensors = candle_core::safetensors::load(&path, &candle_core::Device::Cpu)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    trainer
        .learner
        .net
        .params
        .load(&tensors)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let adam: HashMap<String, candle_core::Tensor> = tensors
        .iter()
        .filter_map(|(k, v)| k.strip_prefix("adam.").map(|k| (k.to_string(), v.clone())))
        .collect();
    trainer
        .learner
        .opt
        .load(&adam, state.adam_step)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    trainer.progress = state.progress;
    let mut rng = ChaCha8Rng::from_seed(state.rng.0);
    rng.set_word_pos(state.rng.1);
    trainer.rng = rng;
    trainer.learner.norm = state.norm;
    trainer.envs.restore(state.envs)?;
    Ok(state.wall_s)
}
