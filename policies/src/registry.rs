//! The agent registry: turns an agent's name (`naive-drive`, `random`, …) into a fresh,
//! runnable [`Policy`].
//!
//! Every agent comes from one table, a [`Registry`]: the built-ins, then one agent per model
//! card in a models directory, so a trained model becomes an agent by its card, without code.
//! A registry scans its directory and loads the cards once, when it is opened; the process's
//! own, [`Registry::bundled`], is opened on first use over [`models_dir`].
//!
//! A `flat` card is the agent itself; a `master` card runs over the skills its `skills` map
//! names (skill cards or `scripted`); a `skill` card runs in its slot under the scripted master
//! with the other two skills scripted; three skill cards `PREFIX-clamp-drive`,
//! `PREFIX-enter-turn` and `PREFIX-exit-turn` also run together under the scripted master as
//! `PREFIX-skills`.

use crate::baselines::{NaiveDrive, RandomPolicy};
use crate::executor::{Hierarchical, SkillSet};
use crate::goal_stop::GoalStop;
use crate::onnx::card::DepthSize;
use crate::onnx::{self, Discovered, ModelCard, OnnxError, OnnxPolicy, Role, SkillSource};
use crate::policy::{Policy, PolicyError};
use crate::skill::Skill;
use pirate_sim::env::{EnvConfig, Frame, StateSet};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Environment variable naming the directory whose model cards become agents.
pub const MODELS_DIR_VAR: &str = "PIRATE_MODELS_DIR";

/// The models directory: `$PIRATE_MODELS_DIR` if set, else `policies/models/`.
pub fn models_dir() -> PathBuf {
    std::env::var_os(MODELS_DIR_VAR)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("models"))
}

/// Why the registry could not be opened or no agent could be made.
#[derive(Debug, thiserror::Error)]
pub enum RegistryError {
    /// The models directory exists but could not be read.
    #[error("cannot open the agent registry: {0}")]
    Open(#[source] OnnxError),
    /// No agent has this name.
    #[error("unknown agent `{name}`; known agents: {}", known.join(", "))]
    UnknownAgent {
        /// The name asked for.
        name: String,
        /// Every registered name.
        known: Vec<String>,
    },
    /// The agent is not hierarchical, so it has no skills a human master could pick from.
    #[error("agent `{name}` is not hierarchical: it has no skills to pick from")]
    NotHierarchical {
        /// The agent's name.
        name: String,
    },
    /// The agent exists but could not be built (e.g. its model failed to load).
    #[error("agent `{name}`: {source}")]
    Build {
        /// The agent's name.
        name: String,
        /// What went wrong.
        source: PolicyError,
    },
}

/// What kind of agent a registry entry is, for listing agents in groups.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AgentGroup {
    /// Needs no files: the scripted expert and the baselines.
    BuiltIn,
    /// A learned flat policy (one model, Table I modes).
    Flat,
    /// A learned master over skills (a master card).
    Hierarchical,
    /// Learned skills under the scripted master: one (the other two scripted), or a set of
    /// three (`PREFIX-skills`).
    Skill,
}

/// A registered agent's name and what it does.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AgentInfo {
    /// The name `agent` takes.
    pub name: String,
    /// What kind of agent it is.
    pub group: AgentGroup,
    /// One line saying what the agent does.
    pub description: String,
    /// Whether it runs skills under a master, so a human can be the master instead.
    pub hierarchical: bool,
    /// The observations it reads (built-ins: kinematic; a model: its card's).
    pub state_set: StateSet,
    /// The frame of its kinematic poses (built-ins: world; a model: its card's).
    pub frame: Frame,
    /// The depth image size of a visual model (absent: the env default).
    pub depth: Option<DepthSize>,
}

impl AgentInfo {
    /// The environment configuration the agent runs in: `base` with the agent's state set and
    /// depth image size.
    pub fn env_config(&self, base: EnvConfig) -> EnvConfig {
        let mut config = EnvConfig {
            state_set: self.state_set,
            frame: self.frame,
            ..base
        };
        if let Some(d) = self.depth {
            config.camera.width = d.width;
            config.camera.height = d.height;
        }
        config
    }
}

