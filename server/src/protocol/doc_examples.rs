//! Checks every JSON example in `server/PROTOCOL.md` against the protocol types, so the
//! document cannot drift from the code.
//!
//! An example is a ```` ```json ```` block right after a marker line
//! `<!-- example: T -->` (`[T]` for a list of `T`), or `<!-- example: invalid T code -->`
//! for a request that must be rejected with `code`.

use super::*;
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeSet;

/// The protocol document.
const DOC: &str = include_str!("../../PROTOCOL.md");

/// Fewest examples the document must have.
const MIN_EXAMPLES: usize = 12;

/// One marked example.
#[derive(Debug)]
struct Example {
    /// 1-based line of the marker.
    line: usize,
    /// The type named by the marker, with `[...]` for a list.
    kind: String,
    /// For `invalid` examples: the expected error code.
    invalid: Option<String>,
    /// The JSON text.
    json: String,
}

/// What is wrong with the document's example markup; each message names the line.
#[derive(Debug, PartialEq, thiserror::Error)]
enum MarkupError {
    /// A json block with no marker line before it.
    #[error("line {0}: a json block without an example marker")]
    Unmarked(usize),
    /// A marker that does not end with `-->` on its line.
    #[error("line {0}: a marker must end with `-->` on its line")]
    Unterminated(usize),
    /// A marker that is neither `T` nor `invalid T code`.
    #[error("line {0}: write `<!-- example: T -->` or `<!-- example: invalid T code -->`")]
    Malformed(usize),
    /// A marker not directly followed by a json block.
    #[error("line {0}: the marker must be followed by a ```json line")]
    NoBlock(usize),
    /// A json block that does not end.
    #[error("line {0}: the json block is not closed")]
    Unclosed(usize),
}

/// How an example disagrees with the code.
#[derive(Debug, thiserror::Error)]
enum ExampleError {
    /// A value differs.
    #[error("{path}: the document has {doc}, the code gives {code}")]
    Value {
        /// JSON path of the value.
        path: String,
        /// The document's value.
        doc: String,
        /// The code's value.
        code: String,
    },
    /// An array has another length.
    #[error("{path}: the document has {doc} elements, the code gives {code}")]
    Length {
        /// JSON path of the array.
        path: String,
        /// The document's length.
        doc: usize,
        /// The code's length.
        code: usize,
    },
    /// An object has other fields.
    #[error("{path}: the document lacks fields {missing:?} and has extra fields {extra:?}")]
    Fields {
        /// JSON path of the object.
        path: String,
        /// Fields the code gives and the document lacks.
        missing: Vec<String>,
        /// Fields the document has and the code does not give.
        extra: Vec<String>,
    },
    /// The example is not JSON.
    #[error("not JSON: {0}")]
    NotJson(serde_json::Error),
    /// The example does not parse as its type.
    #[error("does not parse: {0}")]
    Parse(serde_json::Error),
    /// The parsed value does not serialise.
    #[error("{0}")]
    Serialize(serde_json::Error),
    /// An `invalid` example of a type that is not checked.
    #[error("`invalid {0}` examples are not checked")]
    UncheckedInvalid(String),
    /// An `invalid` example is accepted.
    #[error("accepted, expected error `{0}`")]
    Accepted(String),
    /// An `invalid` example is rejected with another code.
    #[error("rejected with `{got}` ({error}), expected `{want}`")]
    WrongCode {
        /// The code it is rejected with.
        got: String,
        /// The rejection.
        error: ProtocolError,
        /// The code the marker names.
        want: String,
    },
    /// A valid example is rejected.
    #[error("rejected: {0}")]
    Rejected(ProtocolError),
    /// A request's own serialisation is rejected.
    #[error("its serialization is rejected: {0}")]
    SerializationRejected(ProtocolError),
    /// A request parses to something else after a round trip.
    #[error("does not round-trip: {before} became {after}")]
    RoundTrip {
        /// The request as parsed (Debug).
        before: String,
        /// The request after serialising and parsing again (Debug).
        after: String,
    },
    /// The marker names a type that is not checked.
    #[error("unknown example type `{0}`")]
    UnknownType(String),
}

