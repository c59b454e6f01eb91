//! ONNX policies through tract: model cards, the model contract of `policies/ONNX.md`, and
//! the [`Policy`] / [`Master`] wrappers.
//!
//! A model is a pair `NAME.onnx` + `NAME.json` (its card). Loading checks the card against the
//! observation layout and the graph against the contract (input `obs` `[batch, obs_len]`;
//! `mean` and `log_std` `[batch, 12]` for continuous roles, `logits` `[batch, 3]` for a master)
//! before anything runs, and refuses a mismatch with a message naming the file and the
//! offending input or output.

pub mod card;
pub mod contract;
pub mod error;
pub mod graph;
pub mod master;
pub mod model;
pub mod policy;

#[cfg(any(test, feature = "test-support"))]
pub mod testing;

use std::path::{Path, PathBuf};

pub use card::{DepthSize, ModelCard, Role, SkillSource, Training};
pub use error::OnnxError;
pub use master::OnnxMaster;
pub use model::OnnxModel;
pub use policy::OnnxPolicy;

use crate::executor::Master;
use crate::policy::Policy;

/// A card found by [`discover`], with the model file beside it.
#[derive(Clone, Debug, PartialEq)]
pub struct Discovered {
    /// The card file (`NAME.json`).
    pub card_path: PathBuf,
    /// The model file (`NAME.onnx`).
    pub model_path: PathBuf,
    /// The validated card.
    pub card: ModelCard,
}

/// Every `*.json` card in `dir` (not recursive), sorted by file name: each validated and with
/// its `.onnx` present, or the error that refuses it. Models are not parsed here; load them
/// with [`load_policy`] or [`load_master`].
pub fn discover(dir: impl AsRef<Path>) -> Result<Vec<Result<Discovered, OnnxError>>, OnnxError> {
    let dir = dir.as_ref();
    let io_error = |source| OnnxError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let mut cards = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io_error)? {
        let path = entry.map_err(io_error)?.path();
        if path.is_file() && path.extension().is_some_and(|e| e == "json") {
            cards.push(path);
        }
    }
    cards.sort();
    Ok(cards
        .into_iter()
        .map(|card_path| {
            let card = ModelCard::load(&card_path)?;
            let model_path = ModelCard::model_path(&card_path);
            if !model_path.is_file() {
                return Err(OnnxError::MissingModel {
                    card: card_path,
                    model: model_path,
                });
            }
            Ok(Discovered {
                card_path,
                model_path,
                card,
            })
        })
        .collect())
}

/// Loads the continuous policy (role `flat` or `skill`) described by the card at `card_path`.
pub fn load_policy(card_path: impl AsRef<Path>) -> Result<Box<dyn Policy>, OnnxError> {
    Ok(Box::new(OnnxPolicy::load(card_path)?))
}

