//! [`EndReason`]: why an episode ended, spelled one way (snake_case) everywhere it leaves the
//! program — frames, trials, CSV, `pirate eval --json`, the browser.

use serde::{Deserialize, Serialize};

/// Why an episode ended. The text form ([`EndReason::as_str`], `Display`, serde) is the
/// snake_case code; any detail (how a simulation diverged, what a policy said) travels beside
/// it, never inside it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// The front module reached the end point.
    Success,
    /// The step limit was reached.
    StepLimit,
    /// The simulation diverged (NaN, a body outside the pipe, a bad start pose).
    Diverged,
    /// Whatever drives the environment could not act (a policy or model error).
    PolicyError,
    /// Stopped before it ended on its own: the session was ended mid-episode.
    Aborted,
}

impl EndReason {
    /// Every reason, in declaration order.
    pub const ALL: [EndReason; 5] = [
        EndReason::Success,
        EndReason::StepLimit,
        EndReason::Diverged,
        EndReason::PolicyError,
        EndReason::Aborted,
    ];

    /// The snake_case code (`success`, `step_limit`, `diverged`, `policy_error`, `aborted`).
    pub fn as_str(self) -> &'static str {
        match self {
            EndReason::Success => "success",
            EndReason::StepLimit => "step_limit",
            EndReason::Diverged => "diverged",
            EndReason::PolicyError => "policy_error",
            EndReason::Aborted => "aborted",
        }
    }

    /// The reason whose code is `code`.
    pub fn from_code(code: &str) -> Option<EndReason> {
        EndReason::ALL.into_iter().find(|r| r.as_str() == code)
    }

    /// The reason with its detail, for people: `step_limit`, `diverged (body w3 left the pipe)`.
    pub fn with_detail(self, detail: Option<&str>) -> String {
        match detail {
            Some(d) => format!("{self} ({d})"),
            None => self.to_string(),
        }
    }

    /// Whether the episode ended for good (no bootstrapping): anything but the step limit.
    pub fn is_terminal(self) -> bool {
        self != EndReason::StepLimit
    }
}

impl std::fmt::Display for EndReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_reason_is_one_snake_case_code_in_text_and_json() {
        for r in EndReason::ALL {
            let code = r.as_str();
            assert!(code.chars().all(|c| c.is_ascii_lowercase() || c == '_'));
            assert_eq!(r.to_string(), code);
            assert_eq!(serde_json::to_string(&r).unwrap(), format!("\"{code}\""));
            assert_eq!(EndReason::from_code(code), Some(r));
        }
        assert_eq!(EndReason::from_code("StepLimit"), None);
        assert_eq!(EndReason::from_code("aborted"), Some(EndReason::Aborted));
        assert_eq!(
            EndReason::Diverged.with_detail(Some("w3 left the pipe")),
            "diverged (w3 left the pipe)"
        );
        assert_eq!(EndReason::StepLimit.with_detail(None), "step_limit");
    }
}
