//! Throughput of what learning and running a policy cost per step: the full PPO loop
//! (collection and update) and ONNX inference.

use pirate_policies::onnx::card::Role;
use pirate_policies::onnx::model::OnnxModel;
use pirate_policies::registry::models_dir;
use std::time::Instant;

#[cfg(feature = "train")]
/// The training configurations the loop is measured with: the paper's flat agents
/// (`policies/configs/srl-{kinematic,visual}.toml`, two environments each).
const KINEMATIC_CONFIG: &str = include_str!("../../../../policies/configs/srl-kinematic.toml");
#[cfg(feature = "train")]
const VISUAL_CONFIG: &str = include_str!("../../../../policies/configs/srl-visual.toml");

/// Environment steps per second of the whole PPO loop (collection on the config's envs and
/// the update) over `updates` updates of a fresh run of the kinematic or visual SRL config.
#[cfg(feature = "train")]
pub fn training_rate(visual: bool, updates: u32) -> anyhow::Result<f64> {
    use pirate_learn::run::trainer;
    use pirate_learn::TrainConfig;
    let text = if visual {
        VISUAL_CONFIG
    } else {
        KINEMATIC_CONFIG
    };
    let config = TrainConfig::from_toml(text)?;
    let dir = tempfile::tempdir()?;
    let (mut run, _) = trainer(&config, dir.path())?;
    let t = Instant::now();
    for _ in 0..updates {
        run.update()?;
    }
    Ok(run.steps() as f64 / t.elapsed().as_secs_f64())
}

/// Microseconds per inference of the bundled model `name` (batch 1) on a zero observation.
pub fn onnx_us(name: &str, runs: u32) -> anyhow::Result<f64> {
    let card = models_dir().join(format!("{name}.json"));
    let (_, mut model) = OnnxModel::load_card(&card, "a policy", |_: Role| true)?;
    let obs = vec![0.0f32; model.obs_len()];
    model.run(&obs)?;
    let t = Instant::now();
    for _ in 0..runs {
        model.run(&obs)?;
    }
    Ok(t.elapsed().as_secs_f64() * 1e6 / runs as f64)
}