/// Every marked example of `doc`, or what is wrong with the markup.
fn examples(doc: &str) -> Result<Vec<Example>, MarkupError> {
    let lines: Vec<&str> = doc.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i].trim();
        let n = i + 1;
        if line.starts_with("```json") {
            return Err(MarkupError::Unmarked(n));
        }
        let Some(marker) = line.strip_prefix("<!-- example:") else {
            i += 1;
            continue;
        };
        let marker = marker
            .strip_suffix("-->")
            .ok_or(MarkupError::Unterminated(n))?;
        let tokens: Vec<&str> = marker.split_whitespace().collect();
        let (kind, invalid) = match tokens.as_slice() {
            [kind] => (kind.to_string(), None),
            ["invalid", kind, code] => (kind.to_string(), Some(code.to_string())),
            _ => return Err(MarkupError::Malformed(n)),
        };
        if lines.get(i + 1).map(|l| l.trim()) != Some("```json") {
            return Err(MarkupError::NoBlock(n));
        }
        let start = i + 2;
        let len = lines[start..]
            .iter()
            .position(|l| l.trim() == "```")
            .ok_or(MarkupError::Unclosed(n))?;
        out.push(Example {
            line: n,
            kind,
            invalid,
            json: lines[start..start + len].join("\n"),
        });
        i = start + len + 1;
    }
    Ok(out)
}

/// Whether two JSON values are equal, numbers within f32 precision; the error names the
/// first difference by its path.
fn same(doc: &Value, code: &Value, path: &str) -> Result<(), ExampleError> {
    match (doc, code) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            let tolerance = 1e-6 * a.abs().max(b.abs()).max(1.0);
            if (a - b).abs() <= tolerance {
                Ok(())
            } else {
                Err(ExampleError::Value {
                    path: path.to_string(),
                    doc: a.to_string(),
                    code: b.to_string(),
                })
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                return Err(ExampleError::Length {
                    path: path.to_string(),
                    doc: a.len(),
                    code: b.len(),
                });
            }
            for (k, (x, y)) in a.iter().zip(b).enumerate() {
                same(x, y, &format!("{path}[{k}]"))?;
            }
            Ok(())
        }
        (Value::Object(a), Value::Object(b)) => {
            let ka: BTreeSet<&String> = a.keys().collect();
            let kb: BTreeSet<&String> = b.keys().collect();
            if ka != kb {
                return Err(ExampleError::Fields {
                    path: path.to_string(),
                    missing: kb.difference(&ka).map(|k| k.to_string()).collect(),
                    extra: ka.difference(&kb).map(|k| k.to_string()).collect(),
                });
            }
            for (k, x) in a {
                same(x, &b[k], &format!("{path}.{k}"))?;
            }
            Ok(())
        }
        _ if doc == code => Ok(()),
        _ => Err(ExampleError::Value {
            path: path.to_string(),
            doc: doc.to_string(),
            code: code.to_string(),
        }),
    }
}

/// Parses `json` as a `T` and checks that serializing it gives the same JSON.
fn exact<T: DeserializeOwned + Serialize>(json: &str) -> Result<(), ExampleError> {
    let doc: Value = serde_json::from_str(json).map_err(ExampleError::NotJson)?;
    let parsed: T = serde_json::from_str(json).map_err(ExampleError::Parse)?;
    let back = serde_json::to_value(&parsed).map_err(ExampleError::Serialize)?;
    same(&doc, &back, "$")
}

/// Checks one example.
fn check(ex: &Example) -> Result<(), ExampleError> {
    let json = ex.json.as_str();
    if let Some(code) = &ex.invalid {
        let result = match ex.kind.as_str() {
            "ClientMessage" => parse_client_message(json).map(|_| ()),
            "CreateSession" => CreateSession::from_json(json).map(|_| ()),
            other => return Err(ExampleError::UncheckedInvalid(other.to_string())),
        };
        return match result {
            Ok(()) => Err(ExampleError::Accepted(code.clone())),
            Err(e) if e.code().as_str() == code => Ok(()),
            Err(error) => Err(ExampleError::WrongCode {
                got: error.code().to_string(),
                error,
                want: code.clone(),
            }),
        };
    }
    match ex.kind.as_str() {
        "ClientMessage" => {
            let msg = parse_client_message(json).map_err(ExampleError::Rejected)?;
            let doc: Value = serde_json::from_str(json).map_err(ExampleError::NotJson)?;
            same(&doc, &serde_json::to_value(&msg).unwrap(), "$")
        }
        "CreateSession" => {
            let req = CreateSession::from_json(json).map_err(ExampleError::Rejected)?;
            let again = CreateSession::from_json(&serde_json::to_string(&req).unwrap())
                .map_err(ExampleError::SerializationRejected)?;
            if again == req {
                Ok(())
            } else {
                Err(ExampleError::RoundTrip {
                    before: format!("{req:?}"),
                    after: format!("{again:?}"),
                })
            }
        }
        "ServerMessage" => exact::<ServerMessage>(json),
        "SessionInfo" => exact::<SessionInfo>(json),
        "[SessionInfo]" => exact::<Vec<SessionInfo>>(json),
        "ApiError" => exact::<ApiError>(json),
        "Health" => exact::<Health>(json),
        "[ScenarioEntry]" => exact::<Vec<ScenarioEntry>>(json),
        "[AgentEntry]" => exact::<Vec<AgentEntry>>(json),
        "Trial" => exact::<crate::study::Trial>(json),
        "[Trial]" => exact::<Vec<crate::study::Trial>>(json),
        "ReplayInfo" => exact::<super::replay::ReplayInfo>(json),
        "ReplaySeries" => exact::<super::replay::ReplaySeries>(json),
        other => Err(ExampleError::UnknownType(other.to_string())),
    }
}

