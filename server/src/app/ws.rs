//! The WebSocket of a session: the scene on connect, then the latest frame at the session's
//! frame rate (slow viewers skip frames, nothing queues), events, and validated commands from
//! the viewer holding control.

use super::{AppError, AppState, Authorized};
use crate::protocol::{parse_client_message, ClientMessage, ErrorCode, EventKind, ServerMessage};
use crate::session::{Session, SessionCommand};
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, State};
use axum::http::{HeaderMap, Uri};
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::mpsc;

/// Largest WebSocket message the transport accepts at all (bytes); anything over the
/// protocol's own limit but under this gets an error reply, anything over this closes the
/// connection.
pub const TRANSPORT_LIMIT: usize = 1 << 20;

/// Bytes read from a viewer's socket at a time. The transport zeroes this much before every
/// read, and viewers send small messages: the 128 KiB default cost more than the frames.
pub const READ_BUFFER: usize = 16 * 1024;

/// `GET /api/sessions/{id}/ws`.
pub async fn upgrade(
    State(st): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
    uri: Uri,
    ws: WebSocketUpgrade,
) -> Result<Response, AppError> {
    let session = st
        .manager
        .get(&id)
        .ok_or_else(|| AppError::no_session(&id))?;
    let authorized = Authorized::allows(&headers, &uri, &st);
    let viewer = st.manager.viewer_id();
    Ok(ws
        .read_buffer_size(READ_BUFFER)
        .max_message_size(TRANSPORT_LIMIT)
        .max_frame_size(TRANSPORT_LIMIT)
        .on_upgrade(move |socket| view(socket, session, viewer, authorized)))
}

fn to_text(msg: &ServerMessage) -> Message {
    Message::Text(msg.to_json().into())
}

fn error_msg(code: ErrorCode, message: impl Into<String>) -> ServerMessage {
    ServerMessage::Error {
        code,
        message: message.into(),
    }
}

fn event(event: EventKind, detail: impl Into<String>) -> ServerMessage {
    ServerMessage::Event {
        event,
        detail: detail.into(),
    }
}

/// Serves one viewer until it disconnects.
async fn view(socket: WebSocket, session: Arc<Session>, viewer: u64, authorized: bool) {
    session.viewers.fetch_add(1, Ordering::Relaxed);
    session.touch();
    let (mut sink, mut stream) = socket.split();
    let (replies, mut reply_rx) = mpsc::channel::<ServerMessage>(64);
    let mut frames = session.shared.frames.subscribe();
    let mut events = session.shared.events.subscribe();
    let scene = session.shared.scene();
    let period = Duration::from_secs_f64(1.0 / session.frame_hz.clamp(0.1, 60.0));
    let sender = async move {
        if sink.send(to_text(&scene)).await.is_err() {
            return;
        }
        let mut tick = tokio::time::interval(period);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            tokio::select! {
                _ = tick.tick() => {
                    let latest = frames.borrow_and_update().clone();
                    if let Some(frame) = latest {
                        if sink.send(Message::Text(frame.text().into())).await.is_err() {
                            return;
                        }
                    }
                }
                ev = events.recv() => match ev {
                    Ok(ev) => {
                        let last = matches!(
                            ev,
                            ServerMessage::Event {
                                event: EventKind::SessionEnded | EventKind::SessionError,
                                ..
                            }
                        );
                        if sink.send(to_text(&ev)).await.is_err() || last {
                            let _ = sink.close().await;
                            return;
                        }
                    }
                    Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => {}
                    Err(tokio::sync::broadcast::error::RecvError::Closed) => return,
                },
                reply = reply_rx.recv() => match reply {
                    Some(r) => {
                        if sink.send(to_text(&r)).await.is_err() {
                            return;
                        }
                    }
                    None => return,
                },
            }
        }
    };
    let receiver = {
        let session = session.clone();
        async move {
            while let Some(Ok(msg)) = stream.next().await {
                let reply = match msg {
                    Message::Text(text) => handle(&session, viewer, authorized, text.as_str()),
                    Message::Binary(_) => Some(error_msg(
                        ErrorCode::BadJson,
                        "binary messages are not accepted: send JSON text",
                    )),
                    Message::Close(_) => break,
                    Message::Ping(_) | Message::Pong(_) => None,
                };
                if let Some(r) = reply {
                    if replies.try_send(r).is_err() {
                        tracing::debug!(viewer, "reply dropped: viewer not reading");
                    }
                }
            }
        }
    };
    tokio::select! {
        _ = sender => {}
        _ = receiver => {}
    }
    session.release_control(viewer);
    session.viewers.fetch_sub(1, Ordering::Relaxed);
    session.touch();
}

/// Applies one inbound message; returns the reply, if any.
fn handle(session: &Session, viewer: u64, authorized: bool, text: &str) -> Option<ServerMessage> {
    let msg = match parse_client_message(text) {
        Ok(m) => m,
        Err(e) => return Some(error_msg(e.code(), e.to_string())),
    };
    session.touch();
    let needs_control = || {
        if session.holds_control(viewer) {
            None
        } else {
            Some(error_msg(
                ErrorCode::NotInControl,
                "send {\"type\":\"take_control\"} first: only the viewer holding control may drive",
            ))
        }
    };
    let forward = |cmd: SessionCommand| {
        if session.send(cmd) {
            None
        } else {
            Some(error_msg(ErrorCode::NotInControl, "the session has ended"))
        }
    };
    match msg {
        ClientMessage::TakeControl => Some(if !authorized {
            event(
                EventKind::ControlDenied,
                "this server needs its token to control a session",
            )
        } else if session.take_control(viewer) {
            event(EventKind::ControlGranted, "you control this session")
        } else {
            event(
                EventKind::ControlDenied,
                "another viewer controls this session",
            )
        }),
        ClientMessage::ReleaseControl => {
            session.release_control(viewer);
            Some(event(
                EventKind::ControlReleased,
                "you no longer control this session",
            ))
        }
        ClientMessage::Action { action } => {
            if !session.takes_actions {
                return Some(error_msg(
                    ErrorCode::NotInControl,
                    format!(
                        "this session is driven by `{}`: it takes no actions",
                        session.controller()
                    ),
                ));
            }
            needs_control().or_else(|| forward(SessionCommand::Action(action)))
        }
        ClientMessage::Skill { skill } => {
            if !session.takes_skills {
                return Some(error_msg(
                    ErrorCode::NotInControl,
                    "this session has no human master: it takes no skill choices",
                ));
            }
            needs_control().or_else(|| forward(SessionCommand::Skill(skill)))
        }
        ClientMessage::Control { command } => {
            needs_control().or_else(|| forward(SessionCommand::Control(command)))
        }
        ClientMessage::Speed { factor } => {
            needs_control().or_else(|| forward(SessionCommand::Speed(factor)))
        }
    }
}
