//! The Python package's test suite (`python/tests`, pytest): Gymnasium's env checker on the
//! flat, skill and master envs in both state sets, bit-identical trajectories against the
//! Rust env, the native vector env, bad input, the ONNX exporter, SB3 PPO exported into
//! `pirate eval`, and the RLlib example on a local Ray head on loopback.
//!
//! It tests the installed `pirate_hrl` (`pip install ./python`), so it first checks that the
//! package was built from these sources (the fingerprint compiled into the extension against
//! the one of the working tree) and says to reinstall if not. The suite runs the `pirate` tool
//! and `reference-trajectory` binaries this build made (never `cargo` again: the build
//! directory is locked while tests run). Without Python, the package or a test package the
//! test is ignored, with what to install (the build script probes for them), unless
//! `PIRATE_REQUIRE_PYTHON` is set (as in CI): then it fails.

use pirate_tests::{fingerprint, probe, repo};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// What the suite needs, to install.
const INSTALL: &str = "pip install ./python -r python/requirements-test.txt";

/// The `pirate` binary of this build: beside the test binary's `deps/` directory.
fn pirate_binary() -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary's path");
    let dir = exe.ancestors().nth(2).expect("target/PROFILE/deps/TEST");
    let pirate = dir.join(format!("pirate{}", std::env::consts::EXE_SUFFIX));
    assert!(
        pirate.is_file(),
        "no {} (cargo test --workspace builds it; or cargo build -p pirate-server)",
        pirate.display()
    );
    pirate
}

/// The installed extension's source fingerprint.
fn installed_fingerprint(python: &Path) -> String {
    let out = Command::new(python)
        .args([
            "-c",
            "import pirate_hrl._native as n; print(n.SOURCE_FINGERPRINT)",
        ])
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
    assert!(
        out.status.success(),
        "pirate_hrl does not import ({INSTALL}):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

#[test]
#[cfg_attr(
    no_python,
    ignore = "needs Python 3 with pirate_hrl and its test packages: pip install ./python -r python/requirements-test.txt"
)]
fn the_python_suite_passes_against_these_sources() {
    let python = probe::python().unwrap_or_else(|| {
        panic!(
            "no Python (${} or python3 on PATH): install Python 3.10+, then {INSTALL}",
            probe::PYTHON
        )
    });
    let missing: Vec<&str> = match probe::python_modules(&python) {
        Some(found) => probe::PYTHON_MODULES
            .iter()
            .zip(found)
            .filter(|(_, f)| f.is_none())
            .map(|(m, _)| *m)
            .collect(),
        None => panic!("{} does not run", python.display()),
    };
    assert!(missing.is_empty(), "Python lacks {missing:?}: {INSTALL}");
    let here = fingerprint::fingerprint(&repo());
    let installed = installed_fingerprint(&python);
    assert_eq!(
        installed, here,
        "the installed pirate_hrl was built from other sources than this tree: reinstall it \
         with `pip install ./python`"
    );
    let started = Instant::now();
    let out = Command::new(&python)
        .args([
            "-m",
            "pytest",
            "python/tests",
            "-q",
            "-rs",
            "-p",
            "no:cacheprovider",
        ])
        .current_dir(repo())
        .env("PIRATE_BIN", pirate_binary())
        .env(
            "PIRATE_REFERENCE_BIN",
            env!("CARGO_BIN_EXE_reference-trajectory"),
        )
        .output()
        .expect("pytest runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    print!("{stdout}");
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    println!("python suite took {:.1} s", started.elapsed().as_secs_f64());
    assert!(
        out.status.success(),
        "the Python suite failed ({}):\n{stdout}",
        out.status
    );
    let summary = stdout.lines().last().unwrap_or_default();
    assert!(
        summary.contains(" passed") && !summary.contains("skipped"),
        "every Python test must run: {summary}"
    );
}
