//! [`Error`]: everything the extension refuses or fails at, and the one place where a Rust
//! error or panic becomes a Python exception (bad input → `ValueError`, stepping an episode
//! that was never started or has ended → `pirate_hrl.ResetNeeded`, a `RuntimeError`; a panic
//! → `RuntimeError`, never an abort of the interpreter).

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;

use pirate_learn::LearnError;
use pirate_policies::onnx::OnnxError;

pyo3::create_exception!(
    _native,
    ResetNeeded,
    PyRuntimeError,
    "The environment was stepped before `reset()`, or after its episode ended: reset it first."
);

/// Why a call from Python could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: an action, an option, a seed; the text names the problem.
    #[error("{0}")]
    Invalid(String),
    /// The environment could not be built (scenario, configuration, skills); the text names
    /// the scenario, file or field.
    #[error(transparent)]
    Build(Box<LearnError>),
    /// A model or its card does not fit the contract of `policies/ONNX.md`.
    #[error(transparent)]
    Model(Box<OnnxError>),
    /// No episode is running: never reset, or the last one ended.
    #[error("{0}")]
    ResetNeeded(String),
    /// The extension panicked (a bug); the environment needs a `reset()` before it steps again.
    #[error("internal error in pirate_hrl (please report it): {0}; reset the environment before stepping it again")]
    Panic(String),
}

/// A result of the extension.
pub type Fallible<T> = Result<T, Error>;

impl Error {
    /// A bad-input error with `message`.
    pub fn invalid(message: impl Into<String>) -> Self {
        Self::Invalid(message.into())
    }
}

impl From<LearnError> for Error {
    fn from(e: LearnError) -> Self {
        Self::Build(Box::new(e))
    }
}

impl From<OnnxError> for Error {
    fn from(e: OnnxError) -> Self {
        Self::Model(Box::new(e))
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> Self {
        let text = e.to_string();
        match e {
            Error::Invalid(_) | Error::Build(_) | Error::Model(_) => PyValueError::new_err(text),
            Error::ResetNeeded(_) => ResetNeeded::new_err(text),
            Error::Panic(_) => PyRuntimeError::new_err(text),
        }
    }
}

/// Runs `f`, turning a panic into [`Error::Panic`] with the panic's message.
pub fn guarded<T>(f: impl FnOnce() -> Fallible<T>) -> Fallible<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".to_string());
        Err(Error::Panic(message))
    })
}
