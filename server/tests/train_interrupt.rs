//! Ctrl-C (SIGINT) during `pirate train` stops the run after its current update with a
//! checkpoint of every update it made, and the same command resumes it.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CONFIG: &str = r#"
name = "tiny-interrupt"
regime = "srl"
seed = 3
total_steps = 100000000
num_envs = 1
checkpoint_every = 1000
[env]
scenarios = ["straight-2m"]
state_set = "kinematic"
max_steps = 40
[ppo]
train_batch = 64
minibatch = 32
epochs = 1
[net]
trunk = 16
branch = [16, 8]
"#;

/// Rows (updates) in the run's learning curve, not counting its header.
fn curve_rows(run: &Path) -> usize {
    std::fs::read_to_string(run.join("curve.csv"))
        .map(|s| s.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// The number of updates the checkpoint in `run` holds.
fn checkpoint_updates(run: &Path) -> u64 {
    let text = std::fs::read_to_string(run.join("checkpoint.json")).expect("a checkpoint");
    let state: serde_json::Value = serde_json::from_str(&text).unwrap();
    state["updates"]
        .as_u64()
        .unwrap_or_else(|| panic!("no updates in {text}"))
}

#[test]
fn ctrl_c_stops_training_with_a_checkpoint_of_every_update() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("tiny.toml");
    std::fs::write(&config, CONFIG).unwrap();
    let run = dir.path().join("run");
    let mut child = Command::new(env!("CARGO_BIN_EXE_pirate"))
        .arg("train")
        .arg("--config")
        .arg(&config)
        .arg("--run-dir")
        .arg(&run)
        .arg("--no-export")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("pirate starts");
    let t0 = Instant::now();
    while curve_rows(&run) < 3 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no updates made");
        std::thread::sleep(Duration::from_millis(100));
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let status = child.wait().unwrap();
    let mut out = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    assert!(status.success(), "exit {status:?}, stdout {out}");
    assert!(
        out.contains("run the same command again to resume"),
        "{out}"
    );
    let rows = curve_rows(&run) as u64;
    assert_eq!(
        checkpoint_updates(&run),
        rows,
        "the checkpoint holds every update the curve shows"
    );
    assert!(!run.join("train.lock").exists(), "the lock is released");
}
