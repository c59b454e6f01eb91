//! `pirate loadtest`: starts a server in-process on loopback, runs N agent sessions with M
//! WebSocket viewers each, and reports frames delivered against frames expected and each
//! session's achieved real-time factor. A benchmark: it reports, it does not judge.

use crate::app::{self, ServerConfig};
use crate::session::ManagerConfig;
use clap::Args;
use futures_util::StreamExt;
use std::net::SocketAddr;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::protocol::WebSocketConfig;

/// Options of `pirate loadtest`.
#[derive(Args, Debug, Clone)]
pub struct LoadTestArgs {
    /// Sessions running at once.
    #[arg(long, default_value_t = 8)]
    pub sessions: usize,
    /// Viewers per session.
    #[arg(long, default_value_t = 2)]
    pub viewers: usize,
    /// Frame rate each viewer asks for (Hz).
    #[arg(long, default_value_t = 30.0)]
    pub hz: f64,
    /// How long to run (s).
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// Agent driving every session.
    #[arg(long, default_value = "scripted")]
    pub agent: String,
    /// Scenario of every session.
    #[arg(long, default_value = "eval-5-junction")]
    pub scenario: String,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// What one session achieved.
#[derive(Debug, Clone, serde::Serialize)]
struct SessionLoad {
    id: String,
    frames: Vec<u64>,
    sim_s: f64,
    real_time_factor: f64,
}

/// Runs the load test.
pub fn run(args: LoadTestArgs) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Runtime::new()?;
    runtime.block_on(load(args))
}

async fn load(args: LoadTestArgs) -> anyhow::Result<()> {
    let dir = std::env::temp_dir().join(format!("pirate-loadtest-{}", std::process::id()));
    let config = ServerConfig {
        addr: "127.0.0.1:0".parse()?,
        db: dir.join("study.sqlite"),
        token: None,
        sessions: ManagerConfig {
            max_sessions: args.sessions,
            idle_timeout: Duration::from_secs(3600),
            ..ManagerConfig::default()
        },
        web_dir: dir.join("web"),
    };
    let running = app::start(config).await?;
    let addr = running.addr;
    let client = reqwest::Client::new();
    let mut ids = Vec::new();
    for _ in 0..args.sessions {
        let body = serde_json::json!({
            "scenario": args.scenario, "controller": args.agent, "frame_hz": args.hz
        });
        let r: serde_json::Value = client
            .post(format!("http://{addr}/api/sessions"))
            .json(&body)
            .send()
            .await?
            .json()
            .await?;
        let id = r["id"]
            .as_str()
            .ok_or_else(|| anyhow::anyhow!("no session created: {r}"))?;
        ids.push(id.to_string());
    }
    let start = Instant::now();
    let sim0: Vec<f64> = ids.iter().map(|id| sim_time(&running, id)).collect();
    let deadline = start + Duration::from_secs_f64(args.seconds);
    let mut viewers = Vec::new();
    for id in &ids {
        for _ in 0..args.viewers {
            viewers.push(tokio::spawn(count_frames(addr, id.clone(), deadline)));
        }
    }
    let mut counts = Vec::new();
    for v in viewers {
        counts.push(v.await??);
    }
    let wall = start.elapsed().as_secs_f64();
    let expected = (args.hz * args.seconds).floor() as u64;
    let sessions: Vec<SessionLoad> = ids
        .iter()
        .enumerate()
        .map(|(k, id)| {
            let sim = sim_time(&running, id) - sim0[k];
            SessionLoad {
                id: id.clone(),
                frames: counts[k * args.viewers..(k + 1) * args.viewers].to_vec(),
                sim_s: sim,
                real_time_factor: sim / wall,
            }
        })
        .collect();
    running.manager.stop_all();
    let _ = std::fs::remove_dir_all(&dir);
    let delivered: u64 = counts.iter().sum();
    let wanted = expected * counts.len() as u64;
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "sessions": args.sessions, "viewers": args.viewers, "hz": args.hz,
                "seconds": wall, "frames_expected_per_viewer": expected,
                "frames_delivered": delivered, "frames_expected": wanted,
                "per_session": sessions,
            })
        );
    } else {
        println!(
            "{} sessions × {} viewers at {} Hz for {:.1} s: {delivered} of {wanted} frames ({:.1}%)",
            args.sessions,
            args.viewers,
            args.hz,
            wall,
            100.0 * delivered as f64 / wanted.max(1) as f64
        );
        for s in &sessions {
            println!(
                "  {}  frames {:?}  sim {:.1} s  real-time factor {:.2}",
                s.id, s.frames, s.sim_s, s.real_time_factor
            );
        }
    }
    Ok(())
}

fn sim_time(running: &app::Running, id: &str) -> f64 {
    running
        .manager
        .get(id)
        .map_or(0.0, |s| s.info().sim_time_s as f64)
}

/// Counts the frames one viewer receives until `deadline`.
async fn count_frames(addr: SocketAddr, id: String, deadline: Instant) -> anyhow::Result<u64> {
    // A read buffer sized to the frames: the 128 KiB default is zeroed before every read,
    // which cost the load generator more than the server's own work.
    let config = WebSocketConfig::default().read_buffer_size(crate::app::ws::READ_BUFFER);
    let (mut ws, _) = tokio_tungstenite::connect_async_with_config(
        format!("ws://{addr}/api/sessions/{id}/ws"),
        Some(config),
        false,
    )
    .await?;
    let mut frames = 0;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(frames);
        }
        match tokio::time::timeout(left, ws.next()).await {
            Err(_) => return Ok(frames),
            Ok(None) => return Ok(frames),
            Ok(Some(msg)) => {
                if let tokio_tungstenite::tungstenite::Message::Text(t) = msg? {
                    if t.as_str().starts_with(r#"{"type":"frame""#) {
                        frames += 1;
                    }
                }
            }
        }
    }
}
