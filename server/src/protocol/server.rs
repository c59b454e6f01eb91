//! Outbound WebSocket messages: what the session sends to its viewers.

use super::error::{ErrorCode, ProtocolError};
use super::frame::Frame;
use super::scene::Scene;
use pirate_sim::env::EndReason;
use serde::{Deserialize, Serialize};

/// A message from the session to a viewer, tagged by `type`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ServerMessage {
    /// The network and the robot: sent first on connect, and again if a new episode runs on
    /// another network (clients draw the latest one).
    Scene(Scene),
    /// The latest state of the session.
    Frame(Frame),
    /// A message of this viewer was rejected.
    Error {
        /// Machine code of the error.
        code: ErrorCode,
        /// What was wrong, for people.
        message: String,
    },
    /// The episode ended: how far it got, why, and the trial it was recorded as. The
    /// session then waits for a reset.
    EpisodeEnded {
        /// The study database's id of the trial, if the episode was recorded.
        trial_id: Option<i64>,
        /// Whether the robot reached the end point.
        success: bool,
        /// Progress at the end: the front module's arclength (m).
        distance_m: f32,
        /// Total centerline length of the network (m).
        network_length_m: f32,
        /// Control steps taken.
        steps: u32,
        /// Why it ended.
        reason: EndReason,
        /// What went wrong, when the simulation diverged or the controller failed.
        detail: Option<String>,
    },
    /// Something happened to the session or to this viewer's control of it.
    Event {
        /// What happened.
        event: EventKind,
        /// Details for people (who holds control, why the session ended, …).
        detail: String,
    },
}

/// What an [`ServerMessage::Event`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// This viewer now holds control of the session.
    ControlGranted,
    /// This viewer no longer holds control (it released it, or the session took it back).
    ControlReleased,
    /// `take_control` was refused (another viewer holds control, or no valid token).
    ControlDenied,
    /// The session was closed; the server closes the WebSocket after this message.
    SessionEnded,
    /// The session failed (the detail says how); the server closes the WebSocket after it.
    SessionError,
}

impl ServerMessage {
    /// The error message reporting `err` to the viewer that caused it.
    pub fn error(err: &ProtocolError) -> ServerMessage {
        ServerMessage::Error {
            code: err.code(),
            message: err.message(),
        }
    }

    /// An event message.
    pub fn event(event: EventKind, detail: impl Into<String>) -> ServerMessage {
        ServerMessage::Event {
            event,
            detail: detail.into(),
        }
    }

    /// The message as JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("server messages always serialize")
    }
}

impl From<Frame> for ServerMessage {
    fn from(frame: Frame) -> Self {
        ServerMessage::Frame(frame)
    }
}

impl From<Scene> for ServerMessage {
    fn from(scene: Scene) -> Self {
        ServerMessage::Scene(scene)
    }
}

impl From<&ProtocolError> for ServerMessage {
    fn from(err: &ProtocolError) -> Self {
        ServerMessage::error(err)
    }
}
