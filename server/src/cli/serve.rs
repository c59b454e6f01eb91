//! `pirate serve` (and plain `pirate`): the HTTP/WebSocket server with the bundled scenarios
//! and models, the study database and the browser UI.

use crate::app::{self, ServerConfig};
use crate::catalog::{CatalogError, ScenarioCatalog};
use crate::session::ManagerConfig;
use clap::Args;
use pirate_policies::registry::Registry;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// Options of `pirate serve`.
#[derive(Args, Debug, Clone)]
pub struct ServeArgs {
    /// Address to listen on; anything but loopback needs --token.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// SQLite file of the study database (created on first start).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Token that clients must send to create, change or drive sessions.
    #[arg(long, env = "PIRATE_TOKEN")]
    pub token: Option<String>,
    /// Most sessions running at once.
    #[arg(long, default_value_t = 16)]
    pub max_sessions: usize,
    /// Seconds after which a session with no viewer and no command is ended.
    #[arg(long, default_value_t = 600)]
    pub idle_timeout_s: u64,
    /// Directory of the browser UI.
    #[arg(long)]
    pub web_dir: Option<PathBuf>,
    /// Directory every episode is recorded into, its `.rrd` and its replay in `SESSION-eN/`
    /// (default: `recordings/` in the data directory).
    #[arg(long)]
    pub recordings: Option<PathBuf>,
    /// Record no `.rrd` files and keep no replays.
    #[arg(long)]
    pub no_recordings: bool,
    /// Keep at most this many finished episodes' replays and recordings, removing the oldest
    /// after each episode (default: keep every one).
    #[arg(long)]
    pub max_replays: Option<usize>,
    /// Directory of scenario `.toml` files offered besides the bundled ones; every file is
    /// validated at start-up and the server refuses to start if one is invalid, naming each
    /// file and its problem.
    #[arg(long)]
    pub scenarios: Option<PathBuf>,
    /// Also stream every session live to the rerun viewer at HOST:PORT (`rerun` listens on
    /// 127.0.0.1:9876 by default).
    #[arg(long)]
    pub rerun_addr: Option<String>,
}

impl Default for ServeArgs {
    fn default() -> Self {
        Self {
            addr: "127.0.0.1:8080".parse().expect("a valid default address"),
            db: None,
            token: std::env::var("PIRATE_TOKEN").ok(),
            max_sessions: 16,
            idle_timeout_s: 600,
            web_dir: None,
            recordings: None,
            no_recordings: false,
            max_replays: None,
            scenarios: None,
            rerun_addr: None,
        }
    }
}

/// The data directory: `$PIRATE_DATA_DIR`, else `$XDG_DATA_HOME/pirate-hrl`, else
/// `~/.local/share/pirate-hrl`, else `./pirate-data`.
pub fn data_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("PIRATE_DATA_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_DATA_HOME") {
        return PathBuf::from(d).join("pirate-hrl");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".local/share/pirate-hrl");
    }
    PathBuf::from("pirate-data")
}

/// The UI directory of this source tree.
fn default_web_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../web"))
}

impl ServeArgs {
    /// The server configuration these options describe; fails when the `--scenarios`
    /// directory holds an invalid file (the error names each).
    pub fn config(&self) -> Result<ServerConfig, CatalogError> {
        let scenarios = match &self.scenarios {
            Some(dir) => ScenarioCatalog::with_dir(dir)?,
            None => ScenarioCatalog::bundled(),
        };
        Ok(ServerConfig {
            addr: self.addr,
            db: self
                .db
                .clone()
                .unwrap_or_else(|| data_dir().join("study.sqlite")),
            token: self.token.clone(),
            sessions: ManagerConfig {
                registry: Registry::bundled(),
                scenarios: Arc::new(scenarios),
                max_sessions: self.max_sessions,
                idle_timeout: Duration::from_secs(self.idle_timeout_s),
                recordings: (!self.no_recordings).then(|| {
                    self.recordings
                        .clone()
                        .unwrap_or_else(|| data_dir().join("recordings"))
                }),
                max_replays: self.max_replays,
                rerun_live: self
                    .rerun_addr
                    .as_ref()
                    .map(|a| format!("rerun+http://{a}/proxy")),
            },
            web_dir: self.web_dir.clone().unwrap_or_else(default_web_dir),
        })
    }
}

/// Runs the server until Ctrl-C or SIGTERM.
pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Runtime::new()?;
    runtime.block_on(async move {
        let running = app::start(args.config()?).await?;
        println!("pirate: serving on http://{}", running.addr);
        let manager = running.manager.clone();
        tokio::select! {
            r = running.task => { r??; }
            _ = super::signal::interrupted() => { tracing::info!("shutting down"); }
        }
        manager.stop_all();
        Ok(())
    })
}
