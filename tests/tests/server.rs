//! End-to-end tests of the server, as a client sees it: HTTP routes, the WebSocket of a
//! session, the study database, limits, access and malformed input.

use futures_util::{SinkExt, StreamExt};
use pirate_server::app::{self, ServerConfig};
use pirate_server::session::ManagerConfig;
use pirate_tests::{temp_dir, TempDir};
use serde_json::{json, Value};
use std::net::SocketAddr;
use std::os::unix::process::CommandExt;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

fn config(dir: &TempDir, token: Option<&str>, max_sessions: usize) -> ServerConfig {
    ServerConfig {
        addr: "127.0.0.1:0".parse().unwrap(),
        db: dir.path().join("study.sqlite"),
        token: token.map(str::to_string),
        sessions: ManagerConfig {
            max_sessions,
            idle_timeout: Duration::from_secs(600),
            recordings: Some(dir.path().join("recordings")),
            ..ManagerConfig::default()
        },
        web_dir: dir.path().join("web"),
    }
}

async fn start(dir: &TempDir, token: Option<&str>, max_sessions: usize) -> SocketAddr {
    app::start(config(dir, token, max_sessions))
        .await
        .unwrap()
        .addr
}

async fn create(addr: SocketAddr, body: Value) -> (u16, Value) {
    let r = reqwest::Client::new()
        .post(format!("http://{addr}/api/sessions"))
        .json(&body)
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    (status, r.json().await.unwrap_or(Value::Null))
}

/// `DELETE /api/sessions/{id}`: the answer's status.
async fn delete(addr: SocketAddr, id: &str) -> u16 {
    reqwest::Client::new()
        .delete(format!("http://{addr}/api/sessions/{id}"))
        .send()
        .await
        .unwrap()
        .status()
        .as_u16()
}

