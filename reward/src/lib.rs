//! Reward learning math for DARL and its comparison methods (pure, no bus).
//!
//! - [`loss`]: stable GAIL BCE from logits and the training reward `−log(1 − D)`.
//! - [`Discriminator`]: encoders `E_s`, `E_a` and head `D(z)` (DARL), or a plain
//!   `D(s, a)` (GAIL family), or a plain state-only `D(s)` (AIRL-SO's exported `g`),
//!   with batched forward/backward over flat parameters; [`DiscriminatorOptimizer`]
//!   steps them (and the AIRL / VAIL nets) with RMSProp.
//! - [`AirlDiscriminator`]: AIRL-SA / AIRL-SO, logit `g + γ (1 − done) h(s') − h(s) −
//!   log π(a|s)`; exports `g` as a member for [`RewardForm::MeanLogit`].
//! - [`VailDiscriminator`]: VAIL's stochastic encoder `N(μ, σ²)`, linear `D(z)`, KL
//!   bottleneck with adaptive `β`; exports `D ∘ E^μ` as a plain member for
//!   [`RewardForm::MeanProbability`].
//! - [`TransitionNet`]: `q(s' | z)`, a Gaussian with `tanh` log-variance, trained by
//!   maximum likelihood; [`Vclub`]: the shuffled vCLUB bound on `I(z; s')`.
//! - [`DiscriminatorUpdate`]: one update on Eq. 7 (GAIL loss + η · vCLUB).
//! - [`Ensemble`]: frozen [`Member`]s and the exported reward of Eq. 8–11, saved as a
//!   [`darl_protocol::FileKind::Ensemble`] file.
//! - [`paper`]: the hyper-parameters of the paper's appendix tables.
//!
//! Every buffer is row-major `[rows, features]`; observations given to discriminators
//! and `q` are normalized, the ensemble normalizes raw observations itself.
#![deny(missing_docs)]

mod airl;
mod anchors;
mod discriminator;
mod ensemble;
mod error;
mod frozen;
pub mod loss;
mod optimizer;
pub mod paper;
mod params;
mod transition;
mod update;
mod vail;
mod vclub;

pub use airl::{AirlBatch, AirlCache, AirlConfig, AirlDiscriminator};
pub use anchors::{Anchors, LearnerData, MeanOutput, NormSpace};
pub use discriminator::{
    Discriminator, DiscriminatorCache, DiscriminatorConfig, EncoderConfig, EncodersConfig,
    TILE_ROWS,
};
pub use ensemble::{
    DEGENERATE_GAP, Ensemble, EnsembleScratch, EnsembleSummary, Member, MemberInputs, RewardForm,
};
pub use error::RewardError;
pub use frozen::{FrozenDiscriminator, FrozenDiscriminatorCache};
pub use loss::{GailBce, bce_with_logits, gail_bce, sigmoid, softplus, training_reward};
pub use optimizer::DiscriminatorOptimizer;
pub use params::ParamVector;
pub use transition::{TransitionCache, TransitionConfig, TransitionNet, TransitionStats};
pub use update::{DiscriminatorBatch, DiscriminatorUpdate, LossWeights, UpdateStats};
pub use vail::{VailCache, VailConfig, VailDiscriminator, VailStats};
pub use vclub::Vclub;
