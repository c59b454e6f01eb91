//! HTTP request and response bodies of the `/api` routes.

use super::controller::Controller;
use super::error::{check_speed, ErrorCode, ProtocolError};
use super::frame::SessionStatus;
use super::{
    DEFAULT_FRAME_HZ, HUMAN_CONTROLLER, MAX_BODY_BYTES, MAX_FRAME_HZ, MAX_NAME_CHARS,
    MAX_OPERATOR_CHARS,
};
use pirate_policies::registry::{AgentGroup, AgentInfo};
use pirate_sim::scenario::Scenario;
use serde::{Deserialize, Serialize};

/// What a session is for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Free driving and watching: nothing is recorded as a study trial.
    #[default]
    Free,
    /// A study trial: every episode is recorded with its operator.
    Study,
}

impl Mode {
    /// Both modes.
    pub const ALL: [Mode; 2] = [Mode::Free, Mode::Study];

    /// The snake_case code (`free`, `study`).
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Free => "free",
            Mode::Study => "study",
        }
    }

    /// The mode whose code is `code`.
    pub fn from_code(code: &str) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| m.as_str() == code)
    }
}

/// Body of `POST /api/sessions`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CreateSession {
    /// A scenario's name (see `GET /api/scenarios`).
    pub scenario: String,
    /// Episode seed; the server picks one when absent.
    #[serde(default)]
    pub seed: Option<u64>,
    /// Who drives: `human`, or an agent's name (see `GET /api/agents`).
    pub controller: String,
    /// For a hierarchical agent: the human picks the skills (`skill` messages) and the
    /// agent's skill policies drive.
    #[serde(default)]
    pub human_master: bool,
    /// `free` (default) or `study`.
    #[serde(default)]
    pub mode: Mode,
    /// Simulation speed (× real time), within [0.1, 16]; default 1.
    #[serde(default = "default_speed")]
    pub speed: f64,
    /// Who operates (recorded with study trials), at most 64 characters.
    #[serde(default)]
    pub operator: Option<String>,
    /// Frames per second sent to viewers, within (0, 60]; default 30.
    #[serde(default)]
    pub frame_hz: Option<f64>,
}

fn default_speed() -> f64 {
    1.0
}

/// Whether `s` has a control character (newlines, tabs, escapes, …).
fn has_control(s: &str) -> bool {
    s.chars().any(char::is_control)
}

impl CreateSession {
    /// A request for `scenario` driven by `controller`, with every default.
    pub fn new(scenario: &str, controller: &str) -> CreateSession {
        CreateSession {
            scenario: scenario.to_string(),
            seed: None,
            controller: controller.to_string(),
            human_master: false,
            mode: Mode::Free,
            speed: default_speed(),
            operator: None,
            frame_hz: None,
        }
    }

    /// Parses and validates a request body: at most [`MAX_BODY_BYTES`] (`too_large`), the
    /// JSON shape (`bad_json`), then [`CreateSession::validate`].
    pub fn from_json(text: &str) -> Result<CreateSession, ProtocolError> {
        if text.len() > MAX_BODY_BYTES {
            return Err(ProtocolError::TooLarge {
                size: text.len(),
                limit: MAX_BODY_BYTES,
            });
        }
        let req: CreateSession =
            serde_json::from_str(text).map_err(|e| ProtocolError::BadJson(e.to_string()))?;
        req.validate()?;
        Ok(req)
    }

    /// Checks the values: the scenario is a plain name (lowercase letters, digits, `-`, `_`:
    /// never a path; whether the server has it is up to its scenario catalog), the controller a non-empty printable name,
    /// the speed within [0.1, 16], the frame rate within (0, 60], the operator non-blank,
    /// printable and at most 64 characters, and given only when a human operates (`human`
    /// or `human_master`: an agent's session has no operator). Whether the controller names a known agent is
    /// up to the agent registry.
    pub fn validate(&self) -> Result<(), ProtocolError> {
        let sc = &self.scenario;
        if !crate::catalog::plain_name(sc) {
            return Err(ProtocolError::BadScenario(format!(
                "scenario `{}` is not a scenario name: 1 to {MAX_NAME_CHARS} lowercase \
                 letters, digits, `-` or `_`",
                sc.escape_debug()
            )));
        }
        let c = &self.controller;
        if c.trim().is_empty() || c.chars().count() > MAX_NAME_CHARS || has_control(c) {
            return Err(ProtocolError::BadController(format!(
                "controller `{}` must be `human` or an agent's name (1 to {MAX_NAME_CHARS} \
                 printable characters)",
                c.escape_debug()
            )));
        }
        check_speed("speed", self.speed)?;
        if let Some(hz) = self.frame_hz {
            if !(hz.is_finite() && hz > 0.0 && hz <= MAX_FRAME_HZ) {
                return Err(ProtocolError::BadFrameHz(format!(
                    "frame_hz {hz} is outside (0, {MAX_FRAME_HZ}]"
                )));
            }
        }
        if let Some(op) = &self.operator {
            if !self.human_master && c != HUMAN_CONTROLLER {
                return Err(ProtocolError::BadOperator(format!(
                    "the agent `{}` drives this session, so it has no operator: leave \
                     `operator` out (it goes with `human` or a `human_master` session)",
                    c.escape_debug()
                )));
            }
            let n = op.chars().count();
            if op.trim().is_empty() || n > MAX_OPERATOR_CHARS || has_control(op) {
                return Err(ProtocolError::BadOperator(format!(
                    "operator has {n} characters; it must be 1 to {MAX_OPERATOR_CHARS} \
                     printable characters, not all blank (leave it out for none)"
                )));
            }
        }
        Ok(())
    }

