//! Checking an exported model as the tool will load it: the card, then the graph through
//! tract (`pirate_policies::onnx`), so an export that `pirate eval` would refuse fails at
//! export time with the loader's own message.

use std::path::Path;

use pirate_policies::onnx::{self, ModelCard, Role};

use crate::error::{guarded, Fallible};

/// Loads the model of the card at `card_path`; its role's name.
pub fn check(card_path: &Path) -> Fallible<&'static str> {
    guarded(|| {
        let card = ModelCard::load(card_path)?;
        match card.role {
            Role::Master => drop(onnx::load_master(card_path)?),
            Role::Flat | Role::Skill => drop(onnx::load_policy(card_path)?),
        }
        Ok(card.role.name())
    })
}
