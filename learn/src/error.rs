//! Why training failed: [`LearnError`] names the file, the field or the stage that went wrong
//! and, where the user can act, what to do; the I/O helpers here attach the path to every
//! file operation so no error reaches the user without it.

use std::fmt;
use std::path::{Path, PathBuf};

use pirate_policies::policy::PolicyError;
use pirate_policies::registry::RegistryError;
use pirate_sim::env::{ActionSpace, ResetNeeded};
use pirate_sim::scenario::ScenarioError;

/// Results of the trainer.
pub type Fallible<T> = Result<T, LearnError>;

/// What a file operation was doing when it failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileOp {
    /// Reading a file.
    Read,
    /// Writing a file.
    Write,
    /// Opening a file to append to it.
    Append,
    /// Creating a directory and its parents.
    CreateDir,
    /// Moving a freshly written file over the old one.
    Replace,
    /// Removing a file.
    Remove,
}

impl fmt::Display for FileOp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FileOp::Read => "read",
            FileOp::Write => "write",
            FileOp::Append => "append to",
            FileOp::CreateDir => "create",
            FileOp::Replace => "move into place",
            FileOp::Remove => "remove",
        })
    }
}

/// Why the plot's font could not be used (kept apart so the answer can be cached).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FontError {
    /// None of [`crate::plot::FONT_PATHS`] exists.
    #[error("no font for the plot: install fonts-dejavu-core ({})", crate::plot::FONT_PATHS[0])]
    Missing,
    /// The font file exists but plotters cannot read it.
    #[error("the DejaVu font could not be read: reinstall fonts-dejavu-core")]
    Unreadable,
}

