//! The host's errors, grouped by kind, each naming what a user needs to act:
//! the file, the step or field, and what was expected.

use std::path::{Path, PathBuf};

/// Anything that stops a command or one file of a batch.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file failed at the OS level.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// An image could not be decoded, or exceeds the decoding limits.
    #[error("{}: cannot read image: {message}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// An image could not be encoded in the requested format.
    #[error("{}: cannot write image: {message}", path.display())]
    Encode {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A curves file is malformed or holds invalid curves.
    #[error("{}: invalid curves file: {message}", path.display())]
    Curves {
        /// The file.
        path: PathBuf,
        /// What went wrong (line and column, or the curve id).
        message: String,
    },
    /// A pipeline file is malformed or does not match the filters.
    #[error("{}: {message}", path.display())]
    Pipeline {
        /// The file.
        path: PathBuf,
        /// What went wrong, naming the step and key.
        message: String,
    },
    /// A parameter given on the command line is not accepted.
    #[error("{0}")]
    Param(String),
    /// No loaded plugin offers this filter.
    #[error("{0}")]
    UnknownFilter(String),
    /// A filter failed (returned an error, panicked, or returned garbage).
    #[error("filter \"{filter}\" ({plugin}) failed: {message}")]
    Filter {
        /// The filter id.
        filter: String,
        /// Plugin name and file.
        plugin: String,
        /// The plugin's message.
        message: String,
    },
    /// A request that cannot be honoured as given.
    #[error("{0}")]
    Usage(String),
    /// The work ran but its result is refused (no curves under
    /// `--require-curves`): the file failed.
    #[error("{0}")]
    Refused(String),
    /// The user asked to stop (Ctrl-C); nothing was written for this file.
    #[error("cancelled: nothing written")]
    Cancelled,
}

impl Error {
    /// An I/O error on a path.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_owned(),
            source,
        }
    }
}

/// Results of the host.
pub type Result<T, E = Error> = std::result::Result<T, E>;
