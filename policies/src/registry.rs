//! The agent registry: turns an agent's name (`naive-drive`, `random`, …) into a fresh,
//! runnable [`Policy`].
//!
//! Every agent comes from one table, [`catalogue`]: built-ins now; model-backed agents (from a
//! models directory) are appended there, so `agent`, `names` and `list` see them at once.

use crate::baselines::{NaiveDrive, RandomPolicy};
use crate::policy::{Policy, PolicyError};

/// Why no agent could be made.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum RegistryError {
    /// No agent has this name.
    #[error("unknown agent `{name}`; known agents: {}", known.join(", "))]
    UnknownAgent {
        /// The name asked for.
        name: String,
        /// Every registered name.
        known: Vec<String>,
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

/// A registered agent's name and what it does.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AgentInfo {
    /// The name `agent` takes.
    pub name: String,
    /// One line saying what the agent does.
    pub description: String,
}

/// Builds a fresh instance of one agent.
type Constructor = Box<dyn Fn() -> Result<Box<dyn Policy>, PolicyError>>;

/// One row of the catalogue.
struct Entry {
    info: AgentInfo,
    make: Constructor,
}

impl Entry {
    fn new(
        name: &str,
        description: &str,
        make: impl Fn() -> Result<Box<dyn Policy>, PolicyError> + 'static,
    ) -> Self {
        Self {
            info: AgentInfo {
                name: name.to_string(),
                description: description.to_string(),
            },
            make: Box::new(make),
        }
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
        ),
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

/// Every agent there is, in listing order: the one place new sources of agents are added.
fn catalogue() -> Vec<Entry> {
    builtins()
}

/// A fresh instance of the agent called `name`; an unknown name lists the known ones.
pub fn agent(name: &str) -> Result<Box<dyn Policy>, RegistryError> {
    let entries = catalogue();
    match entries.iter().find(|e| e.info.name == name) {
        Some(e) => (e.make)().map_err(|source| RegistryError::Build {
            name: name.to_string(),
            source,
        }),
        None => Err(RegistryError::UnknownAgent {
            name: name.to_string(),
            known: entries.into_iter().map(|e| e.info.name).collect(),
        }),
    }
}

/// The names of every registered agent, in listing order.
pub fn names() -> Vec<String> {
    list().into_iter().map(|a| a.name).collect()
}

/// Every registered agent with its description, in listing order.
pub fn list() -> Vec<AgentInfo> {
    catalogue().into_iter().map(|e| e.info).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_name_builds_and_names_are_unique() {
        let names = names();
        assert!(names.contains(&"naive-drive".to_string()));
        assert!(names.contains(&"random".to_string()));
        for (i, n) in names.iter().enumerate() {
            assert!(!names[..i].contains(n), "duplicate agent {n}");
            assert!(agent(n).is_ok(), "{n} does not build");
        }
        assert!(list().iter().all(|a| !a.description.is_empty()));
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let err = agent("no-such-agent")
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
