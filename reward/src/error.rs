//! The one error type of the crate.

use darl_nn::NnError;
use darl_protocol::CodecError;
use std::path::PathBuf;
use thiserror::Error;

/// Everything that can go wrong building, training, evaluating or loading reward models.
#[derive(Debug, Error)]
pub enum RewardError {
    /// A slice does not have the length its shape asks for (a caller bug or bad data).
    #[error("shape: {0}")]
    Shape(String),
    /// A configuration or hyper-parameter is unusable.
    #[error("config: {0}")]
    Config(String),
    /// A batch cannot be trained on (e.g. no expert rows).
    #[error("batch: {0}")]
    Batch(String),
    /// A network could not be built.
    #[error(transparent)]
    Nn(#[from] NnError),
    /// The ensemble file could not be written or read (I/O, header, version, checksum).
    #[error(transparent)]
    Codec(#[from] CodecError),
    /// The file decoded but its contents are inconsistent (a damaged or forged file).
    #[error("{path}: invalid ensemble: {why}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is inconsistent.
        why: String,
    },
    /// The ensemble was learned for another task than the caller's.
    #[error(
        "{path}: the ensemble was learned for task '{found}', not '{expected}' \
         (learn a reward for '{expected}' or pass the matching task)"
    )]
    WrongTask {
        /// The file.
        path: PathBuf,
        /// Task recorded in the file.
        found: String,
        /// Task the caller asked for.
        expected: String,
    },
    /// The ensemble's observation/action widths differ from the caller's.
    #[error(
        "{path}: the ensemble of task '{task}' takes obs {found_obs} / act {found_act}, \
         the caller has obs {expected_obs} / act {expected_act}"
    )]
    WrongDims {
        /// The file.
        path: PathBuf,
        /// Task recorded in the file.
        task: String,
        /// Observation width in the file.
        found_obs: usize,
        /// Action width in the file.
        found_act: usize,
        /// Observation width the caller has.
        expected_obs: usize,
        /// Action width the caller has.
        expected_act: usize,
    },
}

/// Checks `got == want` for a slice called `what`.
pub(crate) fn check_len(what: &str, got: usize, want: usize) -> Result<(), RewardError> {
    if got == want {
        Ok(())
    } else {
        Err(RewardError::Shape(format!(
            "{what}: {got} values, expected {want}"
        )))
    }
}
