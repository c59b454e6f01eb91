//! Learning: PPO in candle on the CPU, the paper's networks, vectorised pipe environments,
//! checkpoints that resume exactly, learning curves, and ONNX export following `ONNX.md`.
//!
//! Data flows one way: a run's configuration builds environments (sim) and a network; the
//! trainer steps the environments and learns; the result leaves as an ONNX model and a card,
//! which the registry then offers as an agent like any other.

pub mod adam;
pub mod checkpoint;
pub mod config;
pub mod curve;
pub mod env;
pub mod error;
pub mod export;
pub mod heap;
pub mod held_noise;
pub mod hold;
pub mod hosted;
pub mod imitation;
pub mod learner;
pub mod net;
pub mod normalizer;
pub mod plot;
pub mod ppo;
pub mod run;
pub mod run_lock;
pub mod simul;
pub mod stretch;
#[cfg(test)]
pub(crate) mod toy;
pub mod vec_env;

pub use config::{Regime, TrainConfig};
pub use error::{Fallible, LearnError};
pub use ppo::{Trainer, UpdateStats};
