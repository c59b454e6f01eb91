//! [`Controller`]: who drives a session — a human, an agent, or a human as the master of a
//! hierarchical agent's skills — named one way in session summaries, frames and trials.

use super::HUMAN_CONTROLLER;
use serde::{Deserialize, Serialize};

/// Who drives a session. On the wire an object tagged by `kind` (`human`, `agent`,
/// `human_master`) with the agent's name in `agent`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Controller {
    /// A human sends the 12-D actions.
    Human,
    /// A registered agent drives.
    Agent {
        /// The agent's registry name.
        agent: String,
    },
    /// A human picks the skills a hierarchical agent's skill policies run.
    HumanMaster {
        /// The hierarchical agent's registry name.
        agent: String,
    },
}

/// The kind of a [`Controller`], as its `kind` tag and the trials' `controller_kind` column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// [`Controller::Human`].
    Human,
    /// [`Controller::Agent`].
    Agent,
    /// [`Controller::HumanMaster`].
    HumanMaster,
}

impl ControllerKind {
    /// Every kind.
    pub const ALL: [ControllerKind; 3] = [
        ControllerKind::Human,
        ControllerKind::Agent,
        ControllerKind::HumanMaster,
    ];

    /// The snake_case code (`human`, `agent`, `human_master`).
    pub fn as_str(self) -> &'static str {
        match self {
            ControllerKind::Human => "human",
            ControllerKind::Agent => "agent",
            ControllerKind::HumanMaster => "human_master",
        }
    }

    /// The kind whose code is `code`.
    pub fn from_code(code: &str) -> Option<ControllerKind> {
        ControllerKind::ALL.into_iter().find(|k| k.as_str() == code)
    }
}

impl Controller {
    /// The controller a `POST /api/sessions` body names: `controller` (`human` or an agent)
    /// and whether a human is the agent's master.
    pub fn from_request(controller: &str, human_master: bool) -> Controller {
        match (controller, human_master) {
            (HUMAN_CONTROLLER, false) => Controller::Human,
            (agent, true) => Controller::HumanMaster {
                agent: agent.to_string(),
            },
            (agent, false) => Controller::Agent {
                agent: agent.to_string(),
            },
        }
    }

    /// A controller from its kind and its `controller` name (`human` or the agent's), as the
    /// trials table stores them.
    pub fn from_parts(kind: ControllerKind, name: &str) -> Controller {
        match kind {
            ControllerKind::Human => Controller::Human,
            ControllerKind::Agent => Controller::Agent {
                agent: name.to_string(),
            },
            ControllerKind::HumanMaster => Controller::HumanMaster {
                agent: name.to_string(),
            },
        }
    }

    /// Its kind.
    pub fn kind(&self) -> ControllerKind {
        match self {
            Controller::Human => ControllerKind::Human,
            Controller::Agent { .. } => ControllerKind::Agent,
            Controller::HumanMaster { .. } => ControllerKind::HumanMaster,
        }
    }

    /// The agent's name; `human` for a human.
    pub fn name(&self) -> &str {
        match self {
            Controller::Human => HUMAN_CONTROLLER,
            Controller::Agent { agent } | Controller::HumanMaster { agent } => agent,
        }
    }
}

impl std::fmt::Display for Controller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Controller::Human => f.write_str(HUMAN_CONTROLLER),
            Controller::Agent { agent } => f.write_str(agent),
            Controller::HumanMaster { agent } => write!(f, "human master over {agent}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_names_one_controller_and_it_round_trips_tagged() {
        let cases = [
            ("human", false, Controller::Human, r#"{"kind":"human"}"#),
            (
                "scripted",
                false,
                Controller::Agent {
                    agent: "scripted".into(),
                },
                r#"{"kind":"agent","agent":"scripted"}"#,
            ),
            (
                "hrl-visual",
                true,
                Controller::HumanMaster {
                    agent: "hrl-visual".into(),
                },
                r#"{"kind":"human_master","agent":"hrl-visual"}"#,
            ),
        ];
        for (name, master, want, json) in cases {
            let c = Controller::from_request(name, master);
            assert_eq!(c, want);
            assert_eq!(serde_json::to_string(&c).unwrap(), json);
            assert_eq!(serde_json::from_str::<Controller>(json).unwrap(), c);
            assert_eq!(Controller::from_parts(c.kind(), c.name()), c);
            assert_eq!(ControllerKind::from_code(c.kind().as_str()), Some(c.kind()));
            assert_eq!(c.kind() == ControllerKind::HumanMaster, master);
        }
    }
}
