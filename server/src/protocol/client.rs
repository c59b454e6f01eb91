//! Inbound WebSocket messages: what a viewer sends, and [`parse_client_message`], the one
//! place they are checked.

use super::error::check_speed;
pub use super::error::ProtocolError;
use super::MAX_MESSAGE_BYTES;
use pirate_policies::skill::Skill;
use pirate_sim::robot::{ACTUATOR_NAMES, NUM_ACTUATORS};
use serde::{Deserialize, Serialize};

/// A message from a viewer to the session, tagged by `type`.
///
/// Deserializing (also through `serde_json::from_str`) applies the same checks as
/// [`parse_client_message`] except the size limit, so a value of this type is always valid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "type",
    rename_all = "snake_case",
    deny_unknown_fields,
    try_from = "WireMessage"
)]
pub enum ClientMessage {
    /// Drive the robot: one value in [-1, 1] per actuator, in `ACTUATOR_NAMES` order
    /// (`w1..w6, J1..J6`). Applied from the next control step and held until the next one.
    Action {
        /// The action, in action order.
        action: [f32; NUM_ACTUATORS],
    },
    /// Pick the skill a hierarchical agent runs (when the human is its master); one of
    /// `clamp-drive`, `enter-turn`, `exit-turn`.
    Skill {
        /// The skill (its kebab-case name on the wire, as everywhere).
        skill: Skill,
    },
    /// Pause, resume, reset or single-step the session.
    Control {
        /// What to do.
        command: ControlCommand,
    },
    /// Change the simulation speed (× real time, within [0.1, 16]).
    Speed {
        /// The speed factor.
        factor: f64,
    },
    /// Ask to become the session's driver.
    TakeControl,
    /// Give up driving the session.
    ReleaseControl,
}

/// A session control command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlCommand {
    /// Stop advancing the simulation (frames keep coming, with status `paused`).
    Pause,
    /// Continue after a pause.
    Resume,
    /// Start a new episode with the session's seed.
    Reset,
    /// Advance one control step while paused.
    Step,
}

impl ClientMessage {
    /// Whether the message drives the session (action, skill, control, speed): only the
    /// viewer holding control may send these; `take_control` and `release_control` are open
    /// to every viewer.
    pub fn is_driving(&self) -> bool {
        !matches!(
            self,
            ClientMessage::TakeControl | ClientMessage::ReleaseControl
        )
    }

    /// The skill of a `skill` message.
    pub fn skill(&self) -> Option<Skill> {
        match self {
            ClientMessage::Skill { skill } => Some(*skill),
            _ => None,
        }
    }

    /// The message as JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("client messages always serialize")
    }
}

/// The shape of a client message as it arrives, before the semantic checks: the action is
/// read as any number of doubles so a wrong length can be reported as such.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum WireMessage {
    Action { action: Vec<f64> },
    Skill { skill: String },
    Control { command: ControlCommand },
    Speed { factor: f64 },
    TakeControl {},
    ReleaseControl {},
}

impl TryFrom<WireMessage> for ClientMessage {
    type Error = ProtocolError;

    fn try_from(wire: WireMessage) -> Result<Self, ProtocolError> {
        Ok(match wire {
            WireMessage::Action { action } => ClientMessage::Action {
                action: check_action(&action)?,
            },
            WireMessage::Skill { skill } => {
                let Some(skill) = Skill::from_name(&skill) else {
                    let names: Vec<&str> = Skill::ALL.iter().map(|s| s.name()).collect();
                    return Err(ProtocolError::BadSkill(format!(
                        "unknown skill `{}`; expected one of {}",
                        truncate(&skill, 40),
                        names.join(", ")
                    )));
                };
                ClientMessage::Skill { skill }
            }
            WireMessage::Control { command } => ClientMessage::Control { command },
            WireMessage::Speed { factor } => {
                check_speed("speed factor", factor)?;
                ClientMessage::Speed { factor }
            }
            WireMessage::TakeControl {} => ClientMessage::TakeControl,
            WireMessage::ReleaseControl {} => ClientMessage::ReleaseControl,
        })
    }
}

