//! The wire protocol between the session server and its clients (browsers, scripts).
//!
//! Everything a client sends or receives is defined here, with its validation; the session
//! runner and the HTTP routes only use these types. `server/PROTOCOL.md` is the document for
//! client authors: every JSON example in it is parsed with these types by a test
//! (`doc_examples`), so the document and the code cannot drift apart.
//!
//! | file | what |
//! |---|---|
//! | [`client`] | inbound WebSocket messages and [`parse_client_message`] |
//! | [`server`] | outbound WebSocket messages |
//! | [`scene`] | the one-off description of a session's pipe network and robot |
//! | [`frame`] | the robot's state, streamed at the session's frame rate |
//! | [`http`] | HTTP request and response bodies |
//! | [`controller`] | [`Controller`]: who drives a session |
//! | [`error`] | [`ErrorCode`] and [`ProtocolError`], a machine code and a human message |
//!
//! All messages are JSON text. Positions are world coordinates in metres (z up, the pipe
//! entry at the origin heading +x), quaternions are `[x, y, z, w]`, angles are radians
//! unless a field name says `_deg`.

pub mod client;
pub mod controller;
pub mod error;
pub mod frame;
pub mod http;
pub mod replay;
pub mod scene;
pub mod server;

#[cfg(test)]
mod doc_examples;

pub use client::{parse_client_message, ClientMessage, ControlCommand};
pub use controller::{Controller, ControllerKind};
pub use error::{ErrorCode, ProtocolError};
pub use frame::{DepthImage, Frame, Pose, SessionStatus};
pub use http::{AgentEntry, ApiError, CreateSession, Health, Mode, ScenarioEntry, SessionInfo};
pub use scene::{
    ActuatorInfo, ActuatorType, DepthSize, RobotGeometry, Scene, SegmentInfo, SegmentKind,
};
pub use server::{EventKind, ServerMessage};

/// Largest inbound WebSocket text message accepted (bytes); larger ones are rejected with
/// code `too_large` before they are parsed.
pub const MAX_MESSAGE_BYTES: usize = 4096;

/// Largest HTTP request body accepted (bytes).
pub const MAX_BODY_BYTES: usize = 16 * 1024;

/// Slowest simulation speed a session can run at (× real time).
pub const MIN_SPEED: f64 = 0.1;

/// Fastest simulation speed a session can run at (× real time).
pub const MAX_SPEED: f64 = 16.0;

/// Highest frame rate a session streams at (frames per second).
pub const MAX_FRAME_HZ: f64 = 60.0;

/// Frame rate of a session created without `frame_hz` (frames per second).
pub const DEFAULT_FRAME_HZ: f64 = 30.0;

/// A human controller that sends no action for this long (s) has its wheels stopped.
pub const HUMAN_IDLE_TIMEOUT_S: f64 = 0.5;

/// Longest operator name accepted (characters).
pub const MAX_OPERATOR_CHARS: usize = 64;

/// Longest scenario or controller name accepted (characters).
pub const MAX_NAME_CHARS: usize = 64;

/// Name of the controller that is a human driving through the WebSocket.
pub const HUMAN_CONTROLLER: &str = "human";
