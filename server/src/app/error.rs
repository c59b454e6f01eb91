//! [`AppError`]: every error answer of the HTTP API, one type with `From` conversions so
//! handlers use `?`, answered as the status of its [`ErrorCode`] and an [`ApiError`] body.

use crate::protocol::{ApiError, ErrorCode, ProtocolError};
use crate::session::CreateError;
use crate::study::StudyError;
use axum::extract::rejection::{JsonRejection, QueryRejection};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;

/// An error answer: its machine code and a message for people.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{code}: {message}")]
pub struct AppError {
    /// The machine code; its HTTP status is the answer's.
    pub code: ErrorCode,
    /// What went wrong and what to do.
    pub message: String,
}

impl AppError {
    /// An error with `code` and `message`.
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
        }
    }

    /// `404 not_found` for a session id that does not exist.
    pub fn no_session(id: &str) -> Self {
        Self::new(
            ErrorCode::NotFound,
            format!("session `{id}` does not exist"),
        )
    }

    /// `500 internal` with `message`.
    pub fn internal(message: impl std::fmt::Display) -> Self {
        Self::new(ErrorCode::Internal, message.to_string())
    }
}

impl IntoResponse for AppError {
    fn into_response(self) -> Response {
        let status =
            StatusCode::from_u16(self.code.status()).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        (status, Json(ApiError::new(self.code, self.message))).into_response()
    }
}

impl From<ProtocolError> for AppError {
    fn from(e: ProtocolError) -> Self {
        Self::new(e.code(), e.message())
    }
}

impl From<CreateError> for AppError {
    fn from(e: CreateError) -> Self {
        match e {
            CreateError::Invalid { code, message } => Self::new(code, message),
            full @ CreateError::Full(_) => Self::new(ErrorCode::Conflict, full.to_string()),
        }
    }
}

impl From<StudyError> for AppError {
    fn from(e: StudyError) -> Self {
        Self::internal(e)
    }
}

impl From<tokio::task::JoinError> for AppError {
    fn from(e: tokio::task::JoinError) -> Self {
        Self::internal(format!("a server task failed: {e}"))
    }
}

/// A body that is not JSON of the right shape is `bad_json`; one over the size limit is
/// `too_large` (413), as the protocol promises.
impl From<JsonRejection> for AppError {
    fn from(e: JsonRejection) -> Self {
        let code = if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ErrorCode::TooLarge
        } else {
            ErrorCode::BadJson
        };
        Self::new(code, e.body_text())
    }
}

impl From<QueryRejection> for AppError {
    fn from(e: QueryRejection) -> Self {
        Self::new(ErrorCode::BadQuery, e.body_text())
    }
}
