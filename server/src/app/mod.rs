//! The HTTP/WebSocket server: routes, access policy, static files from `web/`, and the
//! background task that ends idle sessions.

pub mod access;
pub mod auth;
pub mod error;
pub mod replays;
pub mod routes;
pub mod ws;

pub use auth::Authorized;
pub use error::AppError;

use crate::protocol::MAX_BODY_BYTES;
use crate::replay::ReplayStore;
use crate::session::{ManagerConfig, SessionManager};
use crate::study::StudyDb;
use access::Access;
use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use axum::Router;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;
use tower_http::services::ServeDir;

/// Everything the handlers share.
#[derive(Clone)]
pub struct AppState {
    /// The sessions.
    pub manager: Arc<SessionManager>,
    /// The study database.
    pub db: Arc<StudyDb>,
    /// Who may control.
    pub access: Arc<Access>,
    /// The episodes' replays and recordings (`None`: the server records none).
    pub replays: Option<ReplayStore>,
}

/// How to run a server.
#[derive(Clone, Debug)]
pub struct ServerConfig {
    /// Address to bind (port 0: any free port).
    pub addr: SocketAddr,
    /// SQLite file of the study database.
    pub db: PathBuf,
    /// Token required to control when not on loopback (and on loopback if given).
    pub token: Option<String>,
    /// Session limits.
    pub sessions: ManagerConfig,
    /// Directory of the browser UI.
    pub web_dir: PathBuf,
}

/// The router of the API and the static UI.
pub fn router(state: AppState, web_dir: PathBuf) -> Router {
    Router::new()
        .route("/api/health", get(routes::health))
        .route("/api/scenarios", get(routes::scenarios))
        .route("/api/scenarios/{name}/scene", get(routes::scenario_scene))
        .route("/api/agents", get(routes::agents))
        .route(
            "/api/sessions",
            post(routes::create_session).get(routes::list_sessions),
        )
        .route(
            "/api/sessions/{id}",
            get(routes::get_session).delete(routes::delete_session),
        )
        .route("/api/sessions/{id}/ws", get(ws::upgrade))
        .route("/api/sessions/{id}/recording.rrd", get(routes::recording))
        .route(
            "/api/sessions/{id}/{command}",
            post(routes::control_session),
        )
        .route("/api/replays/{id}", get(replays::info))
        .route("/api/replays/{id}/scene", get(replays::scene))
        .route("/api/replays/{id}/frames", get(replays::frames))
        .route("/api/replays/{id}/series", get(replays::series))
        .route("/api/replays/{id}/recording.rrd", get(replays::recording))
        .route("/api/trials", get(routes::trials))
        .route("/api/trials.csv", get(routes::trials_csv_route))
        .route("/api/study/results", get(routes::results))
        .route("/api/study/results.csv", get(routes::results_csv_route))
        .fallback_service(ServeDir::new(web_dir))
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .with_state(state)
}

/// A started server.
pub struct Running {
    /// The address it listens on.
    pub addr: SocketAddr,
    /// Its sessions.
    pub manager: Arc<SessionManager>,
    /// Resolves when the server stops.
    pub task: tokio::task::JoinHandle<std::io::Result<()>>,
}

/// Opens the database, binds the address and starts serving on the current runtime.
pub async fn start(config: ServerConfig) -> anyhow::Result<Running> {
    let access = Access::new(config.addr, config.token.clone())?;
    let db_path = config.db.clone();
    let db = tokio::task::spawn_blocking(move || StudyDb::open(&db_path)).await??;
    let db = Arc::new(db);
    let manager = Arc::new(SessionManager::new(
        config.sessions.clone(),
        Some(db.clone()),
    ));
    let state = AppState {
        manager: manager.clone(),
        db,
        access: Arc::new(access),
        replays: config.sessions.recordings.as_deref().map(ReplayStore::new),
    };
    let listener = tokio::net::TcpListener::bind(config.addr).await?;
    let addr = listener.local_addr()?;
    let app = router(state, config.web_dir.clone());
    let reaper = manager.clone();
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(Duration::from_secs(5));
        loop {
            tick.tick().await;
            let manager = reaper.clone();
            if let Ok(ids) = tokio::task::spawn_blocking(move || manager.expire_idle()).await {
                for id in ids {
                    tracing::info!(session = %id, "idle session expired");
                }
            }
        }
    });
    let task = tokio::spawn(async move { axum::serve(listener, app).await });
    tracing::info!(%addr, db = %config.db.display(), "serving");
    Ok(Running {
        addr,
        manager,
        task,
    })
}
