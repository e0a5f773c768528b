//! Errors of the NN library.

use thiserror::Error;

/// Everything that can go wrong building or loading networks.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum NnError {
    /// Inconsistent layer sizes, activations or parameter counts.
    #[error("network shape: {0}")]
    Shape(String),
    /// A setting the library reads from its environment is not valid here.
    #[error("configuration: {0}")]
    Config(String),
}
