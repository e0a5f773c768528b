//! Small-MLP math with explicit forward and backward passes over one GEMM shim.
//!
//! - [`Mlp`]: configurable widths and [`Activation`]s, gradients with respect to the
//!   parameters and to the input (DARL back-propagates through the transition net
//!   into the encoders).
//! - [`Adam`], [`RmsProp`], [`clip_grad_norm`].
//! - [`RunningNorm`]: running mean/std observation normalizer, saved with policies.
//! - [`GaussianPolicy`]: diagonal Gaussian with a state-independent log-std.
//!
//! Row-major `[batch, features]` buffers everywhere; the hot products go through
//! [`matmul`] and [`dense`] (single-threaded: use the two cores for independent networks
//! instead), whose sums run in one fixed order on every CPU: a seed gives the same
//! networks, bit for bit, on any machine ([`Isa`]).

mod activation;
mod adam;
mod dense;
mod error;
mod frozen;
mod gaussian;
mod gemm;
mod grad;
pub mod grad_check;
mod mlp;
mod normalizer;
mod rmsprop;

pub use activation::Activation;
pub use adam::Adam;
pub use dense::{DenseLayer, dense};
pub use error::NnError;
pub use frozen::{FrozenCache, FrozenMlp};
pub use gaussian::GaussianPolicy;
pub use gemm::{ISA_ENV, Isa, Trans, matmul};
pub use grad::clip_grad_norm;
pub use mlp::{Mlp, MlpCache};
pub use normalizer::RunningNorm;
pub use rmsprop::RmsProp;
