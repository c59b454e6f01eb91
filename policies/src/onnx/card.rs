//! Model cards: the JSON file `NAME.json` beside each `NAME.onnx` that says what the model is,
//! which observation it reads and how it was trained (`policies/ONNX.md`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use pirate_sim::env::layout::{kinematic_len, observation_len, Frame, StateSet};
use pirate_sim::sensors::depth::MAX_IMAGE_SIDE;
use pirate_sim::sensors::DepthCameraConfig;
use serde::{Deserialize, Serialize};

use super::error::OnnxError;
use crate::skill::Skill;

/// What a model does, which decides the outputs the contract wants from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// A flat continuous policy: all 12 actuators in the Table I modes.
    Flat,
    /// A continuous skill policy; the executor applies the skill's mask and modes.
    Skill,
    /// The high-level policy choosing among the three skills.
    Master,
}

impl Role {
    /// The role's name as written in a card.
    pub fn name(self) -> &'static str {
        match self {
            Role::Flat => "flat",
            Role::Skill => "skill",
            Role::Master => "master",
        }
    }

    /// Whether the model outputs a Gaussian over actions (`mean`, `log_std`).
    pub fn is_continuous(self) -> bool {
        matches!(self, Role::Flat | Role::Skill)
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Size of the depth image a visual model was trained on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthSize {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
}

impl DepthSize {
    /// The environment's default camera size (32×32).
    pub fn env_default() -> Self {
        let camera = DepthCameraConfig::default();
        Self {
            width: camera.width,
            height: camera.height,
        }
    }

    /// Number of pixels (`width · height`).
    pub fn pixels(self) -> usize {
        self.width * self.height
    }
}

/// How a model was produced, so that it can be produced again.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Training {
    /// The command line that trained (and exported) the model.
    pub command: String,
    /// The training run's seed.
    pub seed: u64,
    /// Environment steps the run took.
    pub steps: u64,
    /// The configuration the run used: a file path in the repository or the config text.
    pub config: String,
}

/// Where a master's skill comes from, as named in its card's `skills` map.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SkillSource {
    /// The scripted expert for that skill.
    Scripted,
    /// The skill model whose card has this name.
    Card(String),
}

/// The value of a `skills` entry that selects the scripted expert.
pub const SCRIPTED: &str = "scripted";

/// A model card (`NAME.json`), validated against the observation layout on load.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelCard {
    /// Agent name; equals the card's file stem.
    pub name: String,
    /// What the model does.
    pub role: Role,
    /// The skill a `skill` model implements (only for role `skill`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skill: Option<Skill>,
    /// The observation the model reads.
    pub state_set: StateSet,
    /// The frame of its kinematic poses (`world`, the first layout and the default for cards
    /// without the field, or `robot`); a model runs only against the layout it was trained on.
    #[serde(default)]
    pub frame: Frame,
    /// Observation length: 90 for kinematic, 90 + width·height for visual.
    pub obs_len: usize,
    /// Depth image size for visual models; absent means the env default (32×32).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<DepthSize>,
    /// How the model was produced.
    pub training: Training,
    /// For a master: skill name → skill card name or `"scripted"`, for all three skills.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skills: Option<BTreeMap<String, String>>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub notes: Option<String>,
}