/// Builds a fresh instance of one agent.
type Constructor = Box<dyn Fn() -> Result<Box<dyn Policy>, PolicyError> + Send + Sync>;

/// Builds a fresh set of a hierarchical agent's skills.
type SkillsConstructor = Box<dyn Fn() -> Result<SkillSet, PolicyError> + Send + Sync>;

/// One row of the catalogue.
struct Entry {
    info: AgentInfo,
    make: Constructor,
    skills: Option<SkillsConstructor>,
}

impl Entry {
    fn new(
        name: &str,
        description: &str,
        make: impl Fn() -> Result<Box<dyn Policy>, PolicyError> + Send + Sync + 'static,
    ) -> Self {
        Self {
            info: AgentInfo {
                name: name.to_string(),
                group: AgentGroup::BuiltIn,
                description: description.to_string(),
                hierarchical: false,
                state_set: StateSet::Kinematic,
                frame: Frame::World,
                depth: None,
            },
            make: Box::new(make),
            skills: None,
        }
    }

    /// The entry with the skills its master runs, for a human master.
    fn with_skills(
        mut self,
        skills: impl Fn() -> Result<SkillSet, PolicyError> + Send + Sync + 'static,
    ) -> Self {
        self.info.hierarchical = true;
        self.skills = Some(Box::new(skills));
        self
    }
}

/// The built-in agents, which need no files.
fn builtins() -> Vec<Entry> {
    vec![
        Entry::new(
            "scripted",
            "rule-based master over the scripted Clamp Drive, Enter Turn and Exit Turn experts \
             (privileged state)",
            || Ok(Box::new(crate::scripted::agent())),
        )
        .with_skills(|| Ok(Skill::ALL.map(crate::scripted::skill))),
        Entry::new(
            "naive-drive",
            "clamps both Vs and drives all wheels forward, never turns",
            || Ok(Box::new(NaiveDrive)),
        ),
        Entry::new(
            "random",
            "uniform random actions in [-1, 1], Table I modes, seeded per episode",
            || Ok(Box::new(RandomPolicy::default())),
        ),
    ]
}

/// One agent per valid model card in `dir` (none if the directory does not exist). Cards
/// that fail to parse or lack their model are left out ([`onnx::discover`] names them).
fn model_agents(dir: &Path) -> Result<Vec<Entry>, OnnxError> {
    if !dir.exists() {
        return Ok(Vec::new());
    }
    let found: Vec<Discovered> = onnx::discover(dir)?
        .into_iter()
        .filter_map(Result::ok)
        .collect();
    let under_rules = rule_master_entries(&found);
    Ok(found
        .into_iter()
        .map(|d| model_entry(d, dir.to_path_buf()))
        .chain(under_rules)
        .collect())
}

/// Suffix of the agent that runs a set of three learned skills under the rule-based master.
pub const UNDER_RULES_SUFFIX: &str = "-skills";

/// For every prefix `P` with the three skill cards `P-clamp-drive`, `P-enter-turn` and
/// `P-exit-turn` (each its own skill, all reading the same observation), the agent
/// `P-skills`: the rule-based master over those learned skills, to see the skills work
/// together before a master is trained over them.
fn rule_master_entries(found: &[Discovered]) -> Vec<Entry> {
    let card = |name: &str, skill: Skill| {
        found.iter().find(|d| {
            d.card.name == name && d.card.role == Role::Skill && d.card.skill == Some(skill)
        })
    };
    found
        .iter()
        .filter_map(|d| {
            let prefix = d
                .card
                .name
                .strip_suffix(&format!("-{}", Skill::ClampDrive.name()))?;
            let [a, b, c] = Skill::ALL.map(|s| card(&format!("{prefix}-{}", s.name()), s));
            let cards = [a?, b?, c?];
            let layout = |d: &Discovered| (d.card.state_set, d.card.frame, d.card.depth_size());
            if cards.iter().any(|d| layout(d) != layout(cards[0])) {
                return None;
            }
            let paths = cards.map(|d| d.card_path.clone());
            let skills = move || {
                skill_set(|s| onnx::load_policy(&paths[s.index()]).map(|p| stopping_at_goal(s, p)))
                    .map_err(|e| PolicyError::Other(e.to_string()))
            };
            let make_skills = skills.clone();
            let name = format!("{prefix}{UNDER_RULES_SUFFIX}");
            let description = format!(
                "rule-based master over the learned skills {prefix}-clamp-drive, \
                 {prefix}-enter-turn and {prefix}-exit-turn"
            );
            let mut entry = Entry::new(&name, &description, move || {
                Ok(Box::new(Hierarchical::new(
                    Box::new(crate::scripted::ScriptedMaster::default()),
                    make_skills()?,
                )) as Box<dyn Policy>)
            });
            (entry.info.state_set, entry.info.frame, entry.info.depth) = layout(cards[0]);
            entry.info.group = AgentGroup::Skill;
            Some(entry.with_skills(skills))
        })
        .collect()
}

