//! `pirate-server`: the `pirate` command line, and the HTTP/WebSocket server that runs
//! simulation sessions for browsers, agents and the human-vs-HRL study.

pub mod app;
pub mod catalog;
pub mod cli;
pub mod protocol;
pub mod recording;
pub mod replay;
pub mod session;
pub mod study;
