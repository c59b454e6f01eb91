//! What one trial is: the record of a finished episode as the server hands it to the study
//! database, the stored row read back, the filter that selects rows, and the checks a trial
//! must pass before it is stored.

use crate::protocol::{Controller, ControllerKind, Mode};
use pirate_sim::env::EndReason;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A finished episode to be recorded: who drove which controller on which scenario and seed,
/// how far it got, and how long it took.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct NewTrial {
    /// The server session the episode ran in.
    pub session_id: String,
    /// The person at the controls or watching (may be empty when anonymous).
    pub operator: String,
    /// The scenario's name.
    pub scenario: String,
    /// The seed the episode was reset with.
    pub seed: u64,
    /// Who drove: a human, an agent, or a human master over an agent's skills.
    pub controller: Controller,
    /// `free` play, or a `study` run whose results count for the human-vs-agent comparison.
    pub mode: Mode,
    /// Distance travelled along the pipe, in metres.
    pub distance_m: f64,
    /// Whether the robot reached the goal.
    pub success: bool,
    /// Control steps taken.
    pub steps: u32,
    /// Simulated time, in seconds.
    pub sim_s: f64,
    /// Wall-clock time the episode took, in seconds.
    pub wall_s: f64,
    /// Operator inputs received during the episode (0 for agents).
    pub inputs: u32,
    /// Why the episode ended.
    pub end_reason: EndReason,
    /// What went wrong, when the simulation diverged or the controller failed.
    pub end_detail: Option<String>,
    /// When the episode started, in unix milliseconds.
    pub started_at_ms: i64,
    /// When the episode ended, in unix milliseconds.
    pub ended_at_ms: i64,
    /// The episode's replay (`GET /api/replays/{id}`), when the server recorded it.
    #[serde(default)]
    pub replay: Option<String>,
}

/// A recorded trial: its row id and the episode as it was recorded.
///
/// Serialized as one flat object: `{"id": 1, "session_id": ..., "scenario": ..., ...}`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Trial {
    /// The row id the database assigned; ids grow in recording order.
    pub id: i64,
    /// The recorded episode.
    #[serde(flatten)]
    pub data: NewTrial,
}

/// Which trials [`StudyDb::trials`](super::StudyDb::trials) returns: every field that is set
/// must match exactly; `limit` caps how many of the newest are returned.
///
/// Every field may be omitted when deserialized, so it can be read from a query string.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
#[serde(default)]
pub struct TrialFilter {
    /// Only the trial with this id (as an `episode_ended` message names it).
    pub id: Option<i64>,
    /// Only trials on this scenario.
    pub scenario: Option<String>,
    /// Only trials driven by this controller: `human` or the agent's name.
    pub controller: Option<String>,
    /// Only trials whose controller is of this kind.
    pub controller_kind: Option<ControllerKind>,
    /// Only trials by this operator.
    pub operator: Option<String>,
    /// Only trials recorded in this mode.
    pub mode: Option<Mode>,
    /// At most this many trials (the newest); all when unset.
    pub limit: Option<u32>,
}

/// Why a trial was refused: the offending field and what is wrong with its value.
#[derive(Error, Clone, Debug, PartialEq)]
#[error("trial field `{field}` {reason}")]
pub struct InvalidTrial {
    /// The name of the bad field, as spelled in [`NewTrial`].
    pub field: &'static str,
    /// What is wrong with it, including the value when that helps.
    pub reason: String,
}

impl NewTrial {
    /// Checks the trial can be stored: scenario and controller are named, the distances and
    /// durations are finite and non-negative.
    pub fn validate(&self) -> Result<(), InvalidTrial> {
        non_empty("scenario", &self.scenario)?;
        non_empty("controller", self.controller.name())?;
        finite_non_negative("distance_m", self.distance_m)?;
        finite_non_negative("sim_s", self.sim_s)?;
        finite_non_negative("wall_s", self.wall_s)?;
        Ok(())
    }

    /// The end reason with its detail, for people: `step_limit`, `diverged (…)`.
    pub fn reason_text(&self) -> String {
        self.end_reason.with_detail(self.end_detail.as_deref())
    }
}