async fn get(addr: SocketAddr, path: &str) -> Value {
    reqwest::get(format!("http://{addr}{path}"))
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

async fn connect(addr: SocketAddr, id: &str) -> Ws {
    let (ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/api/sessions/{id}/ws"))
        .await
        .unwrap();
    ws
}

/// The next JSON message of type `kind` (skipping others), within `timeout`.
async fn next_of(ws: &mut Ws, kind: &str, timeout: Duration) -> Value {
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let msg = tokio::time::timeout(left, ws.next())
            .await
            .unwrap_or_else(|_| panic!("no `{kind}` message within {timeout:?}"))
            .expect("socket open")
            .expect("message");
        if let Message::Text(t) = msg {
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            if v["type"] == kind {
                return v;
            }
        }
    }
}

/// The newest frame: reads what is queued on the socket (the client fell behind while the
/// test slept) for a moment and returns the last frame among it.
async fn latest_frame(ws: &mut Ws) -> Value {
    let mut last = next_of(ws, "frame", Duration::from_secs(5)).await;
    let until = Instant::now() + Duration::from_millis(300);
    while let Ok(Some(Ok(msg))) =
        tokio::time::timeout(until.saturating_duration_since(Instant::now()), ws.next()).await
    {
        if let Message::Text(t) = msg {
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            if v["type"] == "frame" {
                last = v;
            }
        }
    }
    last
}

async fn send(ws: &mut Ws, v: Value) {
    ws.send(Message::Text(v.to_string().into())).await.unwrap();
}

fn drive(wheels: f64) -> Value {
    let mut a = vec![wheels; 6];
    a.extend([0.3, 0.3, 0.0, 0.3, 0.3, 0.0]);
    json!({"type": "action", "action": a})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_human_session_streams_its_scene_and_frames_and_follows_actions() {
    let dir = temp_dir("server-human");
    let addr = start(&dir, None, 4).await;
    assert_eq!(get(addr, "/api/health").await["status"], "ok");
    let (status, info) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "human", "speed": 2.0}),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    let id = info["id"].as_str().unwrap().to_string();
    let mut ws = connect(addr, &id).await;
    let scene = next_of(&mut ws, "scene", Duration::from_secs(5)).await;
    assert!(
        scene["centerline"].as_array().unwrap().len() > 100,
        "{scene}"
    );
    let first = next_of(&mut ws, "frame", Duration::from_secs(5)).await;
    assert_eq!(first["links"].as_array().unwrap().len(), 6);
    let p0 = first["progress_m"].as_f64().unwrap();

    send(&mut ws, drive(1.0)).await;
    let err = next_of(&mut ws, "error", Duration::from_secs(5)).await;
    assert_eq!(err["code"], "not_in_control", "{err}");
    send(&mut ws, json!({"type": "take_control"})).await;
    let granted = next_of(&mut ws, "event", Duration::from_secs(5)).await;
    assert_eq!(granted["event"], "control_granted", "{granted}");
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(3) {
        send(&mut ws, drive(1.0)).await;
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let frame = latest_frame(&mut ws).await;
    let p1 = frame["progress_m"].as_f64().unwrap();
    assert!(p1 > p0 + 0.2, "driving moved the robot from {p0} to {p1}");
    // The same action 30 times over is one operator input.
    assert_eq!(frame["inputs"], 1, "{frame}");

    // Dead-man: no input for well over 0.5 s stops the wheels.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let a = latest_frame(&mut ws).await["progress_m"].as_f64().unwrap();
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let b = latest_frame(&mut ws).await["progress_m"].as_f64().unwrap();
    assert!(
        (b - a).abs() < 0.02,
        "without input the robot went on from {a} to {b}"
    );

    let reset = reqwest::Client::new()
        .post(format!("http://{addr}/api/sessions/{id}/reset"))
        .send()
        .await
        .unwrap();
    assert_eq!(reset.status().as_u16(), 200);
    let again = next_of(&mut ws, "scene", Duration::from_secs(5)).await;
    assert_eq!(again["session"], id.as_str(), "{again}");
    let listed = get(addr, "/api/sessions").await;
    assert_eq!(listed.as_array().unwrap().len(), 1);
    assert_eq!(delete(addr, &id).await, 204);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_agent_session_runs_to_the_end_and_its_trial_is_in_the_results() {
    let dir = temp_dir("server-agent");
    let addr = start(&dir, None, 4).await;
    // An agent drives alone: its session takes no operator's name.
    let (status, err) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "naive-drive", "operator": "ci"}),
    )
    .await;
    assert_eq!(status, 400, "{err}");
    assert_eq!(err["code"], "bad_operator", "{err}");
    assert!(
        err["error"].as_str().unwrap().contains("`naive-drive`"),
        "{err}"
    );
    let (status, info) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "naive-drive", "speed": 16.0}),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    let id = info["id"].as_str().unwrap().to_string();
    let mut ws = connect(addr, &id).await;
    let ended = next_of(&mut ws, "episode_ended", Duration::from_secs(60)).await;
    assert_eq!(ended["reason"], "success", "{ended}");
    assert_eq!(ended["success"], true, "{ended}");
    let trial_id = ended["trial_id"].as_i64().expect("the episode is a trial");
    let trials = get(addr, "/api/trials?controller=naive-drive").await;
    let t = &trials.as_array().unwrap()[0];
    assert_eq!(t["id"], trial_id, "the event names the recorded trial");
    let by_id = get(addr, &format!("/api/trials?id={trial_id}")).await;
    assert_eq!(by_id.as_array().unwrap().len(), 1, "{by_id}");
    assert_eq!(by_id[0], *t);
    assert_eq!(t["scenario"], "straight-2m");
    assert_eq!(t["success"], true);
    assert_eq!(t["end_reason"], "success");
    assert_eq!(
        t["controller"],
        json!({"kind": "agent", "agent": "naive-drive"})
    );
    assert!(t["distance_m"].as_f64().unwrap() > 1.9, "{t}");
    let results = get(addr, "/api/study/results").await;
    let s = results
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["scenario"] == "straight-2m")
        .expect("straight-2m in the results");
    assert_eq!(s["controllers"][0]["controller"]["agent"], "naive-drive");
    assert_eq!(s["controllers"][0]["trials"], 1);
    let csv = reqwest::get(format!("http://{addr}/api/study/results.csv"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        csv.lines()
            .any(|l| l.starts_with("straight-2m,agent,naive-drive,1,1,")),
        "{csv}"
    );

    let rrd = reqwest::get(format!("http://{addr}/api/sessions/{id}/recording.rrd"))
        .await
        .unwrap();
    assert_eq!(rrd.status().as_u16(), 200);
    let bytes = rrd.bytes().await.unwrap();
    assert!(
        bytes.starts_with(b"RRF2"),
        "not an .rrd: {:?}",
        &bytes[..bytes.len().min(8)]
    );

    // Once the session is gone, its recording comes from the file its episode end wrote.
    assert_eq!(delete(addr, &id).await, 204);
    let kept = reqwest::get(format!("http://{addr}/api/sessions/{id}/recording.rrd"))
        .await
        .unwrap();
    assert_eq!(kept.status().as_u16(), 200);
    assert!(kept.bytes().await.unwrap().starts_with(b"RRF2"));
    for missing in ["s999-00000000", "..%2Fstudy"] {
        let r = reqwest::get(format!(
            "http://{addr}/api/sessions/{missing}/recording.rrd"
        ))
        .await
        .unwrap();
        assert_eq!(r.status().as_u16(), 404, "{missing}");
    }
}

