//! The HTTP API: catalogue (scenarios, agents), sessions and the study results. Handlers
//! return [`AppError`] for every error answer; [`Authorized`] guards the mutating routes.

use super::{AppError, AppState, Authorized};
use crate::protocol::{
    AgentEntry, ControlCommand, CreateSession, ErrorCode, Health, Mode, ScenarioEntry, SessionInfo,
};
use crate::session::SessionCommand;
use crate::study::{results_csv, trials_csv, ScenarioResults, StudyDb, Trial, TrialFilter};
use axum::extract::rejection::{JsonRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Deserialize;

/// The optional `?token=` of a request.
#[derive(Debug, Default, Deserialize)]
pub struct TokenQuery {
    /// The server's token.
    pub token: Option<String>,
}

/// `GET /api/health`.
pub async fn health() -> Json<Health> {
    Json(Health::ok())
}

/// `GET /api/scenarios`: the server's scenarios (bundled and from `--scenarios DIR`).
pub async fn scenarios(State(st): State<AppState>) -> Json<Vec<ScenarioEntry>> {
    Json(
        st.manager
            .scenarios()
            .list()
            .iter()
            .map(ScenarioEntry::from)
            .collect(),
    )
}

/// The query of `GET /api/scenarios/{name}/scene`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreviewQuery {
    /// The seed (it picks a dynamic scenario's network); 0 when absent.
    pub seed: Option<u64>,
}

/// `GET /api/scenarios/{name}/scene?seed=S`: the `scene` message a session on the scenario
/// would start with, to preview its pipe.
pub async fn scenario_scene(
    State(st): State<AppState>,
    Path(name): Path<String>,
    query: Result<Query<PreviewQuery>, QueryRejection>,
) -> Result<Json<crate::protocol::ServerMessage>, AppError> {
    let Query(q) = query?;
    let manager = st.manager.clone();
    let scene =
        tokio::task::spawn_blocking(move || manager.preview(&name, q.seed.unwrap_or(0))).await??;
    Ok(Json(crate::protocol::ServerMessage::Scene(scene)))
}

/// `GET /api/agents`: every registered agent.
pub async fn agents(State(st): State<AppState>) -> Json<Vec<AgentEntry>> {
    Json(
        st.manager
            .registry()
            .list()
            .iter()
            .map(AgentEntry::from)
            .collect(),
    )
}

/// `POST /api/sessions`.
pub async fn create_session(
    State(st): State<AppState>,
    _: Authorized,
    body: Result<Json<CreateSession>, JsonRejection>,
) -> Result<(StatusCode, Json<SessionInfo>), AppError> {
    let Json(req) = body?;
    let manager = st.manager.clone();
    let session = tokio::task::spawn_blocking(move || manager.create(&req)).await??;
    Ok((StatusCode::CREATED, Json(session.info())))
}

/// `GET /api/sessions`.
pub async fn list_sessions(State(st): State<AppState>) -> Json<Vec<SessionInfo>> {
    Json(st.manager.list())
}