/// The catalogue row for one discovered model.
fn model_entry(d: Discovered, dir: PathBuf) -> Entry {
    let card = d.card;
    let description = format!(
        "ONNX {} model, {:?} state, trained {} steps (seed {}): {}",
        card.role, card.state_set, card.training.steps, card.training.seed, card.training.command
    );
    let name = card.name.clone();
    let card_path = d.card_path;
    let hierarchical = card.role != Role::Flat;
    let group = match card.role {
        Role::Flat => AgentGroup::Flat,
        Role::Master => AgentGroup::Hierarchical,
        Role::Skill => AgentGroup::Skill,
    };
    let (skills_card, skills_path, skills_dir) = (card.clone(), card_path.clone(), dir.clone());
    let (state_set, frame, depth) = (card.state_set, card.frame, card.depth_size());
    let mut entry = Entry::new(&name, &description, move || {
        build_model_agent(&card, &card_path, &dir).map_err(|e| PolicyError::Other(e.to_string()))
    });
    entry.info.state_set = state_set;
    entry.info.frame = frame;
    entry.info.depth = depth;
    entry.info.group = group;
    if hierarchical {
        entry.with_skills(move || {
            model_skills(&skills_card, &skills_path, &skills_dir)
                .map_err(|e| PolicyError::Other(e.to_string()))
        })
    } else {
        entry
    }
}

/// The skills a `master` or `skill` card runs: a master's from its `skills` map, a skill
/// card's in its slot with the other two scripted.
fn model_skills(card: &ModelCard, card_path: &Path, dir: &Path) -> Result<SkillSet, OnnxError> {
    match card.role {
        Role::Master => skill_set(|s| match card.skill_source(s) {
            Some(SkillSource::Card(name)) => {
                let path = dir.join(format!("{name}.json"));
                let policy = OnnxPolicy::load(&path)?;
                let skill_frame = policy.card().frame;
                if skill_frame != card.frame {
                    return Err(OnnxError::SkillFrame {
                        master: card_path.to_path_buf(),
                        skill: path,
                        frame: card.frame,
                        skill_frame,
                    });
                }
                Ok(stopping_at_goal(s, Box::new(policy)))
            }
            _ => Ok(crate::scripted::skill(s)),
        }),
        _ => skill_set(|s| {
            if Some(s) == card.skill {
                onnx::load_policy(card_path).map(|p| stopping_at_goal(s, p))
            } else {
                Ok(crate::scripted::skill(s))
            }
        }),
    }
}

/// A learned `skill` that hands back control where its hand-off goal is reached or the rules
/// take control from it.
fn stopping_at_goal(skill: Skill, policy: Box<dyn Policy>) -> Box<dyn Policy> {
    Box::new(GoalStop::new(skill, policy))
}

/// Builds the agent a card describes, loading every model it needs.
fn build_model_agent(
    card: &ModelCard,
    card_path: &Path,
    dir: &Path,
) -> Result<Box<dyn Policy>, OnnxError> {
    match card.role {
        Role::Flat => onnx::load_policy(card_path),
        Role::Master => Ok(Box::new(Hierarchical::new(
            onnx::load_master(card_path)?,
            model_skills(card, card_path, dir)?,
        ))),
        Role::Skill => Ok(Box::new(Hierarchical::new(
            Box::new(crate::scripted::ScriptedMaster::default()),
            model_skills(card, card_path, dir)?,
        ))),
    }
}