/// Starts `naive-drive` on `straight-2m` at 16× and waits for its episode to end (it reaches
/// the end in about a second); returns the session's id.
async fn naive_drive_to_the_end(addr: SocketAddr) -> String {
    let (status, info) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "naive-drive", "speed": 16.0}),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    let id = info["id"].as_str().unwrap().to_string();
    let mut ws = connect(addr, &id).await;
    next_of(&mut ws, "episode_ended", Duration::from_secs(60)).await;
    id
}

/// `GET` of `path` as text, with its status.
async fn get_text(addr: SocketAddr, path: &str) -> (u16, String) {
    let r = reqwest::get(format!("http://{addr}{path}")).await.unwrap();
    (r.status().as_u16(), r.text().await.unwrap())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ending_a_study_episode_midway_records_an_aborted_trial_with_its_recording() {
    let dir = temp_dir("server-abort");
    let addr = start(&dir, None, 4).await;
    let free_id = naive_drive_to_the_end(addr).await;
    let (status, info) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "human", "mode": "study", "operator": "P01"}),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    let id = info["id"].as_str().unwrap().to_string();
    let mut ws = connect(addr, &id).await;
    send(&mut ws, json!({"type": "take_control"})).await;
    let granted = next_of(&mut ws, "event", Duration::from_secs(5)).await;
    assert_eq!(granted["event"], "control_granted", "{granted}");
    // Two operator inputs: driving, then slower; the same action sent again is not one.
    send(&mut ws, drive(1.0)).await;
    for _ in 0..20 {
        tokio::time::sleep(Duration::from_millis(50)).await;
        send(&mut ws, drive(1.0)).await;
    }
    send(&mut ws, drive(0.5)).await;
    send(&mut ws, drive(0.5)).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let frame = latest_frame(&mut ws).await;
    assert_eq!(frame["inputs"], 2, "{frame}");
    assert!(frame["steps"].as_u64().unwrap() > 0, "{frame}");

    assert_eq!(delete(addr, &id).await, 204);
    let ended = next_of(&mut ws, "episode_ended", Duration::from_secs(5)).await;
    assert_eq!(ended["reason"], "aborted", "{ended}");
    let trial_id = ended["trial_id"]
        .as_i64()
        .expect("the aborted episode is a trial");
    let last = next_of(&mut ws, "event", Duration::from_secs(5)).await;
    assert_eq!(last["event"], "session_ended", "{last}");

    let t = &get(addr, &format!("/api/trials?id={trial_id}")).await[0];
    assert_eq!(t["session_id"], id.as_str(), "{t}");
    assert_eq!(t["end_reason"], "aborted", "{t}");
    assert_eq!(t["success"], false, "{t}");
    assert_eq!(t["mode"], "study", "{t}");
    assert_eq!(t["operator"], "P01", "{t}");
    assert_eq!(t["inputs"], 2, "{t}");
    let rrd = reqwest::get(format!("http://{addr}/api/sessions/{id}/recording.rrd"))
        .await
        .unwrap();
    assert_eq!(
        rrd.status().as_u16(),
        200,
        "the aborted session's recording"
    );
    assert!(rrd.bytes().await.unwrap().starts_with(b"RRF2"));

    // The results of one mode hold only its trials.
    let scenarios_of = |results: &Value| -> Vec<(String, String)> {
        results
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|s| {
                s["controllers"].as_array().unwrap().iter().map(|c| {
                    (
                        s["scenario"].as_str().unwrap().to_owned(),
                        c["controller"]["kind"].as_str().unwrap().to_owned(),
                    )
                })
            })
            .collect()
    };
    let pair = |kind: &str| ("straight-2m".to_owned(), kind.to_owned());
    let study = get(addr, "/api/study/results?mode=study").await;
    assert_eq!(scenarios_of(&study), [pair("human")], "{study}");
    let free = get(addr, "/api/study/results?mode=free").await;
    assert_eq!(scenarios_of(&free), [pair("agent")], "{free}");
    let both = get(addr, "/api/study/results").await;
    assert_eq!(scenarios_of(&both).len(), 2, "{both}");
    let (status, csv) = get_text(addr, "/api/study/results.csv?mode=study").await;
    assert_eq!(status, 200);
    assert_eq!(csv.lines().count(), 2, "{csv}");
    assert!(
        csv.lines()
            .nth(1)
            .unwrap()
            .starts_with("straight-2m,human,human,1,0,"),
        "{csv}"
    );
    let (status, err) = get_text(addr, "/api/study/results?mode=both").await;
    assert_eq!(status, 400, "{err}");
    assert!(err.contains("bad_query"), "{err}");

    // The per-trial CSV: one row per trial, oldest first.
    let (status, csv) = get_text(addr, "/api/trials.csv").await;
    assert_eq!(status, 200);
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header[0], "id");
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    assert_eq!(&rows[0][column("session_id")], free_id.as_str());
    assert_eq!(&rows[0][column("end_reason")], "success");
    assert_eq!(&rows[1][column("id")], trial_id.to_string().as_str());
    assert_eq!(&rows[1][column("end_reason")], "aborted");
    assert_eq!(&rows[1][column("operator")], "P01");
    let (_, study_csv) = get_text(addr, "/api/trials.csv?mode=study").await;
    assert_eq!(study_csv.lines().count(), 2, "{study_csv}");
}

