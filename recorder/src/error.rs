//! The recorder's errors.

use std::path::PathBuf;
use thiserror::Error;

/// Why recording, auditing or repairing failed.
#[derive(Debug, Error)]
pub enum RecorderError {
    /// Filesystem error.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Writing or reading MCAP.
    #[error("mcap: {0}")]
    Mcap(#[from] mcap::McapError),
    /// Bus setup.
    #[error(transparent)]
    Bus(#[from] darl_protocol::bus::BusError),
    /// The request makes no sense.
    #[error("{0}")]
    Usage(String),
}
