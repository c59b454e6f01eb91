//! [`ErrorCode`], the machine code of every error the server answers, with its HTTP status,
//! and [`ProtocolError`]: why a client's message or request body was rejected.

use serde::{Deserialize, Serialize};

/// The machine code of an error answer (HTTP `ApiError.code`, WebSocket `error.code`),
/// serialised snake_case; [`ErrorCode::status`] is its HTTP status.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// The message or body is larger than its limit (413).
    TooLarge,
    /// Not JSON of the expected shape (400).
    BadJson,
    /// An action of the wrong length or out of range (400).
    BadAction,
    /// Not one of the three skills (400).
    BadSkill,
    /// A speed outside [0.1, 16] (400).
    BadSpeed,
    /// A frame rate outside (0, 60] (400).
    BadFrameHz,
    /// Not a bundled scenario's name (400).
    BadScenario,
    /// A controller name that is empty, too long or not printable (400).
    BadController,
    /// An operator name that is blank, too long or not printable (400).
    BadOperator,
    /// A query parameter out of range (400).
    BadQuery,
    /// A driving message from a viewer without control (WebSocket only; 409 over HTTP).
    NotInControl,
    /// `controller` is neither `human` nor a known agent (400).
    UnknownAgent,
    /// A mutating request without the server's token (401).
    Unauthorized,
    /// No such route, session or recording (404).
    NotFound,
    /// The session's state does not allow it (409).
    Conflict,
    /// The server failed (500).
    Internal,
}

impl ErrorCode {
    /// Every code, in declaration order.
    pub const ALL: [ErrorCode; 16] = [
        ErrorCode::TooLarge,
        ErrorCode::BadJson,
        ErrorCode::BadAction,
        ErrorCode::BadSkill,
        ErrorCode::BadSpeed,
        ErrorCode::BadFrameHz,
        ErrorCode::BadScenario,
        ErrorCode::BadController,
        ErrorCode::BadOperator,
        ErrorCode::BadQuery,
        ErrorCode::NotInControl,
        ErrorCode::UnknownAgent,
        ErrorCode::Unauthorized,
        ErrorCode::NotFound,
        ErrorCode::Conflict,
        ErrorCode::Internal,
    ];

    /// The snake_case code, as serialised.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::TooLarge => "too_large",
            ErrorCode::BadJson => "bad_json",
            ErrorCode::BadAction => "bad_action",
            ErrorCode::BadSkill => "bad_skill",
            ErrorCode::BadSpeed => "bad_speed",
            ErrorCode::BadFrameHz => "bad_frame_hz",
            ErrorCode::BadScenario => "bad_scenario",
            ErrorCode::BadController => "bad_controller",
            ErrorCode::BadOperator => "bad_operator",
            ErrorCode::BadQuery => "bad_query",
            ErrorCode::NotInControl => "not_in_control",
            ErrorCode::UnknownAgent => "unknown_agent",
            ErrorCode::Unauthorized => "unauthorized",
            ErrorCode::NotFound => "not_found",
            ErrorCode::Conflict => "conflict",
            ErrorCode::Internal => "internal",
        }
    }

    /// The HTTP status of an answer with this code.
    pub fn status(self) -> u16 {
        match self {
            ErrorCode::TooLarge => 413,
            ErrorCode::Unauthorized => 401,
            ErrorCode::NotFound => 404,
            ErrorCode::Conflict | ErrorCode::NotInControl => 409,
            ErrorCode::Internal => 500,
            _ => 400,
        }
    }
}

impl std::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a client's message or request body was rejected: a short machine [`code`] and a
/// human message (the `Display` text) that says what was wrong and what is accepted.
///
/// [`code`]: ProtocolError::code
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProtocolError {
    /// The message or body is larger than the limit.
    #[error("message is {size} bytes, the limit is {limit} bytes")]
    TooLarge {
        /// Size of what was received (bytes).
        size: usize,
        /// The limit (bytes).
        limit: usize,
    },
    /// Not valid JSON, or not the shape of any message (unknown type, missing or unknown
    /// field, wrong value type, a number JSON cannot represent as a double).
    #[error("invalid message: {0}")]
    BadJson(String),
    /// An action with the wrong number of values, or a value that is not a number in [-1, 1].
    #[error("{0}")]
    BadAction(String),
    /// A skill name that is not one of the three skills.
    #[error("{0}")]
    BadSkill(String),
    /// A simulation speed factor outside [0.1, 16].
    #[error("{0}")]
    BadSpeed(String),
    /// A frame rate outside (0, 60].
    #[error("{0}")]
    BadFrameHz(String),
    /// A scenario name that is not a plain bundled-scenario name.
    #[error("{0}")]
    BadScenario(String),
    /// A controller name that is empty, too long or not printable.
    #[error("{0}")]
    BadController(String),
    /// An operator name that is too long or not printable.
    #[error("{0}")]
    BadOperator(String),
    /// A driving message (action, skill, control, speed) from a viewer that does not hold
    /// control of the session.
    #[error("{0}")]
    NotInControl(String),
}

impl ProtocolError {
    /// The machine code of this rejection.
    pub fn code(&self) -> ErrorCode {
        match self {
            ProtocolError::TooLarge { .. } => ErrorCode::TooLarge,
            ProtocolError::BadJson(_) => ErrorCode::BadJson,
            ProtocolError::BadAction(_) => ErrorCode::BadAction,
            ProtocolError::BadSkill(_) => ErrorCode::BadSkill,
            ProtocolError::BadSpeed(_) => ErrorCode::BadSpeed,
            ProtocolError::BadFrameHz(_) => ErrorCode::BadFrameHz,
            ProtocolError::BadScenario(_) => ErrorCode::BadScenario,
            ProtocolError::BadController(_) => ErrorCode::BadController,
            ProtocolError::BadOperator(_) => ErrorCode::BadOperator,
            ProtocolError::NotInControl(_) => ErrorCode::NotInControl,
        }
    }

    /// The human message (same as the `Display` text).
    pub fn message(&self) -> String {
        self.to_string()
    }
}

/// Checks a speed factor is finite and within [MIN_SPEED, MAX_SPEED]; `what` names it.
pub(crate) fn check_speed(what: &str, factor: f64) -> Result<(), ProtocolError> {
    use super::{MAX_SPEED, MIN_SPEED};
    if factor.is_finite() && (MIN_SPEED..=MAX_SPEED).contains(&factor) {
        Ok(())
    } else {
        Err(ProtocolError::BadSpeed(format!(
            "{what} {factor} is outside [{MIN_SPEED}, {MAX_SPEED}]"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_serialises_as_its_snake_case_text() {
        for c in ErrorCode::ALL {
            assert_eq!(serde_json::to_string(&c).unwrap(), format!("\"{c}\""));
            assert!((400..600).contains(&c.status()));
        }
        assert_eq!(ErrorCode::TooLarge.status(), 413);
    }
}