    /// The frame rate asked for, or [`DEFAULT_FRAME_HZ`].
    pub fn frame_hz_or_default(&self) -> f64 {
        self.frame_hz.unwrap_or(DEFAULT_FRAME_HZ)
    }
}

/// A session as listed by `GET /api/sessions` and returned by the session routes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionInfo {
    /// The session's id (used in `/api/sessions/{id}`).
    pub id: String,
    /// The scenario's name.
    pub scenario: String,
    /// The current episode's seed.
    pub seed: u64,
    /// Who drives: a human, an agent, or a human master over an agent's skills.
    pub controller: Controller,
    /// `free` or `study`.
    pub mode: Mode,
    /// Simulation speed (× real time).
    pub speed: f64,
    /// Who operates, if given.
    pub operator: Option<String>,
    /// `running`, `paused` or `ended`.
    pub status: SessionStatus,
    /// Control steps of the current episode.
    pub steps: u32,
    /// Simulated time of the current episode (s).
    pub sim_time_s: f32,
    /// Progress of the current episode: the front module's arclength (m).
    pub progress_m: f32,
    /// Episodes started in the session (the current one included).
    pub episodes: u32,
    /// WebSocket viewers connected.
    pub viewers: u32,
    /// When the session was created (ms since the Unix epoch).
    pub created_at_ms: i64,
    /// The replay of the session's latest finished episode (`GET /api/replays/{id}`), `null`
    /// before one finished or when the server records none.
    pub replay: Option<String>,
}

/// The body of every HTTP error response.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ApiError {
    /// What went wrong, for people.
    pub error: String,
    /// Machine code; the answer's HTTP status is [`ErrorCode::status`].
    pub code: ErrorCode,
}

impl ApiError {
    /// An error with machine code `code` and message `error`.
    pub fn new(code: ErrorCode, error: impl Into<String>) -> ApiError {
        ApiError {
            error: error.into(),
            code,
        }
    }
}

impl From<&ProtocolError> for ApiError {
    fn from(err: &ProtocolError) -> Self {
        ApiError::new(err.code(), err.message())
    }
}

impl From<ProtocolError> for ApiError {
    fn from(err: ProtocolError) -> Self {
        ApiError::from(&err)
    }
}

/// Body of `GET /api/health`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Health {
    /// Always `ok`.
    pub status: String,
    /// The server's version (the crate version).
    pub version: String,
}

impl Health {
    /// The health report of this build.
    pub fn ok() -> Health {
        Health {
            status: "ok".to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }
}

/// One entry of `GET /api/agents`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct AgentEntry {
    /// The name `controller` takes.
    pub name: String,
    /// One line saying what the agent does.
    pub description: String,
    /// Whether it runs skills under a master, so a session can have a human master.
    #[serde(default)]
    pub hierarchical: bool,
    /// What kind of agent it is: `built_in`, `flat`, `hierarchical` (a learned master) or
    /// `skill` (one learned skill under the scripted master).
    pub group: AgentGroup,
}

impl From<&AgentInfo> for AgentEntry {
    fn from(info: &AgentInfo) -> Self {
        AgentEntry {
            name: info.name.clone(),
            description: info.description.clone(),
            hierarchical: info.hierarchical,
            group: info.group,
        }
    }
}

/// One entry of `GET /api/scenarios`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScenarioEntry {
    /// The name `scenario` takes.
    pub name: String,
    /// What the scenario is.
    pub description: String,
    /// `static` (one network) or `dynamic` (a network drawn per seed).
    pub kind: String,
    /// One line on the network: length and bends, or the generator's ranges.
    pub summary: String,
}

