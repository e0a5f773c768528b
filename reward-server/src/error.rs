//! Errors of the reward server and its client.

use darl_protocol::bus::RewardReason;
use thiserror::Error;

/// Why serving or querying failed.
#[derive(Debug, Error)]
pub enum ServeError {
    /// The ensemble file could not be used.
    #[error(transparent)]
    Reward(#[from] darl_reward::RewardError),
    /// Bus setup.
    #[error(transparent)]
    Bus(#[from] darl_protocol::bus::BusError),
    /// The server's response does not answer the request.
    #[error("reward protocol: {0}")]
    Protocol(String),
    /// Filesystem error.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The server refused a request.
    #[error("the reward server refused the request: {}", .0.name())]
    Refused(RewardReason),
    /// No response within the timeout (server gone or restarting).
    #[error("no response from reward service '{service}' within {timeout_ms} ms")]
    Timeout {
        /// The service.
        service: String,
        /// The timeout.
        timeout_ms: u64,
    },
    /// The inputs do not fit.
    #[error("{0}")]
    Usage(String),
}