/// The `type` tags of the examples of `kind` (valid ones only).
fn tags(all: &[Example], kind: &str) -> BTreeSet<String> {
    all.iter()
        .filter(|e| e.kind == kind && e.invalid.is_none())
        .filter_map(|e| serde_json::from_str::<Value>(&e.json).ok())
        .filter_map(|v| v["type"].as_str().map(String::from))
        .collect()
}

#[test]
fn every_example_in_protocol_md_parses_as_its_type() {
    let all = examples(DOC).unwrap_or_else(|e| panic!("PROTOCOL.md {e}"));
    assert!(
        all.len() >= MIN_EXAMPLES,
        "PROTOCOL.md has {} examples, expected at least {MIN_EXAMPLES}",
        all.len()
    );
    let failures: Vec<String> = all
        .iter()
        .filter_map(|ex| {
            check(ex).err().map(|e| {
                let what = match &ex.invalid {
                    Some(code) => format!("invalid {} {code}", ex.kind),
                    None => ex.kind.clone(),
                };
                format!("PROTOCOL.md line {} ({what}): {e}", ex.line)
            })
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn protocol_md_shows_every_message_type_and_body() {
    let all = examples(DOC).unwrap();
    let client: BTreeSet<String> = [
        "action",
        "skill",
        "control",
        "speed",
        "take_control",
        "release_control",
    ]
    .map(String::from)
    .into();
    assert_eq!(tags(&all, "ClientMessage"), client);
    let server: BTreeSet<String> = ["scene", "frame", "episode_ended", "error", "event"]
        .map(String::from)
        .into();
    assert_eq!(tags(&all, "ServerMessage"), server);
    for kind in ["CreateSession", "SessionInfo", "ApiError", "Health"] {
        assert!(all.iter().any(|e| e.kind == kind), "no {kind} example");
    }
    for code in ["bad_action", "bad_json", "bad_skill", "bad_speed"] {
        assert!(
            all.iter()
                .any(|e| e.kind == "ClientMessage" && e.invalid.as_deref() == Some(code)),
            "no invalid ClientMessage example for {code}"
        );
    }
    // Every event and error code the protocol defines is named in the document.
    for event in [
        EventKind::ControlGranted,
        EventKind::ControlReleased,
        EventKind::ControlDenied,
        EventKind::SessionEnded,
        EventKind::SessionError,
    ] {
        let name = serde_json::to_value(event).unwrap();
        let name = format!("`{}`", name.as_str().unwrap());
        assert!(
            DOC.contains(&name),
            "PROTOCOL.md does not name the event {name}"
        );
    }
    for code in ErrorCode::ALL {
        assert!(
            DOC.contains(&format!("`{code}`")),
            "PROTOCOL.md does not name `{code}`"
        );
    }
}

#[test]
fn the_scanner_finds_unmarked_and_malformed_examples() {
    let unmarked = "text\n```json\n{}\n```\n";
    assert!(examples(unmarked)
        .unwrap_err()
        .to_string()
        .contains("line 2"));
    let apart = "<!-- example: ApiError -->\n\n```json\n{}\n```\n";
    assert!(examples(apart).unwrap_err().to_string().contains("line 1"));
    let open = "<!-- example: ApiError -->\n```json\n{}\n";
    assert!(examples(open)
        .unwrap_err()
        .to_string()
        .contains("not closed"));
    let good = "a\n<!-- example: invalid ClientMessage bad_json -->\n```json\n{\n}\n```\n";
    let found = examples(good).unwrap();
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].line, 2);
    assert_eq!(found[0].invalid.as_deref(), Some("bad_json"));
    assert_eq!(found[0].json, "{\n}");
    let wrong = Example {
        line: 9,
        kind: "ServerMessage".into(),
        invalid: None,
        json: r#"{"type":"error","code":"internal"}"#.into(),
    };
    assert!(check(&wrong)
        .unwrap_err()
        .to_string()
        .contains("missing field `message`"));
    let extra = Example {
        line: 9,
        kind: "ApiError".into(),
        invalid: None,
        json: r#"{"error":"e","code":"internal","more":1}"#.into(),
    };
    assert!(check(&extra)
        .unwrap_err()
        .to_string()
        .contains("extra fields"));
}