impl ModelCard {
    /// Reads, parses and validates the card at `path` (its file stem must equal `name`).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, OnnxError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| OnnxError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let card_error = |problem: CardError| OnnxError::Card {
            path: path.to_path_buf(),
            problem,
        };
        let card: ModelCard =
            serde_json::from_str(&text).map_err(|e| card_error(CardError::Json(e)))?;
        card.validate().map_err(card_error)?;
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        if card.name != stem {
            return Err(card_error(CardError::NameMismatch {
                name: card.name.clone(),
                stem: stem.to_string(),
            }));
        }
        Ok(card)
    }

    /// The model file that belongs to the card at `card_path`: the same stem with `.onnx`.
    pub fn model_path(card_path: impl AsRef<Path>) -> PathBuf {
        card_path.as_ref().with_extension("onnx")
    }

    /// The depth image size the card implies (visual only): `depth` or the env default.
    pub fn depth_size(&self) -> Option<DepthSize> {
        match self.state_set {
            StateSet::Kinematic => None,
            StateSet::Visual => Some(self.depth.unwrap_or_else(DepthSize::env_default)),
        }
    }

    /// The observation length the card's state set and depth size give.
    pub fn expected_obs_len(&self) -> usize {
        observation_len(
            self.state_set,
            self.frame,
            self.depth_size().map_or(0, DepthSize::pixels),
        )
    }

    /// Where the master's `skill` comes from, if the card says (`skills` map).
    pub fn skill_source(&self, skill: Skill) -> Option<SkillSource> {
        let value = self.skills.as_ref()?.get(skill.name())?;
        Some(if value == SCRIPTED {
            SkillSource::Scripted
        } else {
            SkillSource::Card(value.clone())
        })
    }

    /// Checks the fields against each other and the observation layout; names the bad field.
    pub fn validate(&self) -> Result<(), CardError> {
        if self.name.trim().is_empty() {
            return Err(CardError::EmptyName);
        }
        match (self.role, self.skill) {
            (Role::Skill, None) => return Err(CardError::SkillMissing),
            (Role::Flat | Role::Master, Some(_)) => {
                return Err(CardError::SkillNotAllowed { role: self.role })
            }
            _ => {}
        }
        match (self.state_set, self.depth) {
            (StateSet::Kinematic, Some(_)) => return Err(CardError::DepthNotAllowed),
            (StateSet::Visual, Some(d)) => {
                for (side, value) in [("width", d.width), ("height", d.height)] {
                    if value == 0 || value > MAX_IMAGE_SIDE {
                        return Err(CardError::DepthSide { side, value });
                    }
                }
            }
            _ => {}
        }
        let want = self.expected_obs_len();
        if self.obs_len != want {
            return Err(CardError::ObsLen {
                obs_len: self.obs_len,
                frame: self.frame,
                depth: self.depth_size(),
                want,
            });
        }
        if self.training.command.trim().is_empty() {
            return Err(CardError::EmptyCommand);
        }
        if let Some(skills) = &self.skills {
            if self.role != Role::Master {
                return Err(CardError::SkillsNotAllowed { role: self.role });
            }
            if let Some(key) = skills.keys().find(|k| Skill::from_name(k).is_none()) {
                return Err(CardError::UnknownSkill { key: key.clone() });
            }
            for skill in Skill::ALL {
                match skills.get(skill.name()) {
                    None => return Err(CardError::SkillSourceMissing { skill }),
                    Some(v) if v.trim().is_empty() => {
                        return Err(CardError::SkillSourceEmpty { skill })
                    }
                    Some(_) => {}
                }
            }
        }
        Ok(())
    }
}

/// Why a model card is refused; each message names the field.
#[derive(Debug, thiserror::Error)]
pub enum CardError {
    /// The file is not a card in JSON.
    #[error("invalid JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// `name` is blank.
    #[error("`name` is empty")]
    EmptyName,
    /// `name` differs from the file's stem.
    #[error("`name` is `{name}` but the file is named `{stem}.json`; they must agree")]
    NameMismatch {
        /// The card's `name`.
        name: String,
        /// The file's stem.
        stem: String,
    },
    /// A `skill` card does not say which skill.
    #[error("role `skill` needs a `skill` field (clamp-drive, enter-turn or exit-turn)")]
    SkillMissing,
    /// A card of another role has a `skill` field.
    #[error("`skill` is only for role `skill`, this card has role `{role}`")]
    SkillNotAllowed {
        /// The card's role.
        role: Role,
    },
    /// A kinematic card has a `depth` field.
    #[error("`depth` is only for the visual state set")]
    DepthNotAllowed,
    /// A depth image side is zero or too large.
    #[error("`depth.{side}` is {value}, it must be between 1 and {MAX_IMAGE_SIDE}")]
    DepthSide {
        /// `width` or `height`.
        side: &'static str,
        /// The size given.
        value: usize,
    },
    /// `obs_len` does not match the state set and depth size.
    #[error("`obs_len` is {obs_len} but {}", obs_len_reason(*frame, *depth, *want))]
    ObsLen {
        /// The card's `obs_len`.
        obs_len: usize,
        /// The card's frame.
        frame: Frame,
        /// The depth image size of a visual card.
        depth: Option<DepthSize>,
        /// The length the state set gives.
        want: usize,
    },
    /// `training.command` is blank.
    #[error("`training.command` is empty")]
    EmptyCommand,
    /// A card of another role has a `skills` map.
    #[error("`skills` is only for role `master`, this card has role `{role}`")]
    SkillsNotAllowed {
        /// The card's role.
        role: Role,
    },
    /// The `skills` map names an unknown skill.
    #[error("`skills` has an unknown skill `{key}` (clamp-drive, enter-turn, exit-turn)")]
    UnknownSkill {
        /// The key given.
        key: String,
    },
    /// The `skills` map leaves a skill out.
    #[error("`skills` does not say where `{skill}` comes from")]
    SkillSourceMissing {
        /// The skill left out.
        skill: Skill,
    },
    /// The `skills` map gives a skill a blank source.
    #[error("`skills.{skill}` is empty")]
    SkillSourceEmpty {
        /// The skill.
        skill: Skill,
    },
}

