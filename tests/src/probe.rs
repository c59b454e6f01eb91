//! Finding the tools the environment-dependent tests need: Debian's chromium and npm (the
//! browser test), the rerun CLI (checking recordings) and the DejaVu font (the learning-curve
//! plots). Compiled twice: into the build script, which marks a test whose tool is missing as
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

/// The plots' font file, if installed.
pub fn font() -> Option<PathBuf> {
    FONT_PATHS.iter().map(PathBuf::from).find(|p| p.is_file())
}

/// The nearest existing ancestor of `path` (where a missing file would appear).
pub fn existing_ancestor(path: &Path) -> Option<&Path> {
    path.ancestors().find(|p| p.exists())
}
