//! The browser UI in headless Chromium: starts the server in-process on a free port with the
//! repository's `web/`, then runs `node tests/browser/ui.mjs BASE_URL ARTIFACT_DIR` (Debian
//! `chromium`, npm `playwright-core` installed by `.ci/run`), which drives the UI and saves a
//! screenshot of every step under `target/browser-artifacts/`.
//!
//! Without node, chromium or `tests/browser/node_modules/playwright-core` the test says why and
//! passes, unless `PIRATE_REQUIRE_BROWSER` is set (as in CI).

use pirate_server::app::{self, ServerConfig};
use pirate_server::session::ManagerConfig;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The browser script's time limit.
const TIMEOUT: Duration = Duration::from_secs(300);

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the repository")
        .to_path_buf()
}

/// `target/browser-artifacts`, beside the build's `release/` (wherever the target dir is).
fn artifact_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary's path");
    exe.ancestors()
        .nth(3)
        .map(|target| target.join("browser-artifacts"))
        .unwrap_or_else(|| repo().join("target/browser-artifacts"))
}

/// Where chromium should be: `$PIRATE_CHROMIUM`, else Debian's `/usr/bin/chromium`.
fn chromium_path() -> PathBuf {
    std::env::var_os("PIRATE_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"))
}

fn chromium() -> Option<PathBuf> {
    let path = chromium_path();
    path.is_file().then_some(path)
}

/// Why the browser test cannot run here, if it cannot.
fn missing() -> Option<String> {
    let node = std::process::Command::new("node").arg("--version").output();
    if !matches!(node, Ok(ref o) if o.status.success()) {
        return Some("node is not installed".into());
    }
    if chromium().is_none() {
        return Some(format!(
            "chromium is not at {} (apt-get install chromium, or set PIRATE_CHROMIUM)",
            chromium_path().display()
        ));
    }
    let pw = repo().join("tests/browser/node_modules/playwright-core");
    if !pw.is_dir() {
        return Some(format!(
            "{} is missing (npm ci in tests/browser)",
            pw.display()
        ));
    }
    None
}

/// A scratch directory removed when dropped.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_ui_drives_watches_studies_and_shows_results_in_chromium() {
    if let Some(why) = missing() {
        if std::env::var_os("PIRATE_REQUIRE_BROWSER").is_some() {
            panic!("PIRATE_REQUIRE_BROWSER is set but the browser test cannot run: {why}");
        }
        eprintln!("browser test skipped: {why}");
        return;
    }
    let scratch = Scratch(std::env::temp_dir().join(format!(
        "pirate-browser-test-{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0)
    )));
    std::fs::create_dir_all(&scratch.0).unwrap();
    let running = app::start(ServerConfig {
        addr: "127.0.0.1:0".parse().unwrap(),
        db: scratch.0.join("study.sqlite"),
        token: None,
        sessions: ManagerConfig {
            max_sessions: 8,
            idle_timeout: Duration::from_secs(600),
            recordings: Some(scratch.0.join("recordings")),
            rerun_live: None,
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
        .env("PIRATE_CHROMIUM", chromium().unwrap())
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
