//! [`Authorized`]: the extractor that lets a request create, change or drive sessions only
//! with the server's token (on an open loopback server, always).

use super::routes::TokenQuery;
use super::{AppError, AppState};
use crate::protocol::ErrorCode;
use axum::extract::{FromRequestParts, Query};
use axum::http::request::Parts;
use axum::http::{HeaderMap, Uri};

/// Proof that a request may control sessions; extracting it refuses others with
/// `401 unauthorized`.
#[derive(Clone, Copy, Debug)]
pub struct Authorized;

impl Authorized {
    /// Whether a request with these headers and URI may control sessions (the token as
    /// `Authorization: Bearer …` or `?token=`).
    pub fn allows(headers: &HeaderMap, uri: &Uri, state: &AppState) -> bool {
        let token = Query::<TokenQuery>::try_from_uri(uri)
            .map(|q| q.0.token)
            .unwrap_or_default();
        state.access.allows(headers, token.as_deref())
    }
}

impl FromRequestParts<AppState> for Authorized {
    type Rejection = AppError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, AppError> {
        if Self::allows(&parts.headers, &parts.uri, state) {
            Ok(Authorized)
        } else {
            Err(AppError::new(
                ErrorCode::Unauthorized,
                "this needs the server's token (Authorization: Bearer TOKEN or ?token=TOKEN)",
            ))
        }
    }
}