/// One policy per skill, in [`Skill::ALL`] order, from `make`.
fn skill_set(
    mut make: impl FnMut(Skill) -> Result<Box<dyn Policy>, OnnxError>,
) -> Result<[Box<dyn Policy>; 3], OnnxError> {
    let [a, b, c] = Skill::ALL;
    Ok([make(a)?, make(b)?, make(c)?])
}

/// The agents there are: the built-ins, then one per valid model card of a models directory,
/// which is scanned and whose cards are loaded once, when the registry is opened.
pub struct Registry {
    entries: Vec<Entry>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list()
            .entries(self.entries.iter().map(|e| &e.info.name))
            .finish()
    }
}

impl Registry {
    /// The built-in agents and the models of `dir` (only the built-ins if `dir` does not
    /// exist); a model named like a built-in is left out. This is the one place new sources
    /// of agents are added.
    pub fn open(dir: impl AsRef<Path>) -> Result<Self, RegistryError> {
        let models = model_agents(dir.as_ref()).map_err(RegistryError::Open)?;
        let mut entries = builtins();
        let builtin_names: Vec<String> = entries.iter().map(|e| e.info.name.clone()).collect();
        entries.extend(
            models
                .into_iter()
                .filter(|e| !builtin_names.contains(&e.info.name)),
        );
        Ok(Self { entries })
    }

