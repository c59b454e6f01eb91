//! `pirate-sim`: the PIRATE in-pipe robot on rapier3d, its pipe networks, sensors and the
//! reinforcement-learning environment.
//!
//! Data flows one way: a scenario builds a [`pipe::PipeNetwork`], the world puts the robot in
//! it, and the environment steps both. Nothing here knows about policies, HTTP or rendering.

pub mod env;
pub mod physics;
pub mod pipe;
pub mod robot;
pub mod scenario;
pub mod sensors;
pub mod world;
