//! [`ProtocolError`]: why a client's message or request body was rejected.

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
    /// The short machine code: `too_large`, `bad_json`, `bad_action`, `bad_skill`,
    /// `bad_speed`, `bad_frame_hz`, `bad_scenario`, `bad_controller`, `bad_operator` or
    /// `not_in_control`.
    pub fn code(&self) -> &'static str {
        match self {
            ProtocolError::TooLarge { .. } => "too_large",
            ProtocolError::BadJson(_) => "bad_json",
            ProtocolError::BadAction(_) => "bad_action",
            ProtocolError::BadSkill(_) => "bad_skill",
            ProtocolError::BadSpeed(_) => "bad_speed",
            ProtocolError::BadFrameHz(_) => "bad_frame_hz",
            ProtocolError::BadScenario(_) => "bad_scenario",
            ProtocolError::BadController(_) => "bad_controller",
            ProtocolError::BadOperator(_) => "bad_operator",
            ProtocolError::NotInControl(_) => "not_in_control",
        }
    }

    /// Every code [`ProtocolError::code`] can return.
    pub const CODES: [&'static str; 10] = [
        "too_large",
        "bad_json",
        "bad_action",
        "bad_skill",
        "bad_speed",
        "bad_frame_hz",
        "bad_scenario",
        "bad_controller",
        "bad_operator",
        "not_in_control",
    ];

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