/// Why a training run, a warm start, an export or a plot failed.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// A tensor operation failed in candle.
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
    /// A file or directory could not be read, written or created.
    #[error("cannot {op} {}: {source}", path.display())]
    Io {
        /// What was being done.
        op: FileOp,
        /// The file or directory.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A JSON file (a checkpoint's state, a card, a report) could not be read or written.
    #[error("{}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// What serde_json found.
        source: serde_json::Error,
    },
    /// A checkpoint's tensors could not be saved or loaded.
    #[error("{}: {source}", path.display())]
    Tensors {
        /// The safetensors file.
        path: PathBuf,
        /// What candle found.
        source: candle_core::Error,
    },
    /// A learning curve could not be read or written.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The `curve.csv`.
        path: PathBuf,
        /// What the CSV reader or writer found.
        source: csv::Error,
    },
    /// A run's configuration is not TOML of the config's shape (the text names the field).
    #[error("{}{source}", in_file(path))]
    Toml {
        /// The config file, when it came from one.
        path: Option<PathBuf>,
        /// What the TOML parser found.
        source: toml::de::Error,
    },
    /// A run's configuration parses but a value is out of range or contradicts another.
    #[error("{}{message}", in_file(path))]
    Config {
        /// The config file, when it came from one.
        path: Option<PathBuf>,
        /// The field and what is wrong with it.
        message: String,
    },
    /// A checkpoint was made under another configuration than the run's.
    #[error(
        "the checkpoint in {} was made with another configuration: give the run another directory, or delete this one to start afresh",
        dir.display()
    )]
    CheckpointMismatch {
        /// The run directory holding the checkpoint.
        dir: PathBuf,
    },
    /// A curriculum stage's `start_from` names a run whose policy is another network.
    #[error(
        "`start_from` names {}, a run whose `{field}` differs from this run's: a stage starts from a run of the same policy network over the same observation",
        dir.display()
    )]
    StageMismatch {
        /// The earlier stage's run directory.
        dir: PathBuf,
        /// The first configuration field that differs.
        field: &'static str,
    },
    /// Another live process is training in the run directory.
    #[error(
        "{} is in use by training process {pid}: wait for it or stop it (if no such run is going, delete {})",
        dir.display(),
        dir.join(crate::run_lock::LOCK_FILE).display()
    )]
    RunInUse {
        /// The run directory.
        dir: PathBuf,
        /// The process holding its lock.
        pid: u32,
    },
    /// A checkpoint holds another number of environments than the run steps.
    #[error("the checkpoint has {saved} envs, the run {running}: resume with the same `num_envs`")]
    CheckpointEnvs {
        /// Environments in the checkpoint.
        saved: usize,
        /// Environments of the run.
        running: usize,
    },
    /// A scenario to train on could not be found or read.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The environment of a scenario could not be built under the run's `[env]` section.
    #[error("scenario `{scenario}`: {message}")]
    Env {
        /// The scenario's name.
        scenario: String,
        /// What the environment refused.
        message: String,
    },
    /// There is no environment to train on.
    #[error("no environments to train on: give `env.scenarios` and a positive `num_envs`")]
    NoEnvironments,
    /// An environment was stepped before it was reset.
    #[error(transparent)]
    ResetNeeded(#[from] ResetNeeded),
    /// An agent or skill set named by the config could not be made.
    #[error(transparent)]
    Registry(#[from] RegistryError),
    /// Behaviour cloning asked an environment without an expert for a label.
    #[error("this environment has no expert: `warm_start` needs regime `skill` or `master`")]
    NoExpert,
    /// Episodes restored from snapshots of a host's task have no expert to label them.
    #[error(
        "episodes started from snapshots have no expert labels: `warm_start` does not go \
         with `env.stretch.episodes_per_task` above 1"
    )]
    NoExpertInSnapshots,
    /// The expert could not label a state.
    #[error("expert: {0}")]
    Expert(#[source] PolicyError),
    /// The expert's label does not fit the trained network's action space.
    #[error("the expert's action {action:?} does not fit the action space {space:?}")]
    ExpertAction {
        /// The expert's action.
        action: Vec<f32>,
        /// The network's action space.
        space: ActionSpace,
    },
    /// A thread collecting demonstrations panicked (its message went to stderr).
    #[error("a demonstration thread panicked: see the message above")]
    DemonstrationPanicked,
    /// PPO's loss became non-finite.
    #[error(
        "training diverged at update {update}: the loss is not finite ({losses:?}); lower `ppo.lr`"
    )]
    Diverged {
        /// The update that diverged.
        update: u64,
        /// Policy loss, value loss, entropy, approximate KL and clip fraction.
        losses: crate::learner::LossParts,
    },
    /// Behaviour cloning's loss became non-finite.
    #[error("behaviour cloning diverged: loss {nll}, {value_loss}; lower `warm_start.lr`")]
    CloningDiverged {
        /// Negative log-likelihood of the expert's actions.
        nll: f32,
        /// Value loss.
        value_loss: f32,
    },
    /// The network has a shape the ONNX export does not know.
    #[error("cannot export the network to ONNX: {0}")]
    Export(&'static str),
    /// The plot's font is missing or unreadable.
    #[error(transparent)]
    Font(#[from] FontError),
    /// A learning curve lacks the column to plot.
    #[error("{}: no column `{column}`", path.display())]
    NoColumn {
        /// The `curve.csv`.
        path: PathBuf,
        /// The column asked for.
        column: String,
    },
    /// The curves to plot have no finite value in the column.
    #[error("no `{column}` values to plot")]
    NothingToPlot {
        /// The column asked for.
        column: String,
    },
    /// plotters could not draw or save the plot.
    #[error("cannot draw {}: {message}", path.display())]
    Draw {
        /// The PNG.
        path: PathBuf,
        /// What plotters reported.
        message: String,
    },
}

/// `PATH: ` for an error that came from a file, nothing otherwise.
fn in_file(path: &Option<PathBuf>) -> String {
    path.as_ref()
        .map(|p| format!("{}: ", p.display()))
        .unwrap_or_default()
}

impl LearnError {
    /// A configuration that fails validation, saying which field and why.
    pub fn config(message: impl Into<String>) -> Self {
        LearnError::Config {
            path: None,
            message: message.into(),
        }
    }

    /// The same error, naming `file` if it is about a config that came from there.
    pub fn in_config_file(self, file: &Path) -> Self {
        match self {
            LearnError::Toml { source, .. } => LearnError::Toml {
                path: Some(file.to_path_buf()),
                source,
            },
            LearnError::Config { message, .. } => LearnError::Config {
                path: Some(file.to_path_buf()),
                message,
            },
            other => other,
        }
    }

    /// A closure turning the I/O error of `op` on `path` into a [`LearnError::Io`].
    pub fn io(op: FileOp, path: &Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| LearnError::Io {
            op,
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Reads `path` as text.
pub(crate) fn read_text(path: &Path) -> Fallible<String> {
    std::fs::read_to_string(path).map_err(LearnError::io(FileOp::Read, path))
}

/// Writes `bytes` to `path`.
pub(crate) fn write_file(path: &Path, bytes: impl AsRef<[u8]>) -> Fallible<()> {
    std::fs::write(path, bytes).map_err(LearnError::io(FileOp::Write, path))
}

/// Creates `dir` and its parents.
pub(crate) fn create_dir(dir: &Path) -> Fallible<()> {
    std::fs::create_dir_all(dir).map_err(LearnError::io(FileOp::CreateDir, dir))
}

/// Writes `value` as pretty JSON (with a final newline) to `path`.
pub(crate) fn write_pretty_json(path: &Path, value: &impl serde::Serialize) -> Fallible<()> {
    let json = serde_json::to_string_pretty(value).map_err(|source| LearnError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    write_file(path, json + "\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_error_names_the_operation_and_the_file() {
        let path = Path::new("/nonexistent/run/curve.csv");
        let e = read_text(path).unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with("cannot read /nonexistent/run/curve.csv: "),
            "{text}"
        );
    }

    #[test]
    fn the_error_can_cross_threads_as_callers_anyhow_needs() {
        fn send_sync<T: std::error::Error + Send + Sync + 'static>() {}
        send_sync::<LearnError>();
    }

    #[test]
    fn a_config_error_names_its_file_once_it_is_known() {
        let e = LearnError::config("`ppo.lr` must be positive");
        assert_eq!(e.to_string(), "`ppo.lr` must be positive");
        let e = e.in_config_file(Path::new("configs/x.toml"));
        assert_eq!(e.to_string(), "configs/x.toml: `ppo.lr` must be positive");
    }
}
