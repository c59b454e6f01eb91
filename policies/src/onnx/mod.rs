//! ONNX models through tract: model cards and the model contract of `policies/ONNX.md`.
//!
//! A model is a pair `NAME.onnx` + `NAME.json` (its card). Loading checks the card against the
//! observation layout and the graph against the contract (input `obs` `[batch, obs_len]`;
//! `mean` and `log_std` `[batch, 12]` for continuous roles, `logits` `[batch, 3]` for a master)
//! before anything runs, and refuses a mismatch with a message naming the file and the
//! offending input or output.

pub mod card;
pub mod contract;
pub mod error;
pub mod model;

#[cfg(test)]
mod testing;

pub use card::{DepthSize, ModelCard, Role, SkillSource, Training};
pub use error::OnnxError;
pub use model::OnnxModel;
