//! The browser UI in headless Chromium: starts the server in-process on a free port with the
//! repository's `web/` and the scenarios of `tests/fixtures/scenarios/` besides the bundled
//! ones, then runs `node tests/browser/ui.mjs BASE_URL ARTIFACT_DIR DOCS_DIR` (Debian
//! `chromium`, npm `playwright-core` and `pngjs` pinned in `tests/browser/package-lock.json`),
//! which drives the UI and saves a screenshot of every step under `target/browser-artifacts/`,
//! and the README's screenshots of the live view, the replay and the plots: into
//! `docs/screenshots/` when `PIRATE_SCREENSHOTS` is set (`PIRATE_SCREENSHOTS=1 cargo test
//! --release -p pirate-tests --test browser` regenerates them), else next to the other
//! artifacts, so that a test run leaves the tree as it found it.
//!
//! Missing npm packages are installed first (`npm ci` in `tests/browser`). Without chromium,
//! node or npm the test is ignored, with the reason in the test summary (the build script
//! probes for them), unless `PIRATE_REQUIRE_BROWSER` is set (as in CI): then it fails.

use pirate_server::app::{self, ServerConfig};
use pirate_server::catalog::ScenarioCatalog;
use pirate_server::session::ManagerConfig;
use pirate_tests::{probe, repo, temp_dir};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The browser script's time limit.
const TIMEOUT: Duration = Duration::from_secs(300);

/// `target/browser-artifacts`, beside the build's `release/` (wherever the target dir is).
fn artifact_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary's path");
    exe.ancestors()
        .nth(3)
        .map(|target| target.join("browser-artifacts"))
        .unwrap_or_else(|| repo().join("target/browser-artifacts"))
}

/// The dependencies in `dir`'s `package.json` that `dir/node_modules` lacks.
fn missing_packages(dir: &Path) -> Vec<String> {
    let text =
        std::fs::read_to_string(dir.join("package.json")).expect("tests/browser/package.json");
    let manifest: serde_json::Value = serde_json::from_str(&text).expect("package.json is JSON");
    let deps = manifest["dependencies"]
        .as_object()
        .expect("package.json lists dependencies");
    deps.keys()
        .filter(|name| {
            !dir.join("node_modules")
                .join(name)
                .join("package.json")
                .is_file()
        })
        .cloned()
        .collect()
}

/// Installs the pinned npm packages when some are missing (`npm ci`).
fn install_packages(dir: &Path) {
    let missing = missing_packages(dir);
    if missing.is_empty() {
        return;
    }
    println!(
        "npm ci in {} (missing {})",
        dir.display(),
        missing.join(", ")
    );
    let out = Command::new("npm")
        .args(["ci", "--no-audit", "--no-fund"])
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("cannot run npm ({e}): apt-get install nodejs npm"));
    assert!(
        out.status.success(),
        "npm ci in {} failed ({}):\n{}{}",
        dir.display(),
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let still = missing_packages(dir);
    assert!(still.is_empty(), "npm ci left {still:?} missing");
}

/// Set, the browser test writes the README's screenshots into `docs/screenshots/`.
const SCREENSHOTS: &str = "PIRATE_SCREENSHOTS";

/// Where the README's screenshots go: `docs/screenshots/` when [`SCREENSHOTS`] is set, else
/// `artifacts/docs`.
fn screenshot_dir(artifacts: &Path) -> PathBuf {
    if probe::required(SCREENSHOTS) {
        repo().join("docs/screenshots")
    } else {
        artifacts.join("docs")
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(
    no_browser,
    ignore = "needs Debian's chromium and npm: apt-get install chromium nodejs npm"
)]
async fn the_ui_drives_watches_studies_and_shows_results_in_chromium() {
    let chromium = probe::chromium().unwrap_or_else(|| {
        panic!(
            "no chromium (${} or chromium on PATH): apt-get install chromium",
            probe::CHROMIUM
        )
    });
    install_packages(&repo().join("tests/browser"));
    let scratch = temp_dir("browser");
    let running = app::start(ServerConfig {
        addr: "127.0.0.1:0".parse().unwrap(),
        db: scratch.path().join("study.sqlite"),
        token: None,
        sessions: ManagerConfig {
            max_sessions: 8,
            idle_timeout: Duration::from_secs(600),
            recordings: Some(scratch.path().join("recordings")),
            scenarios: Arc::new(
                ScenarioCatalog::with_dir(&repo().join("tests/fixtures/scenarios"))
                    .expect("the fixture scenarios are valid"),
            ),
            ..ManagerConfig::default()
        },
        web_dir: repo().join("web"),
    })
    .await
    .expect("the server starts");
    let base = format!("http://{}", running.addr);
    let artifacts = artifact_dir();
    let _ = std::fs::remove_dir_all(&artifacts);
    std::fs::create_dir_all(&artifacts).unwrap();

    let started = Instant::now();
    let mut node = tokio::process::Command::new("node");
    node.arg(repo().join("tests/browser/ui.mjs"))
        .arg(&base)
        .arg(&artifacts)
        .arg(screenshot_dir(&artifacts))
        .env(probe::CHROMIUM, &chromium)
        .kill_on_drop(true);
    let output = tokio::time::timeout(TIMEOUT, node.output())
        .await
        .unwrap_or_else(|_| panic!("the browser test ran over {TIMEOUT:?}"))
        .expect("node runs");
    print!("{}", String::from_utf8_lossy(&output.stdout));
    eprint!("{}", String::from_utf8_lossy(&output.stderr));
    println!(
        "browser test took {:.1} s; screenshots in {}",
        started.elapsed().as_secs_f64(),
        artifacts.display()
    );
    running.manager.stop_all();
    assert!(
        output.status.success(),
        "the browser test failed ({}); screenshots in {}",
        output.status,
        artifacts.display()
    );
}
