//! Locomotion robots on rapier with Gymnasium MuJoCo v4 semantics.
//!
//! - [`Task`]: `hopper`, `walker2d`, `halfcheetah`, `ant`, `humanoid`, the first four's
//!   `energylim-` variants and `disable-ant`.
//! - [`EnvBuilder`] / [`Env`]: one env with given [`DynamicsParams`]; `reset(seed)` and
//!   `step(action)` that tells terminated from truncated.
//! - [`TransferTask`]: the paper's 20 envs with dynamics `1.5^U(-ξ, ξ) × original`.
//! - [`VecEnv`]: N envs stepped from one action batch into preallocated buffers, with
//!   auto-reset and the final observation of each finished episode.

mod ant;
mod capsule;
mod dynamics;
mod env;
mod error;
mod free_root;
mod humanoid;
mod models;
mod planar;
mod task;
mod transfer;
mod vec_env;

pub use dynamics::{DampingScale, DynamicsParams, flat_len};
pub use env::{Env, EnvBuilder, EnvSnapshot, RewardTerms, RngState, StepOutcome};
pub use error::SimError;
pub use task::{ENERGY_PENALTY, MAX_EPISODE_STEPS, Robot, Task, Variant};
pub use transfer::{PERTURB_BASE, Perturb, TRANSFER_ENVS, TransferTask};
pub use vec_env::{VecEnv, VecEnvSnapshot, env_seed};