fn non_empty(field: &'static str, value: &str) -> Result<(), InvalidTrial> {
    if value.trim().is_empty() {
        return Err(InvalidTrial {
            field,
            reason: "must not be empty".to_owned(),
        });
    }
    Ok(())
}

fn finite_non_negative(field: &'static str, value: f64) -> Result<(), InvalidTrial> {
    if !(value.is_finite() && value >= 0.0) {
        return Err(InvalidTrial {
            field,
            reason: format!("must be a finite non-negative number, got {value}"),
        });
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A valid trial to vary in tests.
    pub(crate) fn sample() -> NewTrial {
        NewTrial {
            session_id: "s-1".to_owned(),
            operator: "alice".to_owned(),
            scenario: "eval-5-junction".to_owned(),
            seed: 7,
            controller: Controller::Human,
            mode: Mode::Study,
            distance_m: 3.25,
            success: false,
            steps: 400,
            sim_s: 20.0,
            wall_s: 21.5,
            inputs: 57,
            end_reason: EndReason::StepLimit,
            end_detail: None,
            started_at_ms: 1_700_000_000_000,
            ended_at_ms: 1_700_000_021_500,
            replay: None,
        }
    }

    fn refused_field(t: &NewTrial) -> &'static str {
        t.validate().expect_err("the trial should be refused").field
    }

    #[test]
    fn a_sample_trial_is_valid() {
        assert_eq!(sample().validate(), Ok(()));
    }

    #[test]
    fn validation_names_the_bad_field() {
        let cases: Vec<(&str, NewTrial)> = vec![
            (
                "scenario",
                NewTrial {
                    scenario: String::new(),
                    ..sample()
                },
            ),
            (
                "scenario",
                NewTrial {
                    scenario: "  ".to_owned(),
                    ..sample()
                },
            ),
            (
                "controller",
                NewTrial {
                    controller: Controller::Agent {
                        agent: String::new(),
                    },
                    ..sample()
                },
            ),
            (
                "distance_m",
                NewTrial {
                    distance_m: -0.5,
                    ..sample()
                },
            ),
            (
                "distance_m",
                NewTrial {
                    distance_m: f64::NAN,
                    ..sample()
                },
            ),
            (
                "sim_s",
                NewTrial {
                    sim_s: f64::INFINITY,
                    ..sample()
                },
            ),
            (
                "sim_s",
                NewTrial {
                    sim_s: -1.0,
                    ..sample()
                },
            ),
            (
                "wall_s",
                NewTrial {
                    wall_s: f64::NEG_INFINITY,
                    ..sample()
                },
            ),
            (
                "wall_s",
                NewTrial {
                    wall_s: -0.001,
                    ..sample()
                },
            ),
        ];
        for (field, t) in &cases {
            assert_eq!(refused_field(t), *field, "{t:?}");
            let message = t.validate().unwrap_err().to_string();
            assert!(message.contains(&format!("`{field}`")), "{message}");
        }
    }

    #[test]
    fn zero_distances_and_durations_are_valid() {
        let t = NewTrial {
            distance_m: 0.0,
            sim_s: 0.0,
            wall_s: 0.0,
            mode: Mode::Free,
            ..sample()
        };
        assert_eq!(t.validate(), Ok(()));
    }

    #[test]
    fn a_trial_serializes_as_one_flat_object() {
        let trial = Trial {
            id: 12,
            data: sample(),
        };
        let json = serde_json::to_value(&trial).unwrap();
        assert_eq!(json["id"], 12);
        assert_eq!(json["scenario"], "eval-5-junction");
        assert_eq!(json["seed"], 7);
        assert_eq!(json["controller"]["kind"], "human");
        assert_eq!(json["mode"], "study");
        assert_eq!(json["end_reason"], "step_limit");
        assert!(json.get("data").is_none());
        let back: Trial = serde_json::from_value(json).unwrap();
        assert_eq!(back, trial);
    }

    #[test]
    fn a_filter_reads_from_a_partial_object() {
        let f: TrialFilter =
            serde_json::from_str(r#"{"controller": "human", "mode": "study", "limit": 5}"#)
                .unwrap();
        assert_eq!(
            f,
            TrialFilter {
                controller: Some("human".to_owned()),
                mode: Some(Mode::Study),
                limit: Some(5),
                ..TrialFilter::default()
            }
        );
    }
}
