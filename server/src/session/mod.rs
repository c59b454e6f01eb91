//! Simulation sessions: each is a scenario, a controller (human or agent) and a mode, running
//! on its own thread (physics never runs on the async executor).

pub mod controller;
pub mod episode;
pub mod manager;
pub mod runner;

pub use controller::{Driver, DEAD_MAN};
pub use manager::{CreateError, ManagerConfig, Session, SessionManager};
pub use runner::{SessionCommand, Shared};