/// `GET /api/sessions/{id}`.
pub async fn get_session(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<SessionInfo>, AppError> {
    let s = st
        .manager
        .get(&id)
        .ok_or_else(|| AppError::no_session(&id))?;
    Ok(Json(s.info()))
}

/// `POST /api/sessions/{id}/{pause|resume|reset|step}`.
pub async fn control_session(
    State(st): State<AppState>,
    _: Authorized,
    Path((id, command)): Path<(String, String)>,
) -> Result<Json<SessionInfo>, AppError> {
    let command = match command.as_str() {
        "pause" => ControlCommand::Pause,
        "resume" => ControlCommand::Resume,
        "reset" => ControlCommand::Reset,
        "step" => ControlCommand::Step,
        other => {
            return Err(AppError::new(
                ErrorCode::NotFound,
                format!("no session command `{other}`; use pause, resume, reset or step"),
            ))
        }
    };
    let s = st
        .manager
        .get(&id)
        .ok_or_else(|| AppError::no_session(&id))?;
    if !s.send(SessionCommand::Control(command)) {
        return Err(AppError::new(ErrorCode::Conflict, "the session has ended"));
    }
    Ok(Json(s.info()))
}

/// `GET /api/sessions/{id}/recording.rrd`: the rerun recording of the session's latest
/// episode (the running one's as far as it is written), for a session that is running or
/// gone; a whole-session `ID.rrd` an earlier server version wrote is served as it is.
pub async fn recording(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, AppError> {
    let store = st
        .replays
        .clone()
        .ok_or_else(|| AppError::new(ErrorCode::NotFound, "this server records no sessions"))?;
    let key = id.clone();
    let file = tokio::task::spawn_blocking(move || store.session_recording(&key))
        .await?
        .ok_or_else(|| {
            AppError::new(
                ErrorCode::NotFound,
                format!("session `{id}` has no recording"),
            )
        })?;
    super::replays::rrd_file(file, &id).await
}

/// `DELETE /api/sessions/{id}`: answers once the session's thread is done, so a running
/// episode's aborted trial and the recording file are there when the answer is.
pub async fn delete_session(
    State(st): State<AppState>,
    _: Authorized,
    Path(id): Path<String>,
) -> Result<StatusCode, AppError> {
    let manager = st.manager.clone();
    let key = id.clone();
    if tokio::task::spawn_blocking(move || manager.remove(&key)).await? {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(AppError::no_session(&id))
    }
}

/// Trials listed when the query gives no `limit`, and the most it may ask for.
const TRIALS_DEFAULT: u32 = 100;
const TRIALS_MAX: u32 = 1000;

/// Runs a database call off the async executor.
async fn with_db<T: Send + 'static>(
    st: &AppState,
    f: impl FnOnce(&StudyDb) -> Result<T, crate::study::StudyError> + Send + 'static,
) -> Result<T, AppError> {
    let db = st.db.clone();
    Ok(tokio::task::spawn_blocking(move || f(&db)).await??)
}

/// `GET /api/trials`.
pub async fn trials(
    State(st): State<AppState>,
    filter: Result<Query<TrialFilter>, QueryRejection>,
) -> Result<Json<Vec<Trial>>, AppError> {
    let Query(mut f) = filter?;
    f.limit = Some(f.limit.unwrap_or(TRIALS_DEFAULT).min(TRIALS_MAX));
    Ok(Json(with_db(&st, move |db| db.trials(&f)).await?))
}

/// The query of `GET /api/study/results(.csv)`: only the trials of one mode, if given.
#[derive(Debug, Default, Deserialize)]
pub struct ResultsQuery {
    /// `free` or `study`; both when absent.
    pub mode: Option<Mode>,
}

/// `GET /api/study/results[?mode=free|study]`.
pub async fn results(
    State(st): State<AppState>,
    query: Result<Query<ResultsQuery>, QueryRejection>,
) -> Result<Json<Vec<ScenarioResults>>, AppError> {
    let Query(q) = query?;
    Ok(Json(with_db(&st, move |db| db.results(q.mode)).await?))
}

/// A CSV answer.
fn csv_response(text: String) -> Response {
    ([(header::CONTENT_TYPE, "text/csv; charset=utf-8")], text).into_response()
}

/// `GET /api/study/results.csv[?mode=free|study]`.
pub async fn results_csv_route(
    State(st): State<AppState>,
    query: Result<Query<ResultsQuery>, QueryRejection>,
) -> Result<Response, AppError> {
    let Query(q) = query?;
    let r = with_db(&st, move |db| db.results(q.mode)).await?;
    Ok(csv_response(results_csv(&r)))
}

/// `GET /api/trials.csv`: the trials `GET /api/trials` selects (every one when no `limit` is
/// given), oldest first, one row each.
pub async fn trials_csv_route(
    State(st): State<AppState>,
    filter: Result<Query<TrialFilter>, QueryRejection>,
) -> Result<Response, AppError> {
    let Query(f) = filter?;
    let mut trials = with_db(&st, move |db| db.trials(&f)).await?;
    trials.reverse();
    Ok(csv_response(trials_csv(&trials)))
}
