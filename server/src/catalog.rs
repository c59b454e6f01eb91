//! [`ScenarioCatalog`]: the scenarios a server's sessions may run, by name: the bundled ones
//! and, with `pirate serve --scenarios DIR`, every `*.toml` file of DIR, validated when the
//! server starts. A directory with any invalid file is refused as a whole, every problem
//! named with its file, so a study never runs on half of its scenarios. Clients only ever name
//! a scenario; no path reaches the server from a request.

use crate::protocol::MAX_NAME_CHARS;
use pirate_sim::scenario::{self, Scenario};
use std::path::Path;

/// Why a scenario directory was refused: every bad file and what is wrong with it.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[error("the scenarios in {dir} cannot be served; fix or remove:\n  {}", problems.join("\n  "))]
pub struct CatalogError {
    /// The directory.
    pub dir: String,
    /// One line per problem, each naming its file.
    pub problems: Vec<String>,
}

/// The scenarios of a server, sorted by name.
#[derive(Clone, Debug)]
pub struct ScenarioCatalog {
    scenarios: Vec<Scenario>,
}

impl Default for ScenarioCatalog {
    fn default() -> Self {
        Self::bundled()
    }
}

/// Whether `name` is a scenario name a client can send: 1 to 64 lowercase letters, digits,
/// `-` or `_`.
pub fn plain_name(name: &str) -> bool {
    !name.is_empty()
        && name.chars().count() <= MAX_NAME_CHARS
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_')
}

impl ScenarioCatalog {
    /// The bundled scenarios only.
    pub fn bundled() -> Self {
        Self {
            scenarios: scenario::bundled(),
        }
    }

    /// The bundled scenarios and every `*.toml` file in `dir`. Each file must parse and
    /// validate, be named after its file (`name = "long-straight"` in `long-straight.toml`),
    /// have a name clients can send, and not take a bundled scenario's name; otherwise the
    /// whole directory is refused with every problem listed.
    pub fn with_dir(dir: &Path) -> Result<Self, CatalogError> {
        let fail = |problems: Vec<String>| CatalogError {
            dir: dir.display().to_string(),
            problems,
        };
        let entries = std::fs::read_dir(dir).map_err(|e| {
            fail(vec![format!(
                "{}: cannot read the directory: {e}",
                dir.display()
            )])
        })?;
        let mut files: Vec<_> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        let mut catalog = Self::bundled();
        let mut problems = Vec::new();
        for file in &files {
            let shown = file.display();
            let stem = file.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            let sc = match Scenario::load(file) {
                Ok(sc) => sc,
                Err(e) => {
                    problems.push(e.to_string());
                    continue;
                }
            };
            if !plain_name(&sc.name) {
                problems.push(format!(
                    "{shown}: name `{}` is not 1 to {MAX_NAME_CHARS} lowercase letters, digits, `-` or `_`",
                    sc.name.escape_debug()
                ));
            } else if sc.name != stem {
                problems.push(format!(
                    "{shown}: declares name `{}`; a scenario file is named after its scenario ({}.toml)",
                    sc.name, sc.name
                ));
            } else if catalog.get(&sc.name).is_some() {
                problems.push(format!(
                    "{shown}: `{}` is already a bundled scenario's name",
                    sc.name
                ));
            } else {
                catalog.scenarios.push(sc);
            }
        }
        if files.is_empty() {
            problems.push(format!("{}: holds no .toml scenario file", dir.display()));
        }
        if !problems.is_empty() {
            return Err(fail(problems));
        }
        catalog.scenarios.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(catalog)
    }

    /// The scenario named `name`.
    pub fn get(&self, name: &str) -> Option<&Scenario> {
        self.scenarios.iter().find(|s| s.name == name)
    }

    /// Every scenario, sorted by name.
    pub fn list(&self) -> &[Scenario] {
        &self.scenarios
    }

    /// Every scenario's name, sorted.
    pub fn names(&self) -> Vec<&str> {
        self.scenarios.iter().map(|s| s.name.as_str()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) {
        std::fs::write(dir.join(name), text).unwrap();
    }

    const LONG: &str = r#"
name = "long-straight"
description = "A 30 m straight."
diameter_mm = 100
[[segments]]
type = "straight"
length = 30.0
[episode]
max_steps = 12000
"#;

    fn scratch(tag: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("pirate-catalog-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_directory_of_valid_files_adds_its_scenarios_to_the_bundled_ones() {
        let dir = scratch("ok");
        write(&dir, "long-straight.toml", LONG);
        write(&dir, "notes.txt", "not a scenario");
        let c = ScenarioCatalog::with_dir(&dir).unwrap();
        assert_eq!(c.get("long-straight").unwrap().episode.max_steps, 12000);
        assert!(c.get("bend-1d").is_some());
        assert_eq!(c.list().len(), scenario::bundled().len() + 1);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn every_bad_file_is_named_with_its_problem() {
        let dir = scratch("bad");
        write(&dir, "long-straight.toml", LONG);
        write(&dir, "broken.toml", "name = [");
        write(
            &dir,
            "other.toml",
            &LONG.replace("long-straight", "other-name"),
        );
        write(
            &dir,
            "bend-1d.toml",
            &LONG.replace("long-straight", "bend-1d"),
        );
        write(&dir, "upper.toml", &LONG.replace("long-straight", "Upper"));
        let err = ScenarioCatalog::with_dir(&dir).unwrap_err();
        assert_eq!(err.problems.len(), 4, "{err}");
        let text = err.to_string();
        for part in [
            "broken.toml",
            "other.toml: declares name `other-name`",
            "bend-1d.toml: `bend-1d` is already",
            "upper.toml",
        ] {
            assert!(text.contains(part), "{part} missing from: {text}");
        }
        assert!(ScenarioCatalog::with_dir(&dir.join("missing")).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
