//! Locomotion robots on rapier with Gymnasium MuJoCo v4 semantics.
//!
//! - [`Task`]: `hopper`, `walker2d`, `halfcheetah`, `ant`, `humanoid`, the first four's
//!   `energylim-` variants and `disable-ant`.
//! - [`EnvBuilder`] / [`Env`]: one env with given [`DynamicsParams`]; `reset(seed)` and
//!   `step(action)` that tells terminated from truncated.
//! - [`TransferTask`]: the paper's 20 envs with dynamics `1.5^U(-ξ, ξ) × original`.
//! - [`VecEnv`]: N envs stepped from one action batch into preallocated buffers, with
//!   auto-reset and the final observation of each finished episode.
//!
//! # No continuous collision detection
//!
//! Every robot's world sets `max_ccd_substeps = 0`. rapier's CCD sweeps each body that
//! moves more than half its thinnest extent in a step against the fixed colliders and
//! clamps it at the first impact; our only fixed collider is the floor, a half-space, at
//! which the contact constraints already hold the links. Counted in a build that logged
//! every clamp (random and expert rollouts of the five robots at perturbed gravity and
//! damping, `darl bench sim`), CCD never clamped a body, and turning it off changed
//! no bit (`deploy/bench/same_physics.sh`; HalfCheetah GAIL and Ant GAIL-E learned the
//! same rewards, digests 312b3970 and a7277fbb): it cost HalfCheetah 10-13 % and Ant 3-8 %
//! of the time and did nothing. MuJoCo has no CCD either.
//!
//! # No incremental BVH optimization, but for the Humanoid
//!
//! The broad phase's BVH is re-optimized a subtree at a time every step, a pass for the
//! tree's query quality (rapier's docs discourage turning it off, a concern of large
//! scenes). Hopper, Walker2d, HalfCheetah and Ant (5-14 colliders, which touch only the
//! floor) turn it off: they are bit-identical without it (`same_physics.sh`; HalfCheetah
//! GAIL and Ant GAIL-E learn the same rewards, as above), HalfCheetah 1.10-1.12× and Ant
//! 1.06-1.10× faster. The Humanoid keeps it: its bodies collide with
//! each other, and the tree's shape changes the order in which its new contact pairs
//! are found, and with it the trajectories.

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
