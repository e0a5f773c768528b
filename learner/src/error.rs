//! Errors of the learner library.

use thiserror::Error;

/// Everything the learner's algorithms can fail with.
#[derive(Debug, Error)]
pub enum LearnerError {
    /// From the simulator.
    #[error(transparent)]
    Sim(#[from] darl_sim::SimError),
    /// From a file codec.
    #[error(transparent)]
    Codec(#[from] darl_protocol::CodecError),
    /// From the bus.
    #[error(transparent)]
    Bus(#[from] darl_protocol::bus::BusError),
    /// From network construction.
    #[error(transparent)]
    Nn(#[from] darl_nn::NnError),
    /// From reward learning.
    #[error(transparent)]
    Reward(#[from] darl_reward::RewardError),
    /// SIGINT or SIGTERM arrived during this round.
    #[error("interrupted during round {round}")]
    Interrupted {
        /// The round that was running.
        round: u32,
    },
    /// A file does not fit what it is used for.
    #[error("{0}")]
    Mismatch(String),
    /// Filesystem error.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The error.
        source: std::io::Error,
    },
}