/// Why a rerun test fails when the rerun CLI (PyPI `rerun-sdk` 0.36.3, installed by
/// `.ci/run`) cannot be started.
fn no_rerun(e: std::io::Error) -> String {
    format!("cannot run the rerun CLI ({e}): pip install rerun-sdk==0.36.3")
}

/// `rerun rrd verify` accepts a finished session's recording as the server serves it.
/// A child process and its process group, ended (every process in the group) when this is
/// dropped, on every path out of a test, a failing one included.
struct ProcessGroup(std::process::Child);

impl Drop for ProcessGroup {
    fn drop(&mut self) {
        let group = format!("-{}", self.0.id());
        let _ = std::process::Command::new("kill")
            .args(["-TERM", "--", &group])
            .status();
        let _ = self.0.wait();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(
    no_rerun,
    ignore = "needs the rerun CLI: pip install rerun-sdk==0.36.3"
)]
async fn rerun_verifies_a_finished_sessions_recording() {
    let dir = temp_dir("server-verify");
    let addr = start(&dir, None, 2).await;
    let id = naive_drive_to_the_end(addr).await;
    let bytes = reqwest::get(format!("http://{addr}/api/sessions/{id}/recording.rrd"))
        .await
        .unwrap()
        .bytes()
        .await
        .unwrap();
    let file = dir.path().join("downloaded.rrd");
    std::fs::write(&file, &bytes).unwrap();
    let out = std::process::Command::new("rerun")
        .args(["rrd", "verify"])
        .arg(&file)
        .output()
        .unwrap_or_else(|e| panic!("{}", no_rerun(e)));
    assert!(
        out.status.success(),
        "rerun rrd verify refused the recording: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn thousands_of_malformed_messages_each_get_an_error_and_the_session_goes_on() {
    let dir = temp_dir("server-fuzz");
    let addr = start(&dir, None, 4).await;
    let (_, info) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "human"}),
    )
    .await;
    let id = info["id"].as_str().unwrap().to_string();
    let mut ws = connect(addr, &id).await;
    next_of(&mut ws, "scene", Duration::from_secs(5)).await;
    send(&mut ws, json!({"type": "take_control"})).await;
    next_of(&mut ws, "event", Duration::from_secs(5)).await;
    let huge = format!(
        "{{\"type\":\"action\",\"action\":[{}]}}",
        "0.1,".repeat(20_000)
    );
    let bad: Vec<String> = vec![
        "not json".into(),
        "{".into(),
        "[]".into(),
        "null".into(),
        r#"{"type":"fly"}"#.into(),
        r#"{"type":"action"}"#.into(),
        r#"{"type":"action","action":[1,2,3]}"#.into(),
        r#"{"type":"action","action":"zero"}"#.into(),
        r#"{"type":"action","action":[0,0,0,0,0,0,0,0,0,0,0,2]}"#.into(),
        r#"{"type":"action","action":[0,0,0,0,0,0,0,0,0,0,0,1e400]}"#.into(),
        r#"{"type":"action","action":[0,0,0,0,0,0,0,0,0,0,0,NaN]}"#.into(),
        r#"{"type":"speed","factor":-1}"#.into(),
        r#"{"type":"skill","skill":"fly"}"#.into(),
        r#"{"type":"control","command":"explode"}"#.into(),
        huge,
        "[".repeat(10_000),
    ];
    let n = 2_000;
    for i in 0..n {
        ws.send(Message::Text(bad[i % bad.len()].clone().into()))
            .await
            .unwrap();
        let reply = next_of(&mut ws, "error", Duration::from_secs(5)).await;
        assert!(!reply["message"].as_str().unwrap().is_empty(), "{reply}");
    }
    let before = latest_frame(&mut ws).await["steps"].as_u64().unwrap();
    send(&mut ws, drive(1.0)).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let after = latest_frame(&mut ws).await["steps"].as_u64().unwrap();
    assert!(
        after > before,
        "the session stopped stepping ({before} -> {after})"
    );
    let info = get(addr, &format!("/api/sessions/{id}")).await;
    assert_eq!(info["status"], "running", "{info}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_requests_limits_and_tokens_are_refused_with_a_reason() {
    let dir = temp_dir("server-limits");
    let addr = start(&dir, None, 2).await;
    let (status, err) = create(
        addr,
        json!({"scenario": "../etc/passwd", "controller": "human"}),
    )
    .await;
    assert_eq!(status, 400, "{err}");
    let (status, err) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "nobody"}),
    )
    .await;
    assert_eq!(status, 400);
    assert_eq!(err["code"], "unknown_agent");
    assert!(err["error"].as_str().unwrap().contains("nobody"), "{err}");
    let (status, err) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "naive-drive", "human_master": true}),
    )
    .await;
    assert_eq!(status, 409);
    assert!(
        err["error"].as_str().unwrap().contains("hierarchical"),
        "{err}"
    );
    for _ in 0..2 {
        let (status, _) = create(
            addr,
            json!({"scenario": "straight-2m", "controller": "human"}),
        )
        .await;
        assert_eq!(status, 201);
    }
    let (status, err) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "human"}),
    )
    .await;
    assert_eq!(status, 409, "{err}");
    assert_eq!(err["code"], "conflict");
    assert!(err["error"].as_str().unwrap().contains("limit"), "{err}");
    let r = reqwest::get(format!("http://{addr}/../Cargo.toml"))
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 404);
    // A body over the 16 KiB limit is refused as too large, not as bad JSON.
    let big = json!({"scenario": "straight-2m", "controller": "human", "operator": "x".repeat(20 * 1024)});
    let r = reqwest::Client::new()
        .post(format!("http://{addr}/api/sessions"))
        .json(&big)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 413);
    let err = r.json::<Value>().await.unwrap();
    assert_eq!(err["code"], "too_large", "{err}");
    let r = reqwest::get(format!("http://{addr}/api/trials?limit=many"))
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 400);
    assert_eq!(r.json::<Value>().await.unwrap()["code"], "bad_query");

    let guarded_dir = temp_dir("server-token");
    let guarded = start(&guarded_dir, Some("s3cret"), 2).await;
    let (status, err) = create(
        guarded,
        json!({"scenario": "straight-2m", "controller": "human"}),
    )
    .await;
    assert_eq!(status, 401);
    assert_eq!(err["code"], "unauthorized");
    let r = reqwest::Client::new()
        .post(format!("http://{guarded}/api/sessions"))
        .bearer_auth("s3cret")
        .json(&json!({"scenario": "straight-2m", "controller": "human"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 201);
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let mut ws = connect(guarded, &id).await;
    next_of(&mut ws, "scene", Duration::from_secs(5)).await;
    send(&mut ws, json!({"type": "take_control"})).await;
    let denied = next_of(&mut ws, "event", Duration::from_secs(5)).await;
    assert_eq!(denied["event"], "control_denied", "{denied}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_human_master_picks_the_skills_of_the_scripted_agent() {
    let dir = temp_dir("server-master");
    let addr = start(&dir, None, 2).await;
    let (status, info) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "scripted", "human_master": true, "speed": 4.0}),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    let id = info["id"].as_str().unwrap().to_string();
    let mut ws = connect(addr, &id).await;
    next_of(&mut ws, "scene", Duration::from_secs(5)).await;
    send(&mut ws, json!({"type": "take_control"})).await;
    next_of(&mut ws, "event", Duration::from_secs(5)).await;
    send(&mut ws, drive(1.0)).await;
    let err = next_of(&mut ws, "error", Duration::from_secs(5)).await;
    assert_eq!(err["code"], "not_in_control", "{err}");
    send(&mut ws, json!({"type": "skill", "skill": "clamp-drive"})).await;
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let frame = latest_frame(&mut ws).await;
    assert_eq!(frame["skill"], "clamp-drive", "{frame}");
    assert!(frame["progress_m"].as_f64().unwrap() > 0.7, "{frame}");
}

