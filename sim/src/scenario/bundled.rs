//! The scenario files of the workspace's `scenarios/` directory, embedded at build time
//! (see `sim/build.rs`), so the tool runs without the source tree.

use super::{Scenario, ScenarioError};

include!(concat!(env!("OUT_DIR"), "/bundled_scenarios.rs"));

/// Names of the bundled scenarios (their file stems), sorted.
pub fn bundled_names() -> Vec<&'static str> {
    BUNDLED.iter().map(|(name, _)| *name).collect()
}

fn parse_bundled(name: &str, text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(&format!("scenarios/{name}.toml"), text)
}

/// Every bundled scenario, parsed and validated, sorted by name.
///
/// # Panics
/// If a bundled file is invalid; the test suite parses every one of them.
pub fn bundled() -> Vec<Scenario> {
    BUNDLED
        .iter()
        .map(|(name, text)| {
            parse_bundled(name, text).unwrap_or_else(|e| panic!("bundled scenario: {e}"))
        })
        .collect()
}

/// Finds a scenario: a path ending in `.toml` is loaded from disk, anything else is the name
/// of a bundled scenario (an unknown name lists the available ones in the error).
pub fn find(name_or_path: &str) -> Result<Scenario, ScenarioError> {
    if name_or_path.ends_with(".toml") {
        return Scenario::load(name_or_path);
    }
    match BUNDLED.iter().find(|(name, _)| *name == name_or_path) {
        Some((name, text)) => parse_bundled(name, text),
        None => Err(ScenarioError::UnknownName {
            name: name_or_path.to_string(),
            available: bundled_names().iter().map(|s| s.to_string()).collect(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bundled_file_parses_and_is_named_after_its_file() {
        let all = bundled();
        assert!(!all.is_empty());
        for (sc, name) in all.iter().zip(bundled_names()) {
            assert_eq!(
                sc.name, name,
                "scenarios/{name}.toml declares name `{}`",
                sc.name
            );
        }
    }

    #[test]
    fn unknown_names_list_the_available_ones() {
        let err = find("no-such-scenario").unwrap_err().to_string();
        assert!(err.contains("no-such-scenario"), "{err}");
        assert!(err.contains("straight-2m"), "{err}");
        assert!(find("straight-2m").is_ok());
    }
}