/// Loads the master (role `master`) described by the card at `card_path`.
pub fn load_master(card_path: impl AsRef<Path>) -> Result<Box<dyn Master>, OnnxError> {
    Ok(Box::new(OnnxMaster::load(card_path)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::executor::Hierarchical;
    use crate::policy::Context;
    use crate::skill::Skill;
    use pirate_sim::env::layout::StateSet;
    use pirate_sim::env::{Env, EnvConfig};
    use pirate_sim::scenario;
    use testing::*;

    #[test]
    fn discover_finds_cards_with_their_models() {
        let dir = TempDir::new("discover");
        let lin = Linear::new(90, 12, 1);
        let flat = kinematic_card("b-flat", Role::Flat, None);
        write_pair(dir.path(), &flat, &policy_model(90, &lin, &lin));
        let mut master = kinematic_card("a-master", Role::Master, None);
        master.notes = Some("picks by argmax".into());
        write_pair(
            dir.path(),
            &master,
            &master_model(90, &Linear::new(90, 3, 2)),
        );
        write_card(dir.path(), &kinematic_card("c-orphan", Role::Flat, None));
        std::fs::write(dir.path().join("d-bad.json"), "{ not json").unwrap();
        std::fs::write(dir.path().join("readme.txt"), "not a card").unwrap();

        let found = discover(dir.path()).unwrap();
        assert_eq!(found.len(), 4);
        let ok: Vec<&Discovered> = found.iter().filter_map(|r| r.as_ref().ok()).collect();
        assert_eq!(ok.len(), 2);
        assert_eq!(ok[0].card, master);
        assert_eq!(ok[0].model_path, dir.path().join("a-master.onnx"));
        assert_eq!(ok[1].card, flat);
        let errors: Vec<String> = found
            .iter()
            .filter_map(|r| r.as_ref().err().map(|e| e.to_string()))
            .collect();
        assert!(errors[0].contains("no model file") && errors[0].contains("c-orphan.onnx"));
        assert!(errors[1].contains("d-bad.json") && errors[1].contains("invalid JSON"));
        for d in ok {
            match d.card.role {
                Role::Master => assert!(load_master(&d.card_path).is_ok()),
                _ => assert!(load_policy(&d.card_path).is_ok()),
            }
        }
        let missing = discover(dir.path().join("nope")).unwrap_err().to_string();
        assert!(missing.contains("nope: cannot read"), "{missing}");
    }

    #[test]
    fn onnx_master_and_skills_drive_the_env() {
        let dir = TempDir::new("hierarchy");
        let mut logits = Linear::new(90, 3, 1);
        logits.w.fill(0.0);
        logits.b = vec![0.0, 2.0, 0.0];
        let mut master = kinematic_card("master", Role::Master, None);
        master.skills = Some(
            Skill::ALL
                .iter()
                .map(|s| (s.name().to_string(), s.name().to_string()))
                .collect(),
        );
        let master_path = write_pair(dir.path(), &master, &master_model(90, &logits));
        let skills = Skill::ALL.map(|skill| {
            let card = kinematic_card(skill.name(), Role::Skill, Some(skill));
            let lin = Linear::new(90, 12, skill.index());
            let path = write_pair(dir.path(), &card, &policy_model(90, &lin, &lin));
            load_policy(path).unwrap()
        });
        let mut agent = Hierarchical::new(load_master(&master_path).unwrap(), skills);
        let mut env =
            Env::new(scenario::find("straight-2m").unwrap(), EnvConfig::default()).unwrap();
        let (mut obs, _) = env.reset(0);
        agent.reset(0);
        for _ in 0..5 {
            let cmd = agent
                .act(&Context {
                    obs: &obs,
                    env: &env,
                })
                .unwrap();
            assert_eq!(cmd.skill, Some(Skill::EnterTurn));
            assert_eq!(
                &cmd.actuation.action[3..6],
                &[0.0; 3],
                "the executor masks the skill"
            );
            obs = env.step(&cmd.actuation).unwrap().obs;
        }
    }

    #[test]
    fn a_visual_model_reads_the_depth_image_too() {
        let dir = TempDir::new("visual");
        let mut card = kinematic_card("eyes", Role::Flat, None);
        card.state_set = StateSet::Visual;
        card.depth = Some(DepthSize {
            width: 8,
            height: 4,
        });
        card.obs_len = 90 + 32;
        let lin = Linear::new(122, 12, 1);
        let card_path = write_pair(dir.path(), &card, &policy_model(122, &lin, &lin));
        let mut policy = OnnxPolicy::load(&card_path).unwrap();
        let mut config = EnvConfig {
            state_set: StateSet::Visual,
            ..EnvConfig::default()
        };
        config.camera.width = 8;
        config.camera.height = 4;
        let mut env = Env::new(scenario::find("straight-2m").unwrap(), config).unwrap();
        let (obs, _) = env.reset(0);
        assert_eq!(obs.len(), 122);
        let cmd = policy
            .act(&Context {
                obs: &obs,
                env: &env,
            })
            .unwrap();
        let want = lin.apply(&obs);
        for (a, w) in cmd.action().iter().zip(&want) {
            assert!((a - w.clamp(-1.0, 1.0)).abs() < 1e-4);
        }
        let lin80 = Linear::new(90, 12, 1);
        write_model(dir.path(), "eyes", &policy_model(90, &lin80, &lin80));
        let m = OnnxPolicy::load(&card_path).unwrap_err().to_string();
        assert!(
            m.contains("input `obs` has shape [batch, 90], the contract wants [batch, 122]"),
            "{m}"
        );
    }
}
