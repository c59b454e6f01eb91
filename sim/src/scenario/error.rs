//! Scenario errors: every message names the file, the field (as a TOML key path such as
//! `segments[2].radius_d`) and what is wrong.

use super::ROBOT_LENGTH_M;
use rapier3d::math::Real;
use std::ops::Range;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// Why a scenario could not be read, parsed or validated, or found.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read the file: {source}")]
    Io {
        /// The file name.
        file: String,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid TOML.
    #[error("{file}: line {line}, column {column}: {message}")]
    Syntax {
        /// The file name.
        file: String,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A field is missing, unknown, of the wrong type or out of range.
    #[error("{file}: {field}: {message}")]
    Field {
        /// The file name.
        file: String,
        /// TOML key path of the offending field, e.g. `segments[1].radius_d`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// No bundled scenario has this name.
    #[error("unknown scenario `{name}`; available: {}", available.join(", "))]
    UnknownName {
        /// The name asked for.
        name: String,
        /// Names of the bundled scenarios.
        available: Vec<String>,
    },
}

/// Why a scenario's start does not fit a network.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StartError {
    /// `start.bend` names a bend the network does not have.
    #[error("bend {bend} does not exist: the network has {bends} bend(s)")]
    NoSuchBend {
        /// The bend asked for (0-based).
        bend: usize,
        /// How many bends the network has.
        bends: usize,
    },
    /// The start leaves less than the robot's length of pipe behind the front module.
    #[error(
        "the front module would start at {s:.3} m, but the {ROBOT_LENGTH_M} m robot needs at \
         least {ROBOT_LENGTH_M} m of pipe behind it"
    )]
    TooNearEntry {
        /// The start arclength (m).
        s: Real,
    },
    /// The start lies beyond the network's end.
    #[error(
        "the front module would start at {s:.3} m, beyond the end of the {length:.3} m network"
    )]
    BeyondEnd {
        /// The start arclength (m).
        s: Real,
        /// The network's length (m).
        length: Real,
    },
}

impl ScenarioError {
    /// Shorthand for a [`ScenarioError::Field`] error.
    pub fn field(file: &str, field: impl Into<String>, message: impl Into<String>) -> Self {
        ScenarioError::Field {
            file: file.to_string(),
            field: field.into(),
            message: message.into(),
        }
    }

    /// The offending field's key path, when the error is about one field.
    pub fn field_path(&self) -> Option<&str> {
        match self {
            ScenarioError::Field { field, .. } => Some(field),
            _ => None,
        }
    }

    /// Converts a `toml` deserialisation error into a field error, recovering the key path
    /// from the error's byte span.
    pub(crate) fn from_toml(file: &str, text: &str, err: &toml::de::Error) -> Self {
        let message = err.message().trim().to_string();
        let Some(span) = err.span() else {
            return ScenarioError::field(file, "(document)", message);
        };
        let doc = match DeTable::parse(text) {
            Ok(doc) => doc,
            Err(_) => {
                // Not even the syntax is valid: report the position.
                let (line, column) = line_column(text, span.start);
                return ScenarioError::Syntax {
                    file: file.to_string(),
                    line,
                    column,
                    message,
                };
            }
        };
        let mut path = Vec::new();
        // An empty span is toml's way of pointing at the document root.
        if !span.is_empty() {
            table_path(doc.get_ref(), &span, &mut path);
        }
        // Missing fields are reported on the enclosing table: name the field itself.
        if let Some(missing) = backticked(&message, "missing field `") {
            path.push(missing.to_string());
        }
        let field = if path.is_empty() {
            "(document)".to_string()
        } else {
            join_path(&path)
        };
        let message = tidy_message(&message);
        ScenarioError::field(file, field, message)
    }
}

/// The text between `prefix` and the next backtick in `msg`.
fn backticked<'a>(msg: &'a str, prefix: &str) -> Option<&'a str> {
    let rest = &msg[msg.find(prefix)? + prefix.len()..];
    Some(&rest[..rest.find('`')?])
}

/// Shortens serde's messages where the path already says it.
fn tidy_message(msg: &str) -> String {
    if msg.starts_with("missing field") {
        "is required but missing".to_string()
    } else if let Some(rest) = msg.strip_prefix("unknown field `") {
        match rest.find("`, expected") {
            Some(i) => format!(
                "unknown field; expected {}",
                &rest[i + 3 + "expected".len()..]
            ),
            None => "unknown field".to_string(),
        }
    } else {
        msg.to_string()
    }
}

/// Joins key path parts: `a`, `[2]`, `b` -> `a[2].b`.
pub(crate) fn join_path(parts: &[String]) -> String {
    let mut out = String::new();
    for p in parts {
        if !p.starts_with('[') && !out.is_empty() {
            out.push('.');
        }
        out.push_str(p);
    }
    out
}

fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end && outer.start < outer.end
}

/// Descends into the table to the deepest key or value whose span covers `span`.
fn table_path(table: &DeTable<'_>, span: &Range<usize>, path: &mut Vec<String>) {
    for (key, value) in table.iter() {
        if contains(&key.span(), span) {
            path.push(key.get_ref().to_string());
            return;
        }
        if contains(&value.span(), span) {
            path.push(key.get_ref().to_string());
            value_path(value, span, path);
            return;
        }
    }
    // Array-of-tables items and `[table]`s may have spans that do not cover their keys:
    // look inside every value for a match.
    for (key, value) in table.iter() {
        let mut sub = Vec::new();
        if value_path(value, span, &mut sub) {
            path.push(key.get_ref().to_string());
            path.extend(sub);
            return;
        }
    }
}

/// Like [`table_path`] for any value; returns whether something below matched.
fn value_path(value: &Spanned<DeValue<'_>>, span: &Range<usize>, path: &mut Vec<String>) -> bool {
    match value.get_ref() {
        DeValue::Table(t) => {
            let before = path.len();
            table_path(t, span, path);
            path.len() > before
        }
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let mut sub = vec![format!("[{i}]")];
                let inside = value_path(item, span, &mut sub);
                if inside || contains(&item.span(), span) {
                    path.extend(sub);
                    return true;
                }
            }
            false
        }
        _ => false,
    }
}

/// 1-based line and column of byte offset `at`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let at = at.min(text.len());
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(at, |i| at - i - 1) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joins_paths() {
        let p = [
            "segments".to_string(),
            "[2]".to_string(),
            "radius_d".to_string(),
        ];
        assert_eq!(join_path(&p), "segments[2].radius_d");
    }

    #[test]
    fn line_and_column() {
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("ab", 0), (1, 1));
    }
}