/// A free loopback port (bound, then released).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(
    no_rerun,
    ignore = "needs the rerun CLI: pip install rerun-sdk==0.36.3"
)]
async fn a_live_rerun_viewer_receives_the_session() {
    let dir = temp_dir("server-live");
    let port = free_port();
    let saved = dir.path().join("live.rrd");
    // `rerun --save` listens for SDK connections and writes what arrives to a file.
    // In a process group of its own: `rerun` on PATH may be a wrapper that runs the viewer
    // as its child, which killing the wrapper alone would leave running.
    let _viewer = ProcessGroup(
        std::process::Command::new("rerun")
            .arg("--save")
            .arg(&saved)
            .args(["--port", &port.to_string()])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .process_group(0)
            .spawn()
            .unwrap_or_else(|e| panic!("{}", no_rerun(e))),
    );
    let deadline = Instant::now() + Duration::from_secs(20);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(Instant::now() < deadline, "rerun never listened on {port}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let mut cfg = config(&dir, None, 4);
    cfg.sessions.rerun_live = Some(format!("rerun+http://127.0.0.1:{port}/proxy"));
    let addr = app::start(cfg).await.unwrap().addr;
    let id = naive_drive_to_the_end(addr).await;
    assert_eq!(delete(addr, &id).await, 204);
    // The stream flushes when the session's recorder goes; give the viewer side a moment.
    let deadline = Instant::now() + Duration::from_secs(20);
    let bytes = loop {
        let bytes = std::fs::read(&saved).unwrap_or_default();
        let has_id = bytes.windows(id.len()).any(|w| w == id.as_bytes());
        if (bytes.len() > 20_000 && has_id) || Instant::now() > deadline {
            break bytes;
        }
        tokio::time::sleep(Duration::from_millis(250)).await;
    };
    assert!(
        bytes.starts_with(b"RRF2"),
        "{} bytes, not an .rrd",
        bytes.len()
    );
    assert!(bytes.len() > 20_000, "only {} bytes arrived", bytes.len());
    assert!(
        bytes.windows(id.len()).any(|w| w == id.as_bytes()),
        "the session's recording id never arrived"
    );
}

/// Every text message of a session's WebSocket until its `episode_ended`: the scene's text
/// and each frame's text by its `seq`.
async fn stream_until_ended(ws: &mut Ws) -> (String, std::collections::BTreeMap<u64, String>) {
    let mut scene = None;
    let mut frames = std::collections::BTreeMap::new();
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let msg = tokio::time::timeout(left, ws.next())
            .await
            .expect("the episode ends within two minutes")
            .expect("socket open")
            .expect("message");
        if let Message::Text(t) = msg {
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            match v["type"].as_str() {
                Some("scene") => scene = Some(t.to_string()),
                Some("frame") => {
                    frames.insert(v["seq"].as_u64().unwrap(), t.to_string());
                }
                Some("episode_ended") => break,
                _ => {}
            }
        }
    }
    (scene.expect("a scene first"), frames)
}

