//! Physics plumbing on rapier3d: the analytic pipe wall and its contact dispatcher.

pub mod dispatcher;
pub mod wall;

pub use dispatcher::PipeDispatcher;
pub use wall::PipeWall;
