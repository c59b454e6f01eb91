//! The replay routes: a finished episode's info, scene, frames in chunks, plotted series and
//! rerun recording, read from the recordings directory by [`ReplayStore`] off the async
//! executor. A bad id is `404 not_found`, a range outside the episode `400 bad_query`.

use super::{AppError, AppState};
use crate::protocol::replay::{FramesQuery, ReplayInfo, ReplaySeries, SeriesQuery};
use crate::protocol::ErrorCode;
use crate::replay::{ReplayError, ReplayStore};
use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::Json;
use std::path::PathBuf;

impl From<ReplayError> for AppError {
    fn from(e: ReplayError) -> Self {
        let code = match e {
            ReplayError::NotFound(_) => ErrorCode::NotFound,
            ReplayError::BadQuery(_) => ErrorCode::BadQuery,
            ReplayError::Io(_) => ErrorCode::Internal,
        };
        Self::new(code, e.to_string())
    }
}

/// Runs `f` on the server's replay store off the async executor.
async fn with_store<T: Send + 'static>(
    st: &AppState,
    f: impl FnOnce(&ReplayStore) -> Result<T, ReplayError> + Send + 'static,
) -> Result<T, AppError> {
    let store = st
        .replays
        .clone()
        .ok_or_else(|| AppError::new(ErrorCode::NotFound, "this server records no replays"))?;
    Ok(tokio::task::spawn_blocking(move || f(&store)).await??)
}

/// `GET /api/replays/{id}`.
pub async fn info(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<ReplayInfo>, AppError> {
    Ok(Json(with_store(&st, move |s| s.info(&id)).await?))
}

/// `GET /api/replays/{id}/scene`: the episode's `scene` message.
pub async fn scene(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, AppError> {
    let text = with_store(&st, move |s| s.scene(&id)).await?;
    Ok(([(header::CONTENT_TYPE, "application/json")], text).into_response())
}

/// `GET /api/replays/{id}/frames?from=F&count=N`: frames F to F+N-1 as NDJSON.
pub async fn frames(
    State(st): State<AppState>,
    Path(id): Path<String>,
    query: Result<Query<FramesQuery>, QueryRejection>,
) -> Result<Response, AppError> {
    let Query(q) = query?;
    let bytes = with_store(&st, move |s| s.frames(&id, &q)).await?;
    Ok(([(header::CONTENT_TYPE, "application/x-ndjson")], bytes).into_response())
}

/// `GET /api/replays/{id}/series?points=N`.
pub async fn series(
    State(st): State<AppState>,
    Path(id): Path<String>,
    query: Result<Query<SeriesQuery>, QueryRejection>,
) -> Result<Json<ReplaySeries>, AppError> {
    let Query(q) = query?;
    Ok(Json(with_store(&st, move |s| s.series(&id, &q)).await?))
}

/// `GET /api/replays/{id}/recording.rrd`.
pub async fn recording(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, AppError> {
    let key = id.clone();
    let file = with_store(&st, move |s| s.recording(&key)).await?;
    rrd_file(file, &id).await
}

/// The `.rrd` file `file` as a download named `name.rrd`.
pub async fn rrd_file(file: PathBuf, name: &str) -> Result<Response, AppError> {
    let bytes = tokio::task::spawn_blocking(move || {
        std::fs::read(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))
    })
    .await?
    .map_err(AppError::internal)?;
    Ok((
        [
            (header::CONTENT_TYPE, "application/octet-stream".to_string()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{name}.rrd\""),
            ),
        ],
        bytes,
    )
        .into_response())
}
