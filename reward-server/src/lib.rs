//! The reward server: a frozen reward ensemble (`reward.ensemble`) answering batched
//! queries from any number of agents over iceoryx2 request-response, and the Rust
//! client of it.
//!
//! - [`server::run`] (configured with [`ServerBuilder`]): coalesces the requests
//!   waiting into one batch, evaluates it on every core ([`Evaluator`]), answers each
//!   client, refuses bad input with a reason, publishes each request/response pair on
//!   `<service>/audit` and stats on `<service>/stats`.
//! - [`RewardClient`]: connect, send observations and actions, get rewards;
//!   reconnects after a server restart.

pub mod cli;
pub mod client;
mod error;
pub mod evaluator;
pub mod server;
mod stats;

pub use client::{Reply, RewardClient};
pub use error::ServeError;
pub use evaluator::Evaluator;
pub use server::{ServerBuilder, ServerConfig, ensemble_hash, run};
pub use stats::StatsReport;
