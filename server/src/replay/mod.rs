//! Replays of finished episodes, on disk: each episode of a recorded session gets a directory
//! `ID/` (`ID` = `SESSION-eN`) in the recordings directory, written while the episode runs and
//! never held in memory:
//!
//! | file | what |
//! |---|---|
//! | `scene.json` | the episode's `scene` message, as the live WebSocket sends it |
//! | `frames.ndjson` | every frame the session published, one JSON `frame` message a line |
//! | `frames.idx` | the byte offset of each line of `frames.ndjson`, a little-endian u64 each |
//! | `series.f32` | each frame's plotted values ([`SERIES_COLUMNS`]), little-endian f32 |
//! | `marks.ndjson` | skill switches and events, one [`Mark`] a line |
//! | `recording.rrd` | the episode's rerun recording, streamed by rerun's file sink |
//! | `meta.json` | the [`ReplayInfo`], written last: an episode without it is not finished |
//!
//! [`writer`] appends to these while the episode runs; [`store`] serves them (the info, frame
//! chunks by index, the thinned series).
//!
//! [`SERIES_COLUMNS`]: crate::protocol::replay::SERIES_COLUMNS
//! [`Mark`]: crate::protocol::replay::Mark
//! [`ReplayInfo`]: crate::protocol::replay::ReplayInfo

pub mod store;
pub mod writer;

pub use store::{ReplayError, ReplayStore};
pub use writer::ReplayWriter;

/// The id of session `session`'s episode number `n` (from 1).
pub fn replay_id(session: &str, n: u32) -> String {
    format!("{session}-e{n}")
}

/// File names inside an episode's directory.
pub mod files {
    /// The scene message.
    pub const SCENE: &str = "scene.json";
    /// The frame messages, one a line.
    pub const FRAMES: &str = "frames.ndjson";
    /// The byte offsets of the frame lines.
    pub const INDEX: &str = "frames.idx";
    /// The plotted values of each frame.
    pub const SERIES: &str = "series.f32";
    /// The marks, one a line.
    pub const MARKS: &str = "marks.ndjson";
    /// The rerun recording.
    pub const RECORDING: &str = "recording.rrd";
    /// The replay's info, written when the episode is finished.
    pub const META: &str = "meta.json";
}
