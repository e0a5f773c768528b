//! The `darl` command's library: each subcommand is a module with a `run`-style entry
//! point that `main.rs` calls after parsing arguments.

pub mod bench;
pub mod demo;
pub mod demos;
pub mod eval;
pub mod expert;
pub mod fonts;
pub mod launch;
pub mod learn;
pub mod npz;
pub mod plot;
pub mod policy;
pub mod policy_dependency;
pub mod render;
pub mod rollout;
