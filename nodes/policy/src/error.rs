//! The one error type of `magscan_policy`: every message is one line naming the problem, as the
//! trainer, checkpoints and commands show it to a user. A wrapped error is printed inside its
//! context's message ("context: inner") and is not also the `source`, so `{:#}` (anyhow at the
//! binaries) prints it once.

use std::path::{Path, PathBuf};

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in training, evaluation, checkpoints and plots.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A trainer config, hyperparameter, command option or environment choice is invalid.
    #[error("{0}")]
    Config(String),
    /// A checkpoint is malformed or does not fit its use.
    #[error("{0}")]
    Checkpoint(String),
    /// The training state saved for resuming is missing or inconsistent.
    #[error("{0}")]
    TrainingState(String),
    /// A distributed-training message (rollout batch, share of environments) is inconsistent.
    #[error("{0}")]
    Distributed(String),
    /// A run directory or its files are not as expected.
    #[error("{0}")]
    Run(String),
    /// Drawing a plot failed.
    #[error("{0}")]
    Plot(String),
    /// The transport of distributed training could not send a message.
    #[error("{0}")]
    Transport(String),
    /// A file could not be read, written or created.
    #[error("{action} {}: {error}", path.display())]
    File {
        /// What was attempted (`cannot read`, `cannot write`, `cannot create`, `cannot read config`).
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// Why (not the `source`: the message already includes it).
        error: std::io::Error,
    },
    /// Writing to an open file failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A batched environment refused a share, counts or a replay.
    #[error(transparent)]
    Env(#[from] sim_core::env::EnvError),
    /// A world could not be built.
    #[error(transparent)]
    World(#[from] sim_core::world::WorldError),
    /// A name or spec did not parse.
    #[error(transparent)]
    Parse(#[from] sim_core::error::ParseError),
    /// JSON (a checkpoint's metadata or training state, a sweep's config) did not serialize or parse.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// safetensors refused a checkpoint's tensors.
    #[error(transparent)]
    SafeTensors(#[from] safetensors::SafeTensorError),
    /// A checkpoint's safetensors header length is not 8 bytes.
    #[error(transparent)]
    HeaderLength(#[from] std::array::TryFromSliceError),
    /// An error inside a context (what was being done when it happened).
    #[error("{context}: {error}")]
    Context {
        /// What was being done.
        context: String,
        /// The error.
        error: Box<Error>,
    },
}

impl Error {
    /// A file error: `action path: error`.
    pub fn file(action: &'static str, path: &Path, error: std::io::Error) -> Error {
        Error::File { action, path: path.to_path_buf(), error }
    }

    /// This error inside `context` ("context: self").
    pub fn context(self, context: impl Into<String>) -> Error {
        Error::Context { context: context.into(), error: Box::new(self) }
    }
}

/// `.context(...)` / `.with_context(|| ...)` on results, as anyhow's (the message is "context: error").
pub trait Context<T> {
    /// Wraps the error in `context`.
    fn context(self, context: impl Into<String>) -> Result<T>;
    /// Wraps the error in the context `f` returns (only called on error).
    fn with_context<C: Into<String>>(self, f: impl FnOnce() -> C) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context(self, context: impl Into<String>) -> Result<T> {
        self.map_err(|e| e.into().context(context))
    }
    fn with_context<C: Into<String>>(self, f: impl FnOnce() -> C) -> Result<T> {
        self.map_err(|e| e.into().context(f()))
    }
}

/// `return Err(Error::KIND(format!(...)))`.
macro_rules! fail {
    ($kind:ident, $($arg:tt)*) => {
        return Err($crate::error::Error::$kind(format!($($arg)*)))
    };
}

/// `fail!` unless `cond`.
macro_rules! ensure {
    ($cond:expr, $kind:ident, $($arg:tt)*) => {
        if !$cond {
            fail!($kind, $($arg)*);
        }
    };
}
