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

/// Field names of a study trial (the type lives in the study store).
const TRIAL_FIELDS: [&str; 16] = [
    "id",
    "session_id",
    "operator",
    "scenario",
    "seed",
    "controller",
    "mode",
    "distance_m",
    "success",
    "steps",
    "sim_s",
    "wall_s",
    "inputs",
    "end_reason",
    "started_at_ms",
    "ended_at_ms",
];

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

/// Every marked example of `doc`, or what is wrong with the markup.
fn examples(doc: &str) -> Result<Vec<Example>, String> {
    let lines: Vec<&str> = doc.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i].trim();
        let n = i + 1;
        if line.starts_with("```json") {
            return Err(format!("line {n}: a json block without an example marker"));
        }
        let Some(marker) = line.strip_prefix("<!-- example:") else {
            i += 1;
            continue;
        };
        let marker = marker
            .strip_suffix("-->")
            .ok_or_else(|| format!("line {n}: a marker must end with `-->` on its line"))?;
        let tokens: Vec<&str> = marker.split_whitespace().collect();
        let (kind, invalid) = match tokens.as_slice() {
            [kind] => (kind.to_string(), None),
            ["invalid", kind, code] => (kind.to_string(), Some(code.to_string())),
            _ => {
                return Err(format!(
                    "line {n}: write `<!-- example: T -->` or `<!-- example: invalid T code -->`"
                ))
            }
        };
        if lines.get(i + 1).map(|l| l.trim()) != Some("```json") {
            return Err(format!(
                "line {n}: the marker must be followed by a ```json line"
            ));
        }
        let start = i + 2;
        let len = lines[start..]
            .iter()
            .position(|l| l.trim() == "```")
            .ok_or_else(|| format!("line {n}: the json block is not closed"))?;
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
fn same(doc: &Value, code: &Value, path: &str) -> Result<(), String> {
    match (doc, code) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            let tolerance = 1e-6 * a.abs().max(b.abs()).max(1.0);
            if (a - b).abs() <= tolerance {
                Ok(())
            } else {
                Err(format!("{path}: the document has {a}, the code gives {b}"))
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                return Err(format!(
                    "{path}: the document has {} elements, the code gives {}",
                    a.len(),
                    b.len()
                ));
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
                let missing: Vec<_> = kb.difference(&ka).collect();
                let extra: Vec<_> = ka.difference(&kb).collect();
                return Err(format!(
                    "{path}: the document lacks fields {missing:?} and has extra fields {extra:?}"
                ));
            }
            for (k, x) in a {
                same(x, &b[k], &format!("{path}.{k}"))?;
            }
            Ok(())
        }
        _ if doc == code => Ok(()),
        _ => Err(format!(
            "{path}: the document has {doc}, the code gives {code}"
        )),
    }
}

/// Parses `json` as a `T` and checks that serializing it gives the same JSON.
fn exact<T: DeserializeOwned + Serialize>(json: &str) -> Result<(), String> {
    let doc: Value = serde_json::from_str(json).map_err(|e| format!("not JSON: {e}"))?;
    let parsed: T = serde_json::from_str(json).map_err(|e| format!("does not parse: {e}"))?;
    let back = serde_json::to_value(&parsed).map_err(|e| e.to_string())?;
    same(&doc, &back, "$")
}

/// Checks a trial has exactly the trial fields.
fn trial(value: &Value) -> Result<(), String> {
    let obj = value.as_object().ok_or("a trial must be a JSON object")?;
    let have: BTreeSet<&str> = obj.keys().map(String::as_str).collect();
    let want: BTreeSet<&str> = TRIAL_FIELDS.into_iter().collect();
    if have == want {
        Ok(())
    } else {
        Err(format!(
            "trial fields differ: missing {:?}, extra {:?}",
            want.difference(&have).collect::<Vec<_>>(),
            have.difference(&want).collect::<Vec<_>>()
        ))
    }
}

/// Checks one example.
fn check(ex: &Example) -> Result<(), String> {
    let json = ex.json.as_str();
    if let Some(code) = &ex.invalid {
        let result = match ex.kind.as_str() {
            "ClientMessage" => parse_client_message(json).map(|_| ()),
            "CreateSession" => CreateSession::from_json(json).map(|_| ()),
            other => return Err(format!("`invalid {other}` examples are not checked")),
        };
        return match result {
            Ok(()) => Err(format!("accepted, expected error `{code}`")),
            Err(e) if e.code() == code => Ok(()),
            Err(e) => Err(format!(
                "rejected with `{}` ({e}), expected `{code}`",
                e.code()
            )),
        };
    }
    match ex.kind.as_str() {
        "ClientMessage" => {
            let msg = parse_client_message(json).map_err(|e| format!("rejected: {e}"))?;
            let doc: Value = serde_json::from_str(json).map_err(|e| e.to_string())?;
            same(&doc, &serde_json::to_value(&msg).unwrap(), "$")
        }
        "CreateSession" => {
            let req = CreateSession::from_json(json).map_err(|e| format!("rejected: {e}"))?;
            let again = CreateSession::from_json(&serde_json::to_string(&req).unwrap())
                .map_err(|e| format!("its serialization is rejected: {e}"))?;
            if again == req {
                Ok(())
            } else {
                Err(format!("does not round-trip: {req:?} became {again:?}"))
            }
        }
        "ServerMessage" => exact::<ServerMessage>(json),
        "SessionInfo" => exact::<SessionInfo>(json),
        "[SessionInfo]" => exact::<Vec<SessionInfo>>(json),
        "ApiError" => exact::<ApiError>(json),
        "Health" => exact::<Health>(json),
        "[ScenarioEntry]" => exact::<Vec<ScenarioEntry>>(json),
        "[AgentEntry]" => exact::<Vec<AgentEntry>>(json),
        "Trial" | "[Trial]" => {
            let value: Value = serde_json::from_str(json).map_err(|e| format!("not JSON: {e}"))?;
            match value {
                Value::Array(items) if ex.kind == "[Trial]" => items.iter().try_for_each(trial),
                one if ex.kind == "Trial" => trial(&one),
                _ => Err("a [Trial] example must be a list".into()),
            }
        }
        other => Err(format!("unknown example type `{other}`")),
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
    let server: BTreeSet<String> = ["scene", "frame", "error", "event"]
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
        EventKind::EpisodeEnded,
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
    for code in ProtocolError::CODES {
        assert!(
            DOC.contains(&format!("`{code}`")),
            "PROTOCOL.md does not name `{code}`"
        );
    }
}

#[test]
fn the_scanner_finds_unmarked_and_malformed_examples() {
    let unmarked = "text\n```json\n{}\n```\n";
    assert!(examples(unmarked).unwrap_err().contains("line 2"));
    let apart = "<!-- example: ApiError -->\n\n```json\n{}\n```\n";
    assert!(examples(apart).unwrap_err().contains("line 1"));
    let open = "<!-- example: ApiError -->\n```json\n{}\n";
    assert!(examples(open).unwrap_err().contains("not closed"));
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
        json: r#"{"type":"error","code":"x"}"#.into(),
    };
    assert!(check(&wrong)
        .unwrap_err()
        .contains("missing field `message`"));
    let extra = Example {
        line: 9,
        kind: "ApiError".into(),
        invalid: None,
        json: r#"{"error":"e","code":"x","more":1}"#.into(),
    };
    assert!(check(&extra).unwrap_err().contains("extra fields"));
}
