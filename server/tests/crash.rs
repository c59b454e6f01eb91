//! Killing the server (SIGKILL) in the middle of a session loses no finished trial.

use serde_json::{json, Value};
use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Starts `pirate serve` on a free loopback port with `db`; returns the child and its address.
fn serve(db: &Path) -> (Child, SocketAddr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pirate"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db"])
        .arg(db)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("pirate starts");
    let stdout = child.stdout.take().expect("stdout");
    let mut line = String::new();
    BufReader::new(stdout).read_line(&mut line).expect("a line");
    let addr = line
        .trim()
        .rsplit("http://")
        .next()
        .and_then(|a| a.parse().ok())
        .unwrap_or_else(|| panic!("no address in {line:?}"));
    (child, addr)
}

async fn trials(addr: SocketAddr) -> Vec<Value> {
    reqwest::get(format!("http://{addr}/api/trials"))
        .await
        .unwrap()
        .json::<Vec<Value>>()
        .await
        .unwrap()
}

async fn create(addr: SocketAddr, body: Value) -> Value {
    let r = reqwest::Client::new()
        .post(format!("http://{addr}/api/sessions"))
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 201);
    r.json().await.unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkill_mid_session_loses_no_finished_trial() {
    let dir = std::env::temp_dir().join(format!("pirate-crash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let db = dir.join("study.sqlite");
    let (mut child, addr) = serve(&db);
    create(
        addr,
        json!({"scenario": "straight-2m", "controller": "naive-drive", "speed": 16.0}),
    )
    .await;
    let t0 = Instant::now();
    while trials(addr).await.is_empty() {
        assert!(t0.elapsed() < Duration::from_secs(60), "no trial recorded");
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    create(
        addr,
        json!({"scenario": "eval-5-junction", "controller": "scripted", "speed": 4.0}),
    )
    .await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    child.kill().expect("SIGKILL");
    child.wait().unwrap();

    let (mut again, addr) = serve(&db);
    let after = trials(addr).await;
    again.kill().unwrap();
    again.wait().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(after.len(), 1, "{after:?}");
    assert_eq!(after[0]["controller"]["agent"], "naive-drive");
    assert_eq!(after[0]["success"], true);
}
