//! The HTTP API: catalogue (scenarios, agents), sessions and the study results.

use super::AppState;
use crate::protocol::{
    AgentEntry, ApiError, ControlCommand, CreateSession, Health, ScenarioEntry, CODE_CONFLICT,
    CODE_INTERNAL, CODE_NOT_FOUND, CODE_UNAUTHORIZED,
};
use crate::session::{CreateError, SessionCommand};
use crate::study::{results_csv, StudyDb, TrialFilter};
use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Deserialize;

/// An API error response with its status.
pub fn error(status: StatusCode, code: &str, message: impl Into<String>) -> Response {
    (
        status,
        Json(ApiError {
            error: message.into(),
            code: code.to_string(),
        }),
    )
        .into_response()
}

fn forbidden() -> Response {
    error(
        StatusCode::UNAUTHORIZED,
        CODE_UNAUTHORIZED,
        "this needs the server's token (Authorization: Bearer TOKEN or ?token=TOKEN)",
    )
}

/// The response for a session id that does not exist.
pub fn no_session(id: &str) -> Response {
    error(
        StatusCode::NOT_FOUND,
        CODE_NOT_FOUND,
        format!("session `{id}` does not exist"),
    )
}

/// The optional `?token=` of a request.
#[derive(Debug, Default, Deserialize)]
pub struct TokenQuery {
    /// The server's token.
    pub token: Option<String>,
}

/// `GET /api/health`.
pub async fn health() -> Response {
    Json(Health::ok()).into_response()
}

/// `GET /api/scenarios`: the bundled scenarios.
pub async fn scenarios() -> Response {
    let list: Vec<ScenarioEntry> = pirate_sim::scenario::bundled()
        .iter()
        .map(ScenarioEntry::from)
        .collect();
    Json(list).into_response()
}

/// `GET /api/agents`: every registered agent.
pub async fn agents() -> Response {
    let list: Vec<AgentEntry> = pirate_policies::registry::list()
        .iter()
        .map(AgentEntry::from)
        .collect();
    Json(list).into_response()
}

/// `POST /api/sessions`.
pub async fn create_session(
    State(st): State<AppState>,
    headers: HeaderMap,
    Query(q): Query<TokenQuery>,
    body: Result<Json<CreateSession>, JsonRejection>,
) -> Response {
    if !st.access.allows(&headers, q.token.as_deref()) {
        return forbidden();
    }
    let Json(req) = match body {
        Ok(b) => b,
        Err(e) => return error(StatusCode::BAD_REQUEST, "bad_json", e.body_text()),
    };
    let manager = st.manager.clone();
    let created = tokio::task::spawn_blocking(move || manager.create(&req)).await;
    match created {
        Ok(Ok(session)) => (StatusCode::CREATED, Json(session.info())).into_response(),
        Ok(Err(CreateError::Invalid { code, message })) if code == CODE_INTERNAL => {
            error(StatusCode::INTERNAL_SERVER_ERROR, code, message)
        }
        Ok(Err(CreateError::Invalid { code, message })) if code == CODE_CONFLICT => {
            error(StatusCode::CONFLICT, code, message)
        }
        Ok(Err(CreateError::Invalid { code, message })) => {
            error(StatusCode::BAD_REQUEST, code, message)
        }
        Ok(Err(e @ CreateError::Full(_))) => {
            error(StatusCode::CONFLICT, CODE_CONFLICT, e.to_string())
        }
        Err(e) => error(
            StatusCode::INTERNAL_SERVER_ERROR,
            CODE_INTERNAL,
            e.to_string(),
        ),
    }
}

/// `GET /api/sessions`.
pub async fn list_sessions(State(st): State<AppState>) -> Response {
    Json(st.manager.list()).into_response()
}

/// `GET /api/sessions/{id}`.
pub async fn get_session(State(st): State<AppState>, Path(id): Path<String>) -> Response {
    match st.manager.get(&id) {
        Some(s) => Json(s.info()).into_response(),
        None => no_session(&id),
    }
}

/// `POST /api/sessions/{id}/{pause|resume|reset|step}`.
pub async fn control_session(
    State(st): State<AppState>,
    headers: HeaderMap,
    Query(q): Query<TokenQuery>,
    Path((id, command)): Path<(String, String)>,
) -> Response {
    if !st.access.allows(&headers, q.token.as_deref()) {
        return forbidden();
    }
    let command = match command.as_str() {
        "pause" => ControlCommand::Pause,
        "resume" => ControlCommand::Resume,
        "reset" => ControlCommand::Reset,
        "step" => ControlCommand::Step,
        other => {
            return error(
                StatusCode::NOT_FOUND,
                CODE_NOT_FOUND,
                format!("no session command `{other}`; use pause, resume, reset or step"),
            )
        }
    };
    let Some(s) = st.manager.get(&id) else {
        return no_session(&id);
    };
    if !s.send(SessionCommand::Control(command)) {
        return error(StatusCode::CONFLICT, CODE_CONFLICT, "the session has ended");
    }
    Json(s.info()).into_response()
}

