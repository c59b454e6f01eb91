//! The episode definitions of the skill, master and HRL SIMUL environments: the repository's
//! Rust training configurations (`policies/configs/hrl-visual-*.toml`, `hrl-simul.toml`),
//! embedded and parsed as `pirate train` parses them, so a Python env has the Rust training
//! env's scenario, step limit and reward weights unless the caller overrides them.

use pirate_learn::TrainConfig;
use pirate_policies::skill::Skill;

use crate::error::Fallible;

/// The Rust training configuration of `skill` (its specialised scenario, step limit and
/// auxiliary reward).
pub fn skill(skill: Skill) -> Fallible<TrainConfig> {
    let text = match skill {
        Skill::ClampDrive => include_str!("../../policies/configs/hrl-visual-clamp-drive.toml"),
        Skill::EnterTurn => include_str!("../../policies/configs/hrl-visual-enter-turn.toml"),
        Skill::ExitTurn => include_str!("../../policies/configs/hrl-visual-exit-turn.toml"),
    };
    Ok(TrainConfig::from_toml(text)?)
}

/// The Rust training configuration of the HRL VISUAL master (its scenario and step limit).
pub fn master() -> Fallible<TrainConfig> {
    Ok(TrainConfig::from_toml(include_str!(
        "../../policies/configs/hrl-visual.toml"
    ))?)
}

/// The Rust training configuration of HRL SIMUL (its scenario and step limit).
pub fn simul() -> Fallible<TrainConfig> {
    Ok(TrainConfig::from_toml(include_str!(
        "../../policies/configs/hrl-simul.toml"
    ))?)
}