/// Checks an action has one finite value in [-1, 1] per actuator.
fn check_action(values: &[f64]) -> Result<[f32; NUM_ACTUATORS], ProtocolError> {
    if values.len() != NUM_ACTUATORS {
        return Err(ProtocolError::BadAction(format!(
            "action has {} values, expected {NUM_ACTUATORS}",
            values.len()
        )));
    }
    let mut action = [0.0; NUM_ACTUATORS];
    for (i, (dst, v)) in action.iter_mut().zip(values).enumerate() {
        if !(v.is_finite() && (-1.0..=1.0).contains(v)) {
            return Err(ProtocolError::BadAction(format!(
                "action[{i}] ({}) = {v} is outside [-1, 1]",
                ACTUATOR_NAMES[i]
            )));
        }
        *dst = *v as f32;
    }
    Ok(action)
}

/// At most `max` characters of `s`, with an ellipsis when cut.
fn truncate(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        Some((at, _)) => format!("{}…", &s[..at]),
        None => s.to_string(),
    }
}

/// Parses and checks one inbound WebSocket text message.
///
/// Checks, in order: the size (at most [`MAX_MESSAGE_BYTES`], code `too_large`); the JSON
/// and the message's shape (code `bad_json`, with serde's message: unknown type, missing or
/// unknown field, a number too large for a double such as `1e400`); then the values: an
/// action needs exactly 12 numbers in [-1, 1] (`bad_action`), a skill one of the three
/// skill names (`bad_skill`), a speed factor within [0.1, 16] (`bad_speed`).
pub fn parse_client_message(text: &str) -> Result<ClientMessage, ProtocolError> {
    if text.len() > MAX_MESSAGE_BYTES {
        return Err(ProtocolError::TooLarge {
            size: text.len(),
            limit: MAX_MESSAGE_BYTES,
        });
    }
    let wire: WireMessage =
        serde_json::from_str(text).map_err(|e| ProtocolError::BadJson(e.to_string()))?;
    ClientMessage::try_from(wire)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn code(text: &str) -> &'static str {
        match parse_client_message(text) {
            Ok(m) => panic!("accepted {text:?} as {m:?}"),
            Err(e) => e.code().as_str(),
        }
    }

    fn message(text: &str) -> String {
        parse_client_message(text).unwrap_err().to_string()
    }

    #[test]
    fn good_messages_of_every_type_parse() {
        let action = r#"{"type":"action","action":[1,0.5,0,0,0,-1,0,0,0.25,0,0,-0.5]}"#;
        let mut expected = [0.0; 12];
        expected[0] = 1.0;
        expected[1] = 0.5;
        expected[5] = -1.0;
        expected[8] = 0.25;
        expected[11] = -0.5;
        assert_eq!(
            parse_client_message(action).unwrap(),
            ClientMessage::Action { action: expected }
        );
        for s in Skill::ALL {
            let text = format!(r#"{{"type":"skill","skill":"{}"}}"#, s.name());
            let m = parse_client_message(&text).unwrap();
            assert_eq!(m.skill(), Some(s));
        }
        for (name, cmd) in [
            ("pause", ControlCommand::Pause),
            ("resume", ControlCommand::Resume),
            ("reset", ControlCommand::Reset),
            ("step", ControlCommand::Step),
        ] {
            let text = format!(r#"{{"type":"control","command":"{name}"}}"#);
            assert_eq!(
                parse_client_message(&text).unwrap(),
                ClientMessage::Control { command: cmd }
            );
        }
        for f in ["0.1", "1", "16", "2.5"] {
            let text = format!(r#"{{"type":"speed","factor":{f}}}"#);
            assert!(matches!(
                parse_client_message(&text).unwrap(),
                ClientMessage::Speed { .. }
            ));
        }
        assert_eq!(
            parse_client_message(r#" {"type": "take_control"} "#).unwrap(),
            ClientMessage::TakeControl
        );
        assert_eq!(
            parse_client_message(r#"{"type":"release_control"}"#).unwrap(),
            ClientMessage::ReleaseControl
        );
    }

    #[test]
    fn messages_round_trip_through_their_json() {
        let all = [
            ClientMessage::Action {
                action: [
                    0.1, -0.3, 1.0, -1.0, 0.0, 0.7, 0.2, 0.9, -0.9, 0.33, 0.5, -0.25,
                ],
            },
            ClientMessage::Skill {
                skill: Skill::ExitTurn,
            },
            ClientMessage::Control {
                command: ControlCommand::Step,
            },
            ClientMessage::Speed { factor: 4.0 },
            ClientMessage::TakeControl,
            ClientMessage::ReleaseControl,
        ];
        for m in all {
            let text = m.to_json();
            assert_eq!(parse_client_message(&text).unwrap(), m, "{text}");
            assert_eq!(serde_json::from_str::<ClientMessage>(&text).unwrap(), m);
        }
        assert_eq!(
            ClientMessage::TakeControl.to_json(),
            r#"{"type":"take_control"}"#
        );
    }

    #[test]
    fn a_wrong_action_length_says_how_many_values_came() {
        let short = r#"{"type":"action","action":[0,0,0]}"#;
        assert_eq!(code(short), "bad_action");
        assert_eq!(message(short), "action has 3 values, expected 12");
        let long = format!(r#"{{"type":"action","action":[{}]}}"#, ["0"; 13].join(","));
        assert_eq!(message(&long), "action has 13 values, expected 12");
        assert_eq!(
            message(r#"{"type":"action","action":[]}"#),
            "action has 0 values, expected 12"
        );
    }

    #[test]
    fn out_of_range_values_name_their_index_and_actuator() {
        let text = r#"{"type":"action","action":[0,0,0,0,0,0,0,1.5,0,0,0,0]}"#;
        assert_eq!(code(text), "bad_action");
        assert_eq!(message(text), "action[7] (J2) = 1.5 is outside [-1, 1]");
        let text = r#"{"type":"action","action":[-1.0001,0,0,0,0,0,0,0,0,0,0,0]}"#;
        assert_eq!(message(text), "action[0] (w1) = -1.0001 is outside [-1, 1]");
    }

    #[test]
    fn numbers_beyond_a_double_are_errors_not_infinity() {
        let text = r#"{"type":"action","action":[1e400,0,0,0,0,0,0,0,0,0,0,0]}"#;
        assert_eq!(code(text), "bad_json");
        assert!(
            message(text).contains("number out of range"),
            "{}",
            message(text)
        );
        assert_eq!(code(r#"{"type":"speed","factor":-1e400}"#), "bad_json");
        for bad in [
            "NaN",
            "Infinity",
            "-Infinity",
            "nan",
            "null",
            "\"0.5\"",
            "true",
        ] {
            let text = format!(r#"{{"type":"action","action":[{bad},0,0,0,0,0,0,0,0,0,0,0]}}"#);
            assert_eq!(code(&text), "bad_json", "{text}");
        }
    }

    #[test]
    fn skills_and_speeds_are_checked() {
        let text = r#"{"type":"skill","skill":"fly"}"#;
        assert_eq!(code(text), "bad_skill");
        assert_eq!(
            message(text),
            "unknown skill `fly`; expected one of clamp-drive, enter-turn, exit-turn"
        );
        assert_eq!(
            code(r#"{"type":"skill","skill":"ClampDrive"}"#),
            "bad_skill"
        );
        for f in ["0", "0.09", "16.01", "-1", "1e308"] {
            let text = format!(r#"{{"type":"speed","factor":{f}}}"#);
            assert_eq!(code(&text), "bad_speed", "{text}");
        }
        assert_eq!(
            message(r#"{"type":"speed","factor":20}"#),
            "speed factor 20 is outside [0.1, 16]"
        );
    }

    #[test]
    fn shape_errors_say_what_serde_says() {
        let unknown = r#"{"type":"jump"}"#;
        assert_eq!(code(unknown), "bad_json");
        assert!(
            message(unknown).contains("unknown variant `jump`"),
            "{}",
            message(unknown)
        );
        let missing = r#"{"type":"action"}"#;
        assert!(message(missing).contains("missing field `action`"));
        assert!(message(r#"{"action":[]}"#).contains("missing field `type`"));
        for extra in [
            r#"{"type":"take_control","who":"me"}"#,
            r#"{"type":"release_control","x":1}"#,
            r#"{"type":"speed","factor":1,"now":true}"#,
            r#"{"type":"skill","skill":"clamp-drive","extra":null}"#,
        ] {
            assert_eq!(code(extra), "bad_json", "{extra}");
            assert!(
                message(extra).contains("unknown field"),
                "{}",
                message(extra)
            );
        }
        assert_eq!(
            code(r#"{"type":"control","command":"explode"}"#),
            "bad_json"
        );
        for junk in [
            "",
            " ",
            "{",
            "[]",
            "null",
            "42",
            "\"action\"",
            "{}",
            "{\"type\":1}",
        ] {
            assert_eq!(code(junk), "bad_json", "{junk:?}");
        }
        assert_eq!(
            code(r#"{"type":"take_control"} {"type":"take_control"}"#),
            "bad_json"
        );
    }

    #[test]
    fn huge_payloads_are_rejected_by_size_first() {
        let big = format!(
            r#"{{"type":"skill","skill":"{}"}}"#,
            "x".repeat(MAX_MESSAGE_BYTES)
        );
        assert_eq!(code(&big), "too_large");
        assert_eq!(
            message(&big),
            format!(
                "message is {} bytes, the limit is {MAX_MESSAGE_BYTES} bytes",
                big.len()
            )
        );
        // Exactly at the limit is still parsed (and here fails for its content).
        let pad = MAX_MESSAGE_BYTES - r#"{"type":"skill","skill":""}"#.len();
        let at_limit = format!(r#"{{"type":"skill","skill":"{}"}}"#, "y".repeat(pad));
        assert_eq!(at_limit.len(), MAX_MESSAGE_BYTES);
        assert_eq!(code(&at_limit), "bad_skill");
        assert!(
            message(&at_limit).len() < 200,
            "the name is cut in the message"
        );
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        assert_eq!(code(&"[".repeat(10_000)), "too_large");
        assert_eq!(code(&"[".repeat(4_000)), "bad_json");
        let nested = format!(r#"{{"type":"action","action":{}"#, "[".repeat(4_000));
        assert!(nested.len() <= MAX_MESSAGE_BYTES);
        assert_eq!(code(&nested), "bad_json");
        let objects = r#"{"a":"#.repeat(800);
        assert_eq!(code(&objects), "bad_json");
        // Without the size check, serde_json's recursion limit still stops it.
        assert!(serde_json::from_str::<ClientMessage>(&"[".repeat(100_000)).is_err());
        assert!(serde_json::from_str::<ClientMessage>(&"{\"a\":".repeat(50_000)).is_err());
    }

    /// A valid message, or an error: never a panic, never an invalid value.
    fn check_outcome(text: &str) {
        let Ok(msg) = parse_client_message(text) else {
            return;
        };
        match &msg {
            ClientMessage::Action { action } => {
                assert!(action.iter().all(|v| (-1.0..=1.0).contains(v)), "{text}")
            }
            ClientMessage::Skill { .. } => assert!(msg.skill().is_some(), "{text}"),
            ClientMessage::Speed { factor } => assert!((0.1..=16.0).contains(factor), "{text}"),
            _ => {}
        }
        assert_eq!(parse_client_message(&msg.to_json()).unwrap(), msg, "{text}");
    }

    fn random_number(rng: &mut ChaCha8Rng) -> String {
        match rng.random_range(0..8) {
            0 => format!("{}", rng.random_range(-1.0f64..=1.0)),
            1 => format!("{}", rng.random_range(-3.0f64..3.0)),
            2 => format!("1e{}", rng.random_range(-400i32..400)),
            3 => format!(
                "-{}e{}",
                rng.random_range(0..10),
                rng.random_range(300..330)
            ),
            4 => [
                "NaN", "-0", "0.", ".5", "1e", "--1", "0x1", "+1", "1_0", "∞",
            ][rng.random_range(0..10)]
            .to_string(),
            5 => rng.random_range(-20i64..20).to_string(),
            6 => format!("{}", rng.random::<u64>()),
            _ => "9".repeat(rng.random_range(1..400)),
        }
    }

    fn random_message(rng: &mut ChaCha8Rng) -> String {
        let valid = [
            r#"{"type":"action","action":[0,0,0,0,0,0,0,0,0,0,0,0]}"#,
            r#"{"type":"skill","skill":"enter-turn"}"#,
            r#"{"type":"control","command":"reset"}"#,
            r#"{"type":"speed","factor":2}"#,
            r#"{"type":"take_control"}"#,
            r#"{"type":"release_control"}"#,
        ];
        let base = valid[rng.random_range(0..valid.len())];
        match rng.random_range(0..7) {
            0 => {
                let n = rng.random_range(0..64);
                let bytes: Vec<u8> = (0..n).map(|_| rng.random()).collect();
                String::from_utf8_lossy(&bytes).into_owned()
            }
            1 => {
                let cut = rng.random_range(0..base.len());
                base[..cut].to_string()
            }
            2 => {
                let n = rng.random_range(0..20);
                let values: Vec<String> = (0..n).map(|_| random_number(rng)).collect();
                format!(r#"{{"type":"action","action":[{}]}}"#, values.join(","))
            }
            3 => format!(r#"{{"type":"speed","factor":{}}}"#, random_number(rng)),
            4 => {
                let mut bytes = base.as_bytes().to_vec();
                for _ in 0..rng.random_range(1..4) {
                    let at = rng.random_range(0..bytes.len());
                    bytes[at] = rng.random_range(0x20..0x7f);
                }
                String::from_utf8(bytes).expect("ASCII stays UTF-8")
            }
            5 => {
                let tokens = [
                    "{",
                    "}",
                    "[",
                    "]",
                    ",",
                    ":",
                    "\"type\"",
                    "\"action\"",
                    "\"skill\"",
                    "\"speed\"",
                    "\"factor\"",
                    "\"control\"",
                    "\"command\"",
                    "null",
                    "1",
                    "\"take_control\"",
                    "\"clamp-drive\"",
                    " ",
                    "\\",
                    "\"",
                ];
                (0..rng.random_range(0..40))
                    .map(|_| tokens[rng.random_range(0..tokens.len())])
                    .collect()
            }
            _ => {
                let depth = rng.random_range(0..6000);
                let open = if rng.random() { "[" } else { "{\"a\":" };
                format!(r#"{{"type":"action","action":{}"#, open.repeat(depth))
            }
        }
    }

    #[test]
    fn five_thousand_malformed_messages_never_panic() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut accepted = 0;
        for _ in 0..5_000 {
            let text = random_message(&mut rng);
            check_outcome(&text);
            accepted += usize::from(parse_client_message(&text).is_ok());
        }
        // Some in-range actions and speeds get through; most of it is garbage.
        assert!((1..2_500).contains(&accepted), "{accepted} accepted");
    }
}