impl From<&Scenario> for ScenarioEntry {
    fn from(sc: &Scenario) -> Self {
        ScenarioEntry {
            name: sc.name.clone(),
            description: sc.description.clone(),
            kind: sc.kind_name().to_string(),
            summary: sc.summary(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn code(req: &CreateSession) -> &'static str {
        req.validate().unwrap_err().code().as_str()
    }

    #[test]
    fn a_minimal_request_takes_every_default() {
        let req =
            CreateSession::from_json(r#"{"scenario":"bend-1d","controller":"human"}"#).unwrap();
        assert_eq!(req, CreateSession::new("bend-1d", "human"));
        assert_eq!(req.speed, 1.0);
        assert_eq!(req.mode, Mode::Free);
        assert_eq!(req.frame_hz_or_default(), DEFAULT_FRAME_HZ);
        let full = r#"{"scenario":"eval-5-junction","seed":3,"controller":"scripted",
            "human_master":true,"mode":"study","speed":16,"operator":"Ana","frame_hz":60}"#;
        let req = CreateSession::from_json(full).unwrap();
        assert_eq!(
            (req.seed, req.mode, req.speed),
            (Some(3), Mode::Study, 16.0)
        );
        assert_eq!(req.frame_hz_or_default(), 60.0);
    }

    #[test]
    fn scenarios_must_be_plain_names() {
        for bad in [
            "",
            "../bend-1d",
            "bend-1d.toml",
            "/etc/passwd",
            "Bend-1d",
            "bend 1d",
        ] {
            let req = CreateSession::new(bad, "human");
            assert_eq!(code(&req), "bad_scenario", "{bad:?}");
        }
        assert_eq!(
            code(&CreateSession::new(&"a".repeat(65), "human")),
            "bad_scenario"
        );
    }

    #[test]
    fn names_speeds_and_rates_are_checked() {
        let ok = CreateSession::new("bend-1d", "naive-drive");
        ok.validate().unwrap();
        for c in ["", "  ", "a\nb", &"x".repeat(MAX_NAME_CHARS + 1)] {
            let req = CreateSession {
                controller: c.to_string(),
                ..ok.clone()
            };
            assert_eq!(code(&req), "bad_controller", "{c:?}");
        }
        for (speed, good) in [(0.1, true), (16.0, true), (0.05, false), (17.0, false)] {
            let req = CreateSession {
                speed,
                ..ok.clone()
            };
            assert_eq!(req.validate().is_ok(), good, "{speed}");
        }
        assert_eq!(
            code(&CreateSession {
                speed: f64::NAN,
                ..ok.clone()
            }),
            "bad_speed"
        );
        for (hz, good) in [
            (60.0, true),
            (0.5, true),
            (0.0, false),
            (-1.0, false),
            (61.0, false),
        ] {
            let req = CreateSession {
                frame_hz: Some(hz),
                ..ok.clone()
            };
            assert_eq!(req.validate().is_ok(), good, "{hz}");
            if !good {
                assert_eq!(code(&req), "bad_frame_hz");
            }
        }
        let human = CreateSession::new("bend-1d", "human");
        let name = |s: &str| CreateSession {
            operator: Some(s.to_string()),
            ..human.clone()
        };
        name(&"é".repeat(MAX_OPERATOR_CHARS)).validate().unwrap();
        for bad in ["", " ", "tab\there", &"o".repeat(MAX_OPERATOR_CHARS + 1)] {
            assert_eq!(code(&name(bad)), "bad_operator", "{bad:?}");
        }
        let agent = CreateSession {
            operator: Some("P07".into()),
            ..ok.clone()
        };
        assert_eq!(code(&agent), "bad_operator");
        let message = agent.validate().unwrap_err().to_string();
        assert!(message.contains("`naive-drive`"), "{message}");
        let master = CreateSession {
            controller: "scripted".into(),
            human_master: true,
            ..agent
        };
        master.validate().unwrap();
    }

    #[test]
    fn bodies_are_strict_and_bounded() {
        let typo = r#"{"scenario":"bend-1d","controller":"human","sped":2}"#;
        let err = CreateSession::from_json(typo).unwrap_err();
        assert_eq!(err.code(), ErrorCode::BadJson);
        assert!(err.to_string().contains("unknown field `sped`"), "{err}");
        assert_eq!(
            CreateSession::from_json(r#"{"scenario":"bend-1d"}"#)
                .unwrap_err()
                .code(),
            ErrorCode::BadJson
        );
        assert_eq!(
            CreateSession::from_json(r#"{"scenario":"bend-1d","controller":"human","seed":-1}"#)
                .unwrap_err()
                .code(),
            ErrorCode::BadJson
        );
        let big = format!(
            r#"{{"scenario":"bend-1d","controller":"human","operator":"{}"}}"#,
            "x".repeat(MAX_BODY_BYTES)
        );
        assert_eq!(
            CreateSession::from_json(&big).unwrap_err().code(),
            ErrorCode::TooLarge
        );
    }

    #[test]
    fn errors_and_entries_convert() {
        let err = ProtocolError::BadSpeed("speed 20 is outside [0.1, 16]".into());
        let api = ApiError::from(&err);
        assert_eq!(api.code, ErrorCode::BadSpeed);
        assert_eq!(api.error, "speed 20 is outside [0.1, 16]");
        let sc = pirate_sim::scenario::find("bend-1d").unwrap();
        let entry = ScenarioEntry::from(&sc);
        assert_eq!(
            (entry.name.as_str(), entry.kind.as_str()),
            ("bend-1d", "static")
        );
        let agents = pirate_policies::registry::Registry::bundled().list();
        let first = AgentEntry::from(&agents[0]);
        assert_eq!(first.name, agents[0].name);
        assert_eq!(Health::ok().status, "ok");
        let json = serde_json::to_string(&Mode::Study).unwrap();
        assert_eq!(json, r#""study""#);
    }
}
