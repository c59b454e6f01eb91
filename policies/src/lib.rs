//! `pirate-policies`: everything that acts on the robot — the three skills of the paper with
//! their action masks, the hierarchical executor, scripted experts, baselines, ONNX policies —
//! and the agent registry that turns a name into a runnable agent.
//!
//! Data flows one way: a policy reads the environment's observation (and, for scripted
//! experts, privileged state of the world) and returns a [`Command`]; it never steps the
//! environment itself.

pub mod baselines;
pub mod eval;
pub mod executor;
pub mod goal_stop;
pub mod handoff;
pub mod onnx;
pub mod outcome;
pub mod policy;
pub mod registry;
pub mod regression;
pub mod scripted;
pub mod skill;

pub use executor::{Hierarchical, Master, OPTION_STEPS};
pub use policy::{Command, Context, Policy, PolicyError};
pub use skill::Skill;
