//! Finding the tools the environment-dependent tests need: Debian's chromium and npm (the
//! browser test), the rerun CLI (checking recordings), the DejaVu font (the learning-curve
//! plots) and Python 3 with `pirate_hrl` and the packages of its test suite. Compiled twice: into the build script, which marks a test whose tool is missing as
//! ignored with its reason, and into the library, where the tests find the same tools.

use std::path::{Path, PathBuf};

/// Set (to anything), the browser test runs, and fails clearly, even without chromium or npm.
pub const REQUIRE_BROWSER: &str = "PIRATE_REQUIRE_BROWSER";
/// Set, the rerun checks run, and fail clearly, even without the rerun CLI.
pub const REQUIRE_RERUN: &str = "PIRATE_REQUIRE_RERUN";
/// Set, the plot test runs, and fails clearly, even without the font.
pub const REQUIRE_FONT: &str = "PIRATE_REQUIRE_FONT";
/// The chromium binary to use; without it, `chromium` on `PATH`.
pub const CHROMIUM: &str = "PIRATE_CHROMIUM";
/// Set, the Python suite runs, and fails clearly, even without Python or its packages.
pub const REQUIRE_PYTHON: &str = "PIRATE_REQUIRE_PYTHON";
/// The Python interpreter to use; without it, `python3` on `PATH`.
pub const PYTHON: &str = "PIRATE_PYTHON";
/// The modules the Python suite imports (`python/requirements-test.txt` and the package).
pub const PYTHON_MODULES: [&str; 7] = [
    "pirate_hrl",
    "gymnasium",
    "pytest",
    "torch",
    "onnx",
    "stable_baselines3",
    "ray",
];

/// Font files the learning-curve plots load, the first one found (as
/// `pirate_learn::plot::FONT_PATHS`).
pub const FONT_PATHS: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// Whether the environment variable `name` is set.
pub fn required(name: &str) -> bool {
    std::env::var_os(name).is_some()
}

/// The directories of `PATH`, in order.
pub fn path_dirs() -> Vec<PathBuf> {
    std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).collect())
        .unwrap_or_default()
}

/// The file `name` in the first `PATH` directory that has it.
pub fn on_path(name: &str) -> Option<PathBuf> {
    path_dirs()
        .into_iter()
        .map(|dir| dir.join(name))
        .find(|p| p.is_file())
}

/// Chromium: `$PIRATE_CHROMIUM` if set (and a file), else `chromium` on `PATH`.
pub fn chromium() -> Option<PathBuf> {
    match std::env::var_os(CHROMIUM) {
        Some(p) => Some(PathBuf::from(p)).filter(|p| p.is_file()),
        None => on_path("chromium"),
    }
}

/// The Python interpreter: `$PIRATE_PYTHON` if set (and a file), else `python3` on `PATH`.
pub fn python() -> Option<PathBuf> {
    match std::env::var_os(PYTHON) {
        Some(p) => Some(PathBuf::from(p)).filter(|p| p.is_file()),
        None => on_path("python3"),
    }
}

/// Where `python` finds each of [`PYTHON_MODULES`] (its file), `None` for a missing one;
/// `None` altogether if the interpreter does not run.
pub fn python_modules(python: &Path) -> Option<Vec<Option<PathBuf>>> {
    let script = format!(
        "import importlib.util as u\nfor m in {PYTHON_MODULES:?}:\n    s = u.find_spec(m)\n    \
         print(s.origin if s and s.origin else '')"
    );
    let out = std::process::Command::new(python)
        .args(["-c", &script])
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    let text = String::from_utf8_lossy(&out.stdout);
    let found: Vec<Option<PathBuf>> = text
        .lines()
        .map(|l| (!l.is_empty()).then(|| PathBuf::from(l)))
        .collect();
    (found.len() == PYTHON_MODULES.len()).then_some(found)
}

/// The plots' font file, if installed.
pub fn font() -> Option<PathBuf> {
    FONT_PATHS.iter().map(PathBuf::from).find(|p| p.is_file())
}

/// The nearest existing ancestor of `path` (where a missing file would appear).
pub fn existing_ancestor(path: &Path) -> Option<&Path> {
    path.ancestors().find(|p| p.exists())
}
