//! The experiment's errors, by what went wrong, so that a caller (the command line, Python)
//! maps them to its own terms in one place (`Error::exit_code`).

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario key with a bad value, an unknown key, unreadable TOML.
    #[error(transparent)]
    Scenario(#[from] crate::setup::scenario::ScenarioError),
    /// A study file or folder that cannot be used.
    #[error("{0}")]
    Study(String),
    /// An input found bad once read (a bed file, an output folder).
    #[error("{0}")]
    Input(String),
    /// A value given for one of a request's options (`threads`, `jobs`, `case`, `out`,
    /// `realisations`) that it cannot take. Shown in the command line's words
    /// (`--jobs = 0: must be 1 to 256`); Python names its argument instead (`Error::in_words`).
    #[error("--{} = {value}: {why}", option.replace('_', "-"))]
    Option {
        option: &'static str,
        value: String,
        why: String,
    },
    #[error(transparent)]
    Engine(dem::DemError),
    #[error(transparent)]
    Checkpoint(#[from] crate::run::checkpoint::CheckpointError),
    /// The state before the first step is already broken.
    #[error(transparent)]
    Drop(crate::run::drop::DropError),
    /// (`why`, not `source`: the message holds it already, and a chain printed with `{:#}`
    /// would repeat it.)
    #[error("{path}: {why}")]
    Io { path: PathBuf, why: std::io::Error },
    /// A figure that could not be drawn or written.
    #[error("{path}: {why}")]
    Plot { path: PathBuf, why: String },
    /// Ctrl-C or SIGTERM: what was done is kept (a checkpoint, the outputs so far).
    #[error("stopped by a signal")]
    Interrupted,
    /// The simulation stopped being trustworthy (NaN, a grain through a wall, a deep
    /// overlap).
    #[error("the run diverged: {0}")]
    Diverged(String),
    /// An error of one part of a larger whole (a study's case, its shared bed), said with
    /// where it happened; its kind, and exit code, are the inner error's (a full disk under a
    /// study's case is still exit 1).
    #[error("{what}: {inner}")]
    Within { what: String, inner: Box<Error> },
}

impl Error {
    /// The command line's exit code: 130 interrupted, 3 diverged, 1 an output that could not
    /// be written for want of room or rights (a full disk, a quota, a read-only file system, a
    /// figure that could not be written), 2 any input or usage error.
    pub fn exit_code(&self) -> i32 {
        use crate::run::checkpoint::CheckpointError;
        match self {
            Error::Within { inner, .. } => inner.exit_code(),
            Error::Interrupted => 130,
            Error::Diverged(_) => 3,
            Error::Io { why, .. } | Error::Checkpoint(CheckpointError::Io { why, .. })
                if out_of_room(why) =>
            {
                1
            }
            Error::Plot { .. } => 1,
            _ => 2,
        }
    }

    /// A refused option value.
    pub fn option(
        option: &'static str,
        value: impl std::fmt::Display,
        why: impl Into<String>,
    ) -> Error {
        Error::Option {
            option,
            value: value.to_string(),
            why: why.into(),
        }
    }

    /// The message, with the options named as a caller that is not the command line names
    /// them (`jobs = 0: ...`, `force=True`: Python's keyword arguments).
    pub fn in_words(&self) -> String {
        let text = match self {
            Error::Option { option, value, why } => format!("{option} = {value}: {why}"),
            e => e.to_string(),
        };
        text.replace("--force", "force=True")
            .replace("--realisations ", "realisations = ")
    }

    /// `self` said as happening in `what` (`Error::Within`): an interruption stays one.
    pub fn within(self, what: impl Into<String>) -> Error {
        match self {
            Error::Interrupted => Error::Interrupted,
            e => Error::Within {
                what: what.into(),
                inner: Box::new(e),
            },
        }
    }

    /// The error under every `Within`: what kind of error this is.
    pub fn root(&self) -> &Error {
        match self {
            Error::Within { inner, .. } => inner.root(),
            e => e,
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl AsRef<Path>) -> impl FnOnce(std::io::Error) -> Error {
        let path = path.as_ref().to_path_buf();
        move |why| Error::Io { path, why }
    }
}

/// An error of writing that is the machine's, not the input's: no room or no rights.
pub fn out_of_room(e: &std::io::Error) -> bool {
    use std::io::ErrorKind as K;
    matches!(
        e.kind(),
        K::StorageFull | K::QuotaExceeded | K::ReadOnlyFilesystem | K::FileTooLarge | K::WriteZero
    )
}

impl From<dem::DemError> for Error {
    fn from(e: dem::DemError) -> Self {
        match e {
            // A calibration stopped by the run's stop flag (`dem::cancel`).
            dem::DemError::Cancelled => Error::Interrupted,
            e => Error::Engine(e),
        }
    }
}

impl From<crate::run::drop::DropError> for Error {
    fn from(e: crate::run::drop::DropError) -> Self {
        match e {
            crate::run::drop::DropError::Dem(d) => d.into(),
            crate::run::drop::DropError::Container(why) => Error::Input(why),
            e => Error::Drop(e),
        }
    }
}

impl From<crate::setup::bed::BedError> for Error {
    fn from(e: crate::setup::bed::BedError) -> Self {
        use crate::setup::bed::BedError;
        match e {
            BedError::Interrupted => Error::Interrupted,
            BedError::Diverged(d) => Error::Diverged(format!("while preparing the bed: {d}")),
            BedError::Dem(d) => d.into(),
            BedError::Grains(why) => Error::Input(why),
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<crate::run::heap::HeapError> for Error {
    fn from(e: crate::run::heap::HeapError) -> Self {
        use crate::run::heap::HeapError;
        match e {
            HeapError::Interrupted => Error::Interrupted,
            HeapError::Dem(d) => d.into(),
            HeapError::Failed(why) => Error::Diverged(why),
        }
    }
}