/// Whether `id` can name a recording file: 1 to 64 ASCII letters, digits, `-` or `_` (session
/// ids are `s<n>-<hex>`), so it never reaches outside the recordings directory.
fn plain_id(id: &str) -> bool {
    (1..=64).contains(&id.len())
        && id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// `GET /api/sessions/{id}/recording.rrd`: the session's rerun recording so far; for a
/// session that is gone (deleted, expired, or from an earlier run of the server), the file
/// its last episode end wrote to the recordings directory.
pub async fn recording(State(st): State<AppState>, Path(id): Path<String>) -> Response {
    let read = match st.manager.get(&id) {
        Some(s) => {
            let Some(rec) = s.recorder.clone() else {
                return error(
                    StatusCode::NOT_FOUND,
                    CODE_NOT_FOUND,
                    format!("session `{id}` is not recorded"),
                );
            };
            tokio::task::spawn_blocking(move || rec.bytes()).await
        }
        None => {
            let Some(file) = st
                .recordings
                .as_ref()
                .filter(|_| plain_id(&id))
                .map(|dir| dir.join(format!("{id}.rrd")))
                .filter(|f| f.is_file())
            else {
                return no_session(&id);
            };
            tokio::task::spawn_blocking(move || {
                std::fs::read(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))
            })
            .await
        }
    };
    match read {
        Ok(Ok(bytes)) => (
            [
                (header::CONTENT_TYPE, "application/octet-stream".to_string()),
                (
                    header::CONTENT_DISPOSITION,
                    format!("attachment; filename=\"{id}.rrd\""),
                ),
            ],
            bytes,
        )
            .into_response(),
        Ok(Err(e)) => error(
            StatusCode::INTERNAL_SERVER_ERROR,
            CODE_INTERNAL,
            e.to_string(),
        ),
        Err(e) => error(
            StatusCode::INTERNAL_SERVER_ERROR,
            CODE_INTERNAL,
            e.to_string(),
        ),
    }
}

/// `DELETE /api/sessions/{id}`.
pub async fn delete_session(
    State(st): State<AppState>,
    headers: HeaderMap,
    Query(q): Query<TokenQuery>,
    Path(id): Path<String>,
) -> Response {
    if !st.access.allows(&headers, q.token.as_deref()) {
        return forbidden();
    }
    if st.manager.remove(&id) {
        StatusCode::NO_CONTENT.into_response()
    } else {
        no_session(&id)
    }
}

/// Trials listed when the query gives no `limit`, and the most it may ask for.
const TRIALS_DEFAULT: u32 = 100;
const TRIALS_MAX: u32 = 1000;

/// Runs a database call off the async executor; a failure becomes a `500` response.
async fn with_db<T: Send + 'static>(
    st: &AppState,
    f: impl FnOnce(&StudyDb) -> Result<T, crate::study::StudyError> + Send + 'static,
) -> Result<T, Response> {
    let db = st.db.clone();
    match tokio::task::spawn_blocking(move || f(&db)).await {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(error(
            StatusCode::INTERNAL_SERVER_ERROR,
            CODE_INTERNAL,
            e.to_string(),
        )),
        Err(e) => Err(error(
            StatusCode::INTERNAL_SERVER_ERROR,
            CODE_INTERNAL,
            e.to_string(),
        )),
    }
}

/// `GET /api/trials`.
pub async fn trials(State(st): State<AppState>, Query(mut f): Query<TrialFilter>) -> Response {
    f.limit = Some(f.limit.unwrap_or(TRIALS_DEFAULT).min(TRIALS_MAX));
    match with_db(&st, move |db| db.trials(&f)).await {
        Ok(t) => Json(t).into_response(),
        Err(r) => r,
    }
}

/// `GET /api/study/results`.
pub async fn results(State(st): State<AppState>) -> Response {
    match with_db(&st, |db| db.results()).await {
        Ok(r) => Json(r).into_response(),
        Err(r) => r,
    }
}

/// `GET /api/study/results.csv`.
pub async fn results_csv_route(State(st): State<AppState>) -> Response {
    match with_db(&st, |db| db.results()).await {
        Ok(r) => (
            [(header::CONTENT_TYPE, "text/csv; charset=utf-8")],
            results_csv(&r),
        )
            .into_response(),
        Err(r) => r,
    }
}
