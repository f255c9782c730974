//! Why a run folder could not be written or read: the one error of every file of a run,
//! shared by the folder's main files and its force files, each message naming the file.

use std::path::{Path, PathBuf};

/// Why a run folder could not be written or read. Each message names the file.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A file could not be written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A file could not be written whole.
    #[error(transparent)]
    Write(#[from] crate::output::atomic::WriteError),
    /// Another process is writing the run folder.
    #[error(
        "{dir}: another process ({holder}) is writing this run folder; wait for it, or use another --out"
    )]
    Locked {
        /// The run folder.
        dir: PathBuf,
        /// Who holds it: `process <pid>`, as that process wrote it.
        holder: String,
    },
    /// A file is there but its content is not what a run folder holds.
    #[error("{path}: {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RecordError + '_ {
    move |source| RecordError::Io {
        path: path.to_owned(),
        source,
    }
}

pub(crate) fn invalid(path: &Path, reason: impl Into<String>) -> RecordError {
    RecordError::Invalid {
        path: path.to_owned(),
        reason: reason.into(),
    }
}
