//! Errors of the NN library.

use thiserror::Error;

/// Everything that can go wrong building or loading networks.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum NnError {
    /// Inconsistent layer sizes, activations or parameter counts.
    #[error("network shape: {0}")]
    Shape(String),
}