    /// The process's registry over [`models_dir`], opened on first use. If the directory
    /// cannot be read, it holds the built-ins only (and says why in the log).
    pub fn bundled() -> &'static Registry {
        static BUNDLED: OnceLock<Registry> = OnceLock::new();
        BUNDLED.get_or_init(|| {
            Self::open(models_dir()).unwrap_or_else(|e| {
                tracing::warn!("{e}; only the built-in agents are available");
                Self {
                    entries: builtins(),
                }
            })
        })
    }

    /// The entry called `name`; an unknown name lists the known ones.
    fn entry(&self, name: &str) -> Result<&Entry, RegistryError> {
        self.entries
            .iter()
            .find(|e| e.info.name == name)
            .ok_or_else(|| RegistryError::UnknownAgent {
                name: name.to_string(),
                known: self.names(),
            })
    }

    /// A fresh instance of the agent called `name`; an unknown name lists the known ones.
    pub fn agent(&self, name: &str) -> Result<Box<dyn Policy>, RegistryError> {
        (self.entry(name)?.make)().map_err(|source| RegistryError::Build {
            name: name.to_string(),
            source,
        })
    }

    /// Fresh skills of the hierarchical agent called `name`, for a human master to pick from.
    pub fn skills(&self, name: &str) -> Result<SkillSet, RegistryError> {
        let make =
            self.entry(name)?
                .skills
                .as_ref()
                .ok_or_else(|| RegistryError::NotHierarchical {
                    name: name.to_string(),
                })?;
        make().map_err(|source| RegistryError::Build {
            name: name.to_string(),
            source,
        })
    }

    /// What the agent called `name` is and reads; an unknown name lists the known ones.
    pub fn info(&self, name: &str) -> Result<&AgentInfo, RegistryError> {
        Ok(&self.entry(name)?.info)
    }

    /// The names of every registered agent, in listing order.
    pub fn names(&self) -> Vec<String> {
        self.entries.iter().map(|e| e.info.name.clone()).collect()
    }

    /// Every registered agent with its description, in listing order.
    pub fn list(&self) -> Vec<AgentInfo> {
        self.entries.iter().map(|e| e.info.clone()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::onnx::testing::*;
    use crate::policy::Context;
    use pirate_sim::env::{Env, EnvConfig};
    use pirate_sim::scenario;

    /// A kinematic master card with scripted Clamp Drive and Enter Turn and the skill card
    /// `exit` as its Exit Turn.
    fn master_card(name: &str, exit: &str) -> ModelCard {
        let mut master = kinematic_card(name, Role::Master, None);
        master.skills = Some(
            [
                ("clamp-drive", "scripted"),
                ("enter-turn", "scripted"),
                ("exit-turn", exit),
            ]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
        );
        master
    }

    /// The first command of `registry`'s agent `name` on `straight-2m` (kinematic, world frame).
    fn first_command(registry: &Registry, name: &str) -> crate::policy::Command {
        let sc = scenario::find("straight-2m").unwrap();
        let mut env = Env::new(sc, EnvConfig::default()).unwrap();
        let (obs, _) = env.reset(0);
        let mut agent = registry.agent(name).unwrap();
        agent.reset(0);
        agent
            .act(&Context {
                obs: &obs,
                env: &env,
            })
            .unwrap()
    }

    #[test]
    fn model_cards_in_the_models_directory_become_agents() {
        let dir = TempDir::new("registry");
        let lin = Linear::new(90, 12, 3);
        write_pair(
            dir.path(),
            &kinematic_card("tiny-flat", Role::Flat, None),
            &policy_model(90, &lin, &lin),
        );
        write_pair(
            dir.path(),
            &kinematic_card("tiny-exit", Role::Skill, Some(Skill::ExitTurn)),
            &policy_model(90, &lin, &lin),
        );
        let master = master_card("tiny-master", "tiny-exit");
        write_pair(
            dir.path(),
            &master,
            &master_model(90, &Linear::new(90, 3, 4)),
        );
        write_card(dir.path(), &kinematic_card("no-model", Role::Flat, None));

        let registry = Registry::open(dir.path()).unwrap();
        let listed = registry.list();
        let names: Vec<&str> = listed.iter().map(|a| a.name.as_str()).collect();
        for n in ["tiny-flat", "tiny-exit", "tiny-master"] {
            assert!(names.contains(&n), "{n} missing from {names:?}");
        }
        assert!(!names.contains(&"no-model"));
        let group = |n: &str| listed.iter().find(|a| a.name == n).map(|a| a.group);
        assert_eq!(group("scripted"), Some(AgentGroup::BuiltIn));
        assert_eq!(group("tiny-flat"), Some(AgentGroup::Flat));
        assert_eq!(group("tiny-exit"), Some(AgentGroup::Skill));
        assert_eq!(group("tiny-master"), Some(AgentGroup::Hierarchical));
        let flat = listed.iter().find(|a| a.name == "tiny-flat").unwrap();
        assert!(
            flat.description.contains("ONNX flat"),
            "{}",
            flat.description
        );

        for n in ["tiny-flat", "tiny-exit", "tiny-master"] {
            let cmd = first_command(&registry, n);
            assert!(cmd.action().iter().all(|a| a.is_finite()), "{n}: {cmd:?}");
        }
        assert!(registry.skills("tiny-master").is_ok());
        assert!(registry.skills("tiny-exit").is_ok());
        let flat_skills = registry.skills("tiny-flat").err().map(|e| e.to_string());
        assert!(
            flat_skills
                .as_deref()
                .is_some_and(|e| e.contains("not hierarchical")),
            "{flat_skills:?}"
        );
        assert!(listed
            .iter()
            .any(|a| a.name == "tiny-master" && a.hierarchical));
        assert!(listed
            .iter()
            .any(|a| a.name == "tiny-flat" && !a.hierarchical));
        let err = registry
            .agent("no-model")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains("unknown agent"), "{err}");
    }

    #[test]
    fn a_master_and_its_skill_cards_must_share_a_frame() {
        let dir = TempDir::new("registry-frames");
        let lin = Linear::new(89, 12, 3);
        let mut skill = kinematic_card("robot-exit", Role::Skill, Some(Skill::ExitTurn));
        (skill.frame, skill.obs_len) = (Frame::Robot, 89);
        write_pair(dir.path(), &skill, &policy_model(89, &lin, &lin));
        let master = master_card("world-master", "robot-exit");
        write_pair(
            dir.path(),
            &master,
            &master_model(90, &Linear::new(90, 3, 4)),
        );
        let registry = Registry::open(dir.path()).unwrap();
        let info = registry.list();
        let robot = info.iter().find(|a| a.name == "robot-exit").unwrap();
        assert_eq!(robot.frame, Frame::Robot);
        assert_eq!(robot.env_config(EnvConfig::default()).frame, Frame::Robot);
        assert!(registry.agent("robot-exit").is_ok());
        let err = registry.agent("world-master").err().map(|e| e.to_string());
        let err = err.unwrap_or_default();
        assert!(
            err.contains("robot-exit.json") && err.contains("robot frame, the master the world"),
            "{err}"
        );
    }

    #[test]
    fn three_skill_cards_of_one_prefix_also_run_together_under_the_rules() {
        let dir = TempDir::new("registry-skill-sets");
        let lin = Linear::new(90, 12, 6);
        let skill_card = |name: String, skill| {
            write_pair(
                dir.path(),
                &kinematic_card(&name, Role::Skill, Some(skill)),
                &policy_model(90, &lin, &lin),
            );
        };
        for s in Skill::ALL {
            skill_card(format!("set-{}", s.name()), s);
        }
        // A set with one skill in the wrong slot is no set.
        skill_card("odd-clamp-drive".into(), Skill::ClampDrive);
        skill_card("odd-enter-turn".into(), Skill::ExitTurn);
        skill_card("odd-exit-turn".into(), Skill::ExitTurn);
        let registry = Registry::open(dir.path()).unwrap();
        let names = registry.names();
        assert!(names.contains(&"set-skills".to_string()), "{names:?}");
        assert!(!names.contains(&"odd-skills".to_string()), "{names:?}");
        let info = registry.info("set-skills").unwrap();
        assert!(info.hierarchical && info.group == AgentGroup::Skill);
        assert!(info.description.contains("set-enter-turn"), "{info:?}");
        assert!(registry.skills("set-skills").is_ok());
        let cmd = first_command(&registry, "set-skills");
        assert_eq!(
            cmd.skill,
            Some(Skill::ClampDrive),
            "the rules start with Clamp Drive"
        );
        assert!(cmd.action().iter().all(|a| a.is_finite()), "{cmd:?}");
    }

    #[test]
    fn a_registry_reads_its_directory_once_when_opened() {
        let dir = TempDir::new("registry-once");
        let lin = Linear::new(90, 12, 5);
        let model = policy_model(90, &lin, &lin);
        write_pair(
            dir.path(),
            &kinematic_card("early", Role::Flat, None),
            &model,
        );
        let registry = Registry::open(dir.path()).unwrap();
        write_pair(
            dir.path(),
            &kinematic_card("late", Role::Flat, None),
            &model,
        );
        let names = registry.names();
        assert!(names.contains(&"early".to_string()), "{names:?}");
        assert!(!names.contains(&"late".to_string()), "{names:?}");
        assert!(Registry::open(dir.path())
            .unwrap()
            .names()
            .contains(&"late".to_string()));

        let missing = Registry::open(dir.path().join("nope")).unwrap();
        assert_eq!(missing.names(), ["scripted", "naive-drive", "random"]);
        let not_a_dir = dir.path().join("early.json");
        let err = Registry::open(&not_a_dir).unwrap_err().to_string();
        assert!(
            err.contains("cannot open the agent registry") && err.contains("early.json"),
            "{err}"
        );
    }

    #[test]
    fn every_listed_name_builds_and_names_are_unique() {
        let registry = Registry::bundled();
        let names = registry.names();
        assert!(names.contains(&"naive-drive".to_string()));
        assert!(names.contains(&"random".to_string()));
        for (i, n) in names.iter().enumerate() {
            assert!(!names[..i].contains(n), "duplicate agent {n}");
            assert!(registry.agent(n).is_ok(), "{n} does not build");
        }
        assert!(registry.list().iter().all(|a| !a.description.is_empty()));
        assert!(registry.skills("scripted").is_ok());
        assert!(registry
            .list()
            .iter()
            .any(|a| a.name == "scripted" && a.hierarchical));
        assert!(registry.skills("naive-drive").is_err());
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let err = Registry::bundled()
            .agent("no-such-agent")
            .err()
            .expect("unknown agent is an error");
        let text = err.to_string();
        assert!(text.contains("`no-such-agent`"), "{text}");
        assert!(
            text.contains("naive-drive") && text.contains("random"),
            "{text}"
        );
    }
}
