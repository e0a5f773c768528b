//! The learner: its algorithms, which hold no bus code so that they run in one
//! process for tests and across processes for real, and the learner process's bus
//! side in three modules of their own ([`worker`]: the round loop over iceoryx2
//! ports; [`wire`]: policy and trajectory payloads; [`cli`]: the process's
//! arguments and `main`). Nothing outside those three touches the bus (the error
//! type only wraps its errors).
//!
//! - [`mod@gae`]: generalized advantage estimation.
//! - [`Ppo`]: the clipped-surrogate update (policy and value on two threads).
//! - [`Collector`] / [`Rollout`]: in-process on-policy collection from a `VecEnv`.
//! - [`Agent`] / [`PolicyFile`]: what is trained and what is saved.
//! - [`expert`]: PPO on the true reward, evaluation, demonstrations.
//! - [`reward_learner`]: DARL (Algorithm 2) and the GAIL family inside the PPO loop,
//!   with the knobs of [`reward_config`];
//!   [`algo`] names the methods, [`memory`] is the buffer `R`.
//! - [`returns`]: whole-episode returns under the true and the trained-on reward.
//! - [`checkpoint`]: learner and actor checkpoints of bus runs, for exact resume.
//! - [`reward_overrides`]: departures from the paper's reward-learning settings.

mod absorbing;
pub mod agent;
pub mod algo;
mod batch;
pub mod checkpoint;
pub mod cli;
pub mod error;
pub mod eta;
pub mod expert;
pub mod gae;
pub mod memory;
pub mod ppo;
pub mod returns;
pub mod reward_config;
pub mod reward_learner;
mod reward_model;
pub mod reward_overrides;
pub mod rollout;
pub mod wire;
pub mod worker;

pub use agent::{Agent, PolicyFile, Provenance};
pub use algo::Algo;
pub use error::LearnerError;
pub use gae::gae;
pub use ppo::{Ppo, PpoConfig, PpoState, PpoStats};
pub use returns::{EpisodeReturns, RoundReturns};
pub use reward_config::{DiscData, RewardConfig};
pub use reward_learner::{RewardLearner, RewardStats};
pub use reward_overrides::RewardOverrides;
pub use rollout::{Collector, CollectorState, EpisodeStats, Rollout};
