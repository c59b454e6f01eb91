//! Why a model card or an ONNX model could not be loaded.

use std::path::PathBuf;

use super::card::CardError;
use super::contract::ContractError;
use pirate_sim::env::Frame;

/// A card or model refused at load time; every message names the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum OnnxError {
    /// A file or directory could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A model card is malformed or breaks a rule of `policies/ONNX.md`.
    #[error("card {}: {problem}", path.display())]
    Card {
        /// The card file.
        path: PathBuf,
        /// Which field is wrong and why.
        problem: CardError,
    },
    /// A card has no `.onnx` model beside it.
    #[error("card {}: no model file {} beside it", card.display(), model.display())]
    MissingModel {
        /// The card file.
        card: PathBuf,
        /// Where the model was looked for.
        model: PathBuf,
    },
    /// A card of one role was loaded as another (e.g. a master card as a policy).
    #[error("card {}: role `{got}` cannot be loaded as {want}", path.display())]
    Role {
        /// The card file.
        path: PathBuf,
        /// What the caller asked for.
        want: &'static str,
        /// The card's role.
        got: &'static str,
    },
    /// The model file is empty.
    #[error("model {}: the file is empty", path.display())]
    Empty {
        /// The model file.
        path: PathBuf,
    },
    /// The model file is not a decodable ONNX protobuf.
    #[error("model {}: not an ONNX model: {problem}", path.display())]
    Parse {
        /// The model file.
        path: PathBuf,
        /// The decoder's reason.
        problem: TractFailure,
    },
    /// The model file decodes but holds no graph.
    #[error("model {}: not an ONNX model: the file holds no graph", path.display())]
    NoGraph {
        /// The model file.
        path: PathBuf,
    },
    /// The model decodes but its inputs or outputs break the contract.
    #[error("model {}: {problem}", path.display())]
    Contract {
        /// The model file.
        path: PathBuf,
        /// Which input or output is wrong and what the contract wants.
        problem: ContractError,
    },
    /// A master's skill card reads its poses in another frame than the master's card.
    #[error(
        "card {}: its skill card {} reads the {} frame, the master the {} frame; both must share one layout",
        master.display(),
        skill.display(),
        skill_frame.name(),
        frame.name()
    )]
    SkillFrame {
        /// The master's card.
        master: PathBuf,
        /// The skill's card.
        skill: PathBuf,
        /// The master's frame.
        frame: Frame,
        /// The skill's frame.
        skill_frame: Frame,
    },
    /// tract could not build, analyse or optimise the graph.
    #[error("model {}: tract cannot {stage}: {failure}", path.display())]
    Tract {
        /// The model file.
        path: PathBuf,
        /// What tract was doing (`build the graph`, `infer shapes`, `optimise`).
        stage: &'static str,
        /// tract's reason.
        failure: TractFailure,
    },
}

/// A tract call that failed: its error (with the chain of causes) or its panic.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TractFailure {
    /// tract returned an error.
    #[error("{0}")]
    Error(String),
    /// tract panicked; a malformed file must be refused, never take the process down.
    #[error("tract panicked: {0}")]
    Panic(String),
}
