//! Errors of the simulation library.

use thiserror::Error;

/// Everything that can go wrong when building or stepping an env.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// The task name is not one of [`crate::Task::ALL_NAMES`].
    #[error("unknown task '{0}' (known: {known})", known = crate::Task::ALL_NAMES.join(", "))]
    UnknownTask(String),
    /// An action slice had the wrong length.
    #[error("action has {got} entries, task '{task}' expects {expected}")]
    ActionLength {
        /// Task name.
        task: String,
        /// Expected action dimension (times the number of envs for a vector env).
        expected: usize,
        /// Length received.
        got: usize,
    },
    /// An action entry was NaN or infinite; the simulation was not touched.
    #[error("action entry {index} is not finite ({value}); the env state is unchanged")]
    NonFiniteAction {
        /// Index into the action slice.
        index: usize,
        /// The offending value.
        value: f32,
    },
    /// An output buffer had the wrong length.
    #[error("{what} buffer has {got} entries, expected {expected}")]
    BufferLength {
        /// Which buffer.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length received.
        got: usize,
    },
    /// `step` was called on an env whose episode has ended (or that was never reset).
    #[error("step called before reset or after the episode ended; call reset first")]
    NeedsReset,
    /// A dynamics or transfer parameter is out of its valid range.
    #[error("invalid dynamics parameter: {0}")]
    InvalidParam(String),
}
