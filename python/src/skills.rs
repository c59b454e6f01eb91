//! The three skills a master env runs, from what Python names: `"scripted"`, a master card
//! (its `skills` map), a skill card (in its slot, the other two scripted), or one source per
//! skill — `"scripted"`, a skill card's name in the models directory, or a path to a card
//! (`.json`) or its model (`.onnx`). Each skill model is checked before the env is built: its
//! card must be a skill card for that slot, and its observation must be one the env gives.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use pirate_policies::executor::SkillSet;
use pirate_policies::onnx::card::SCRIPTED;
use pirate_policies::onnx::{self, ModelCard, Role, SkillSource};
use pirate_policies::scripted;
use pirate_policies::skill::Skill;
use pirate_sim::env::{EnvConfig, StateSet};

use crate::error::{Error, Fallible};

/// Where a master env's skills come from.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum SkillSources {
    /// `"scripted"`, or the name of (or path to) a master or skill card.
    Agent(String),
    /// One source per skill name (`clamp-drive`, `enter-turn`, `exit-turn`).
    Each(BTreeMap<String, String>),
}

/// The skills `sources` name, for an env under `env`, with model names looked up in `models`.
pub fn resolve(sources: &SkillSources, models: &Path, env: &EnvConfig) -> Fallible<SkillSet> {
    let each = match sources {
        SkillSources::Agent(name) if name == SCRIPTED => scripted_map(),
        SkillSources::Agent(name) => agent_map(name, models)?,
        SkillSources::Each(map) => checked_map(map)?,
    };
    let one = |s: Skill| one(s, &each[s.name()], models, env);
    let [a, b, c] = Skill::ALL;
    Ok([one(a)?, one(b)?, one(c)?])
}

/// Every skill scripted.
fn scripted_map() -> BTreeMap<String, String> {
    Skill::ALL
        .iter()
        .map(|s| (s.name().to_string(), SCRIPTED.to_string()))
        .collect()
}

/// The sources a master or skill card names.
fn agent_map(name: &str, models: &Path) -> Fallible<BTreeMap<String, String>> {
    let path = card_path(name, models);
    let card = ModelCard::load(&path)?;
    let mut map = scripted_map();
    match card.role {
        Role::Master => {
            for s in Skill::ALL {
                if let Some(SkillSource::Card(c)) = card.skill_source(s) {
                    let beside = path.with_file_name(format!("{c}.json"));
                    map.insert(s.name().to_string(), beside.display().to_string());
                }
            }
        }
        Role::Skill => {
            let slot = card.skill.expect("a valid skill card names its skill");
            map.insert(slot.name().to_string(), path.display().to_string());
        }
        Role::Flat => {
            return Err(Error::invalid(format!(
                "skills `{name}`: {} is a flat policy, not a master or skill card",
                path.display()
            )))
        }
    }
    Ok(map)
}

/// `map` if it names exactly the three skills.
fn checked_map(map: &BTreeMap<String, String>) -> Fallible<BTreeMap<String, String>> {
    let names: Vec<&str> = Skill::ALL.iter().map(|s| s.name()).collect();
    let keys: Vec<&str> = map.keys().map(String::as_str).collect();
    let mut want = names.clone();
    want.sort_unstable();
    if keys != want {
        return Err(Error::invalid(format!(
            "skills must name exactly {}, got {}",
            names.join(", "),
            keys.join(", ")
        )));
    }
    Ok(map.clone())
}

/// The card a source names: a path to a `.json` card or its `.onnx` model, or a card's name
/// in the models directory.
fn card_path(source: &str, models: &Path) -> PathBuf {
    let path = Path::new(source);
    match path.extension().and_then(|e| e.to_str()) {
        Some("json") => path.to_path_buf(),
        Some("onnx") => path.with_extension("json"),
        _ => models.join(format!("{source}.json")),
    }
}

/// The policy for `skill` from `source`, checked against the slot and the env.
fn one(
    skill: Skill,
    source: &str,
    models: &Path,
    env: &EnvConfig,
) -> Fallible<Box<dyn pirate_policies::Policy>> {
    if source == SCRIPTED {
        return Ok(scripted::skill(skill));
    }
    let path = card_path(source, models);
    let card = ModelCard::load(&path)?;
    let problem = if card.role != Role::Skill {
        Some(format!("is a {} card, not a skill card", card.role))
    } else if card.skill != Some(skill) {
        let other = card.skill.map_or("no", Skill::name);
        Some(format!("is a {other} skill, not {skill}"))
    } else {
        observation_problem(&card, env)
    };
    match problem {
        Some(p) => Err(Error::invalid(format!(
            "skill {skill} from `{source}`: {} {p}",
            path.display()
        ))),
        None => Ok(onnx::load_policy(&path)?),
    }
}

/// Why the env's observation cannot feed `card`'s model, if it cannot.
fn observation_problem(card: &ModelCard, env: &EnvConfig) -> Option<String> {
    let size = card.depth_size()?;
    if env.state_set == StateSet::Kinematic {
        return Some("reads the visual state set, and this env is kinematic".to_string());
    }
    let (w, h) = (env.camera.width, env.camera.height);
    (size.width != w || size.height != h).then(|| {
        format!(
            "reads a {}x{} depth image, and this env's is {w}x{h}",
            size.width, size.height
        )
    })
}