/// Why the observation has `want` values: the state set, and the depth image of a visual one.
fn obs_len_reason(frame: Frame, depth: Option<DepthSize>, want: usize) -> String {
    let (kin, frame) = (kinematic_len(frame), frame.name());
    match depth {
        None => format!("the kinematic state set in the {frame} frame has {kin} values"),
        Some(d) => format!(
            "the visual state set in the {frame} frame with a {}×{} depth image has {kin} + {} = {want} values",
            d.width,
            d.height,
            d.pixels()
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::onnx::testing::{kinematic_card, write_card, TempDir};

    fn write(dir: &TempDir, name: &str, card: &serde_json::Value) -> PathBuf {
        let path = dir.path().join(format!("{name}.json"));
        std::fs::write(&path, serde_json::to_string_pretty(card).unwrap()).unwrap();
        path
    }

    fn message(r: Result<ModelCard, OnnxError>) -> String {
        r.expect_err("the card should be refused").to_string()
    }

    #[test]
    fn a_good_card_round_trips() {
        let dir = TempDir::new("card-good");
        let card = kinematic_card("walker", Role::Flat, None);
        let path = write_card(dir.path(), &card);
        assert_eq!(ModelCard::load(&path).unwrap(), card);
        assert_eq!(ModelCard::model_path(&path), dir.path().join("walker.onnx"));
    }

    #[test]
    fn obs_len_must_match_the_state_set() {
        let dir = TempDir::new("card-obs-len");
        let mut card = serde_json::to_value(kinematic_card("k", Role::Flat, None)).unwrap();
        card["obs_len"] = 1114.into();
        let m = message(ModelCard::load(write(&dir, "k", &card)));
        assert!(
            m.contains("k.json") && m.contains("`obs_len` is 1114"),
            "{m}"
        );
        assert!(
            m.contains("kinematic state set in the world frame has 90"),
            "{m}"
        );
        card["frame"] = "robot".into();
        card["obs_len"] = 90.into();
        let m = message(ModelCard::load(write(&dir, "k", &card)));
        assert!(m.contains("robot frame has 89"), "{m}");
        card["obs_len"] = 89.into();
        assert_eq!(
            ModelCard::load(write(&dir, "k", &card)).unwrap().frame,
            Frame::Robot
        );
        card["frame"] = "world".into();
        card["obs_len"] = 1114.into();

        card["state_set"] = "visual".into();
        assert!(ModelCard::load(write(&dir, "k", &card)).is_ok());
        card["depth"] = serde_json::json!({"width": 16, "height": 8});
        let m = message(ModelCard::load(write(&dir, "k", &card)));
        assert!(m.contains("16×8 depth image has 90 + 128 = 218"), "{m}");
        card["obs_len"] = 218.into();
        let ok = ModelCard::load(write(&dir, "k", &card)).unwrap();
        assert_eq!(
            ok.depth_size(),
            Some(DepthSize {
                width: 16,
                height: 8
            })
        );
    }

    #[test]
    fn role_skill_and_fields_are_checked() {
        let dir = TempDir::new("card-fields");
        let base = serde_json::to_value(kinematic_card("c", Role::Flat, None)).unwrap();
        type Edit = Box<dyn Fn(&mut serde_json::Value)>;
        let cases: [(&str, Edit, &str); 7] = [
            (
                "skill without skill",
                Box::new(|c| c["role"] = "skill".into()),
                "needs a `skill` field",
            ),
            (
                "flat with skill",
                Box::new(|c| c["skill"] = "enter-turn".into()),
                "`skill` is only for role `skill`",
            ),
            (
                "unknown skill",
                Box::new(|c| {
                    c["role"] = "skill".into();
                    c["skill"] = "jump".into();
                }),
                "unknown variant `jump`",
            ),
            (
                "unknown field",
                Box::new(|c| c["colour"] = "red".into()),
                "unknown field `colour`",
            ),
            (
                "depth on kinematic",
                Box::new(|c| c["depth"] = serde_json::json!({"width": 4, "height": 4})),
                "`depth` is only for the visual",
            ),
            (
                "name and file disagree",
                Box::new(|c| c["name"] = "other".into()),
                "`name` is `other` but the file is named `c.json`",
            ),
            (
                "skills on a flat card",
                Box::new(|c| c["skills"] = serde_json::json!({"clamp-drive": "scripted"})),
                "`skills` is only for role `master`",
            ),
        ];
        for (what, edit, want) in cases {
            let mut card = base.clone();
            edit(&mut card);
            let m = message(ModelCard::load(write(&dir, "c", &card)));
            assert!(m.contains("c.json") && m.contains(want), "{what}: {m}");
        }
    }

    #[test]
    fn master_skills_name_all_three() {
        let dir = TempDir::new("card-master");
        let mut card = serde_json::to_value(kinematic_card("m", Role::Master, None)).unwrap();
        card["skills"] = serde_json::json!({"clamp-drive": "scripted", "enter-turn": "enter-v1"});
        let m = message(ModelCard::load(write(&dir, "m", &card)));
        assert!(
            m.contains("does not say where `exit-turn` comes from"),
            "{m}"
        );
        card["skills"]["exit-turn"] = "scripted".into();
        let ok = ModelCard::load(write(&dir, "m", &card)).unwrap();
        assert_eq!(
            ok.skill_source(Skill::EnterTurn),
            Some(SkillSource::Card("enter-v1".into()))
        );
        assert_eq!(
            ok.skill_source(Skill::ExitTurn),
            Some(SkillSource::Scripted)
        );
    }
}
