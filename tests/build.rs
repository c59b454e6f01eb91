//! Marks the tests whose tools this machine lacks, so they show as ignored, with the reason,
//! in the test summary instead of passing without checking anything: `no_browser` (chromium,
//! node or npm missing), `no_rerun` (the rerun CLI), `no_font` (the plots' DejaVu font),
//! `no_python` (Python 3, `pirate_hrl` or a package of its test suite). With
//! `PIRATE_REQUIRE_BROWSER`, `PIRATE_REQUIRE_RERUN`, `PIRATE_REQUIRE_FONT` or
//! `PIRATE_REQUIRE_PYTHON` set (as in CI) the mark is never set, so the test runs and fails
//! clearly if the tool is missing. The probe runs again when a tool appears or goes (its
//! file, or the `PATH` directories it was looked for in; a Python module's file, or on every
//! build while one is missing) or one of those variables changes.

#[path = "src/probe.rs"]
mod probe;

use std::path::{Path, PathBuf};

fn watch(path: &Path) {
    println!("cargo::rerun-if-changed={}", path.display());
}

/// Watches a found tool's file, or every `PATH` directory when it was not found.
fn watched(found: Option<PathBuf>) -> bool {
    match &found {
        Some(p) => watch(p),
        None => probe::path_dirs()
            .iter()
            .filter(|d| d.is_dir())
            .for_each(|d| watch(d)),
    }
    found.is_some()
}

/// Declares `cfg(name)` and sets it when a test's tools are missing and not required.
fn mark(name: &str, present: bool, require: &str) {
    println!("cargo::rustc-check-cfg=cfg({name})");
    if !present && !probe::required(require) {
        println!("cargo::rustc-cfg={name}");
    }
}

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=src/probe.rs");
    for var in [
        "PATH",
        probe::CHROMIUM,
        probe::REQUIRE_BROWSER,
        probe::REQUIRE_RERUN,
        probe::REQUIRE_FONT,
        probe::REQUIRE_PYTHON,
        probe::PYTHON,
    ] {
        println!("cargo::rerun-if-env-changed={var}");
    }
    let chromium = probe::chromium();
    if let (None, Some(p)) = (&chromium, std::env::var_os(probe::CHROMIUM)) {
        if let Some(dir) = probe::existing_ancestor(Path::new(&p)) {
            watch(dir);
        }
    }
    let browser = [
        watched(chromium),
        watched(probe::on_path("node")),
        watched(probe::on_path("npm")),
    ];
    mark(
        "no_browser",
        browser.iter().all(|b| *b),
        probe::REQUIRE_BROWSER,
    );
    mark(
        "no_rerun",
        watched(probe::on_path("rerun")),
        probe::REQUIRE_RERUN,
    );
    let font = probe::font();
    match &font {
        Some(p) => watch(p),
        None => probe::FONT_PATHS
            .iter()
            .filter_map(|p| probe::existing_ancestor(Path::new(p)))
            .for_each(watch),
    }
    mark("no_font", font.is_some(), probe::REQUIRE_FONT);
    mark("no_python", python_ready(), probe::REQUIRE_PYTHON);
}

/// Whether Python and every module of the Python suite are there; watches their files, or,
/// while any is missing, a path that never exists (so the probe reruns on every build).
fn python_ready() -> bool {
    let python = probe::python();
    let modules = python.as_deref().and_then(probe::python_modules);
    if !watched(python) {
        return false;
    }
    match modules {
        Some(found) if found.iter().all(Option::is_some) => {
            found.iter().flatten().for_each(|p| watch(p));
            true
        }
        _ => {
            watch(Path::new(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/target/python-probe-pending"
            )));
            false
        }
    }
}
