//! Why a model card or an ONNX model could not be loaded.

use std::path::PathBuf;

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
    #[error("card {}: {message}", path.display())]
    Card {
        /// The card file.
        path: PathBuf,
        /// Which field is wrong and why.
        message: String,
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
    #[error("model {}: not an ONNX model: {message}", path.display())]
    Parse {
        /// The model file.
        path: PathBuf,
        /// The decoder's reason.
        message: String,
    },
    /// The model decodes but its inputs or outputs break the contract.
    #[error("model {}: {message}", path.display())]
    Contract {
        /// The model file.
        path: PathBuf,
        /// Which input or output is wrong and what the contract wants.
        message: String,
    },
    /// tract could not build, analyse or optimise the graph.
    #[error("model {}: tract cannot {stage}: {message}", path.display())]
    Tract {
        /// The model file.
        path: PathBuf,
        /// What tract was doing (`build the graph`, `infer shapes`, `optimise`).
        stage: &'static str,
        /// tract's reason.
        message: String,
    },
}