/// `GET` of `path` as bytes, with its status.
async fn get_bytes(addr: SocketAddr, path: &str) -> (u16, Vec<u8>) {
    let r = reqwest::get(format!("http://{addr}{path}")).await.unwrap();
    (r.status().as_u16(), r.bytes().await.unwrap().to_vec())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_finished_episode_replays_in_chunks_what_was_streamed_live() {
    let dir = temp_dir("server-replay");
    let addr = start(&dir, None, 4).await;
    let (status, info) = create(
        addr,
        json!({"scenario": "straight-2m", "controller": "scripted", "speed": 16.0, "frame_hz": 60}),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    let id = info["id"].as_str().unwrap().to_string();
    let mut ws = connect(addr, &id).await;
    let (live_scene, live) = stream_until_ended(&mut ws).await;
    let session = get(addr, &format!("/api/sessions/{id}")).await;
    let replay = session["replay"]
        .as_str()
        .unwrap_or_else(|| panic!("no replay named: {session}"))
        .to_string();
    assert_eq!(replay, format!("{id}-e1"));

    let info = get(addr, &format!("/api/replays/{replay}")).await;
    let frames = info["frames"].as_u64().unwrap();
    assert!(frames > 100, "{info}");
    assert_eq!(info["session_id"], id.as_str(), "{info}");
    assert_eq!(info["controller"]["agent"], "scripted", "{info}");
    let marks = info["marks"].as_array().unwrap();
    assert!(marks.iter().any(|m| m["kind"] == "skill"), "{info}");
    assert_eq!(marks.last().unwrap()["kind"], "event", "{info}");
    let trial = &get(addr, &format!("/api/trials?id={}", info["trial_id"])).await[0];
    assert_eq!(trial["replay"], replay.as_str(), "{trial}");

    // The chunks, of an odd size, hold every stored frame once, in order; each frame a viewer
    // got is stored byte for byte as it was sent.
    let mut stored: Vec<String> = Vec::new();
    let mut from = 0;
    while from < frames {
        let (status, body) = get_bytes(
            addr,
            &format!("/api/replays/{replay}/frames?from={from}&count=37"),
        )
        .await;
        assert_eq!(status, 200);
        let text = String::from_utf8(body).unwrap();
        let lines: Vec<String> = text.lines().map(str::to_string).collect();
        assert_eq!(lines.len() as u64, 37.min(frames - from), "chunk at {from}");
        stored.extend(lines);
        from += 37;
    }
    assert_eq!(stored.len() as u64, frames);
    let seqs: Vec<u64> = stored
        .iter()
        .map(|l| {
            serde_json::from_str::<Value>(l).unwrap()["seq"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert!(seqs.windows(2).all(|w| w[0] < w[1]), "seqs in order");
    let by_seq: std::collections::HashMap<u64, &String> =
        seqs.iter().copied().zip(&stored).collect();
    let mut compared = 0;
    for (seq, text) in &live {
        if let Some(s) = by_seq.get(seq) {
            assert_eq!(*s, text, "frame {seq}");
            compared += 1;
        }
    }
    assert_eq!(compared, live.len(), "every frame streamed live is stored");
    assert!(compared > 10, "{compared} live frames");
    let last: Value = serde_json::from_str(stored.last().unwrap()).unwrap();
    assert_eq!(last["status"], "ended");
    assert_eq!(last["end_reason"], info["end_reason"]);

    let (_, scene) = get_text(addr, &format!("/api/replays/{replay}/scene")).await;
    assert_eq!(
        serde_json::from_str::<Value>(&scene).unwrap(),
        serde_json::from_str::<Value>(&live_scene).unwrap()
    );
    let series = get(addr, &format!("/api/replays/{replay}/series?points=50")).await;
    let rows = series["frames"].as_array().unwrap();
    assert!(rows.len() <= 50 && rows.len() > 10, "{}", rows.len());
    assert_eq!(rows.last().unwrap().as_u64(), Some(frames - 1));
    let progress = series["values"][1].as_array().unwrap();
    assert_eq!(progress.len(), rows.len());
    assert!(
        progress.last().unwrap().as_f64() > progress[0].as_f64(),
        "{series}"
    );

    // The recording is the episode's file on disk.
    let file = dir
        .path()
        .join("recordings")
        .join(&replay)
        .join("recording.rrd");
    let on_disk = std::fs::read(&file).unwrap();
    let (status, served) = get_bytes(addr, &format!("/api/replays/{replay}/recording.rrd")).await;
    assert_eq!(status, 200);
    assert!(served.starts_with(b"RRF2"));
    assert_eq!(served, on_disk);

    // Bad ranges, ids and queries are refused with their code.
    for (path, code) in [
        (
            format!("/api/replays/{replay}/frames?from={frames}"),
            "bad_query",
        ),
        (format!("/api/replays/{replay}/frames?count=0"), "bad_query"),
        (
            format!("/api/replays/{replay}/frames?count=1001"),
            "bad_query",
        ),
        (format!("/api/replays/{replay}/frames?from=-1"), "bad_query"),
        (format!("/api/replays/{replay}/frames?frm=2"), "bad_query"),
        (
            format!("/api/replays/{replay}/series?points=1"),
            "bad_query",
        ),
        ("/api/replays/s999-00000000-e1".to_string(), "not_found"),
        (
            "/api/replays/..%2F..%2Fstudy.sqlite/frames".to_string(),
            "not_found",
        ),
        ("/api/replays/S1-E1/scene".to_string(), "not_found"),
        (format!("/api/replays/{id}-e2/recording.rrd"), "not_found"),
    ] {
        let (status, body) = get_text(addr, &path).await;
        let v: Value = serde_json::from_str(&body).unwrap_or(Value::Null);
        assert_eq!(v["code"], code, "{path}: {status} {body}");
    }
}

/// Waits until session `id` has taken at least `n` steps; returns its steps then.
async fn steps_past(addr: SocketAddr, id: &str, n: u64) -> u64 {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let s = get(addr, &format!("/api/sessions/{id}")).await;
        let steps = s["steps"].as_u64().unwrap();
        if steps >= n {
            return steps;
        }
        assert!(
            Instant::now() < deadline,
            "the session stalled at {steps} steps"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_running_episode_is_written_to_disk_as_it_runs_not_kept_in_memory() {
    let dir = temp_dir("server-streamed");
    let addr = start(&dir, None, 4).await;
    // naive-drive wedges at eval-5-junction's first bend and runs to its 8000-step limit.
    let (status, info) = create(
        addr,
        json!({"scenario": "eval-5-junction", "controller": "naive-drive", "speed": 16.0}),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    let id = info["id"].as_str().unwrap().to_string();
    let episode = dir.path().join("recordings").join(format!("{id}-e1"));
    let size = |name: &str| std::fs::metadata(episode.join(name)).map_or(0, |m| m.len());
    // Every frame but what one write buffer (8 KiB of offsets: 1024 frames) holds is on disk
    // while the episode runs, and the rerun recording grows on disk with it.
    let mut rrd_sizes = Vec::new();
    for n in [1500, 3000] {
        let steps = steps_past(addr, &id, n).await;
        let indexed = size("frames.idx") / 8;
        assert!(
            indexed + 1024 >= steps,
            "{indexed} frames on disk after {steps} steps"
        );
        assert!(
            size("frames.ndjson") > indexed * 1000,
            "frames of ~5 KB each"
        );
        rrd_sizes.push(size("recording.rrd"));
    }
    assert!(
        rrd_sizes[1] > rrd_sizes[0] + 100_000 && rrd_sizes[0] > 100_000,
        "the recording on disk did not grow with the episode: {rrd_sizes:?}"
    );
    // The running episode has no replay yet.
    let (status, _) = get_text(addr, &format!("/api/replays/{id}-e1")).await;
    assert_eq!(status, 404);
    assert_eq!(delete(addr, &id).await, 204);
    let info = get(addr, &format!("/api/replays/{id}-e1")).await;
    assert_eq!(info["end_reason"], "aborted", "{info}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn scenarios_of_a_directory_are_listed_previewed_and_run_by_name_only() {
    let dir = temp_dir("server-scenarios");
    let mut cfg = config(&dir, None, 4);
    cfg.sessions.scenarios = std::sync::Arc::new(
        pirate_server::catalog::ScenarioCatalog::with_dir(
            &pirate_tests::repo().join("tests/fixtures/scenarios"),
        )
        .unwrap(),
    );
    let addr = app::start(cfg).await.unwrap().addr;
    let list = get(addr, "/api/scenarios").await;
    let names: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert!(
        names.contains(&"long-bend") && names.contains(&"bend-1d"),
        "{names:?}"
    );
    let preview = get(addr, "/api/scenarios/long-bend/scene?seed=3").await;
    assert_eq!(preview["type"], "scene", "{preview}");
    assert_eq!(preview["scenario"], "long-bend");
    assert_eq!(preview["max_steps"], 12000);
    assert!(preview["centerline"].as_array().unwrap().len() > 100);
    for (path, code) in [
        ("/api/scenarios/no-such-pipe/scene", "bad_scenario"),
        (
            "/api/scenarios/..%2F..%2Fetc%2Fpasswd/scene",
            "bad_scenario",
        ),
        ("/api/scenarios/long-bend/scene?seed=-1", "bad_query"),
    ] {
        let (status, body) = get_text(addr, path).await;
        let v: Value = serde_json::from_str(&body).unwrap_or(Value::Null);
        assert_eq!(v["code"], code, "{path}: {status} {body}");
    }
    let (status, info) = create(
        addr,
        json!({"scenario": "long-bend", "controller": "naive-drive", "speed": 16.0}),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    let (status, refused) = create(
        addr,
        json!({"scenario": "tests/fixtures/scenarios/long-bend.toml", "controller": "human"}),
    )
    .await;
    assert_eq!(
        (status, refused["code"].as_str()),
        (400, Some("bad_scenario")),
        "{refused}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_max_replays_only_the_newest_finished_replays_stay() {
    let dir = temp_dir("server-max-replays");
    let mut cfg = config(&dir, None, 4);
    cfg.sessions.max_replays = Some(1);
    let addr = app::start(cfg).await.unwrap().addr;
    let first = naive_drive_to_the_end(addr).await;
    let second = naive_drive_to_the_end(addr).await;
    let (gone, _) = get_text(addr, &format!("/api/replays/{first}-e1")).await;
    let (kept, _) = get_text(addr, &format!("/api/replays/{second}-e1")).await;
    assert_eq!((gone, kept), (404, 200));
    assert!(!dir
        .path()
        .join("recordings")
        .join(format!("{first}-e1"))
        .exists());
}
