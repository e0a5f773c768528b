//! The exported reward: an ensemble of frozen discriminators (Eq. 8–11) and its file.
//!
//! - `member.rs`: [`Member`], one snapshot and its anchors;
//! - `form.rs`: [`RewardForm`], Eq. 8-11 from the members' logits;
//! - `eval.rs`: a batch through every member ([`EnsembleScratch`], [`MemberInputs`]);
//! - `file.rs`: save and load.

mod eval;
mod file;
mod form;
mod member;
#[cfg(test)]
mod tests;

use eval::Frozen;
pub use eval::{EnsembleScratch, MemberInputs};
pub use form::RewardForm;
pub use member::{DEGENERATE_GAP, Member};

use crate::{Discriminator, DiscriminatorConfig, RewardError};
use darl_nn::RunningNorm;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A frozen reward `r(s, a)`: members, observation normalizer, task, dims, provenance.
///
/// A single discriminator is an ensemble of one. Saved and loaded through
/// `darl_protocol::codec` as [`FileKind::Ensemble`](darl_protocol::FileKind::Ensemble).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ensemble {
    task: String,
    algo: String,
    obs_dim: usize,
    act_dim: usize,
    /// Applied to raw observations before every member. One normalizer serves all
    /// members, so the learner must keep its discriminator normalizer fixed for the
    /// whole run (e.g. statistics of the expert data).
    obs_norm: RunningNorm,
    form: RewardForm,
    members: Vec<Member>,
    provenance: Vec<String>,
    /// The members' discriminators frozen for inference, built on first use.
    #[serde(skip)]
    frozen: Frozen,
}

/// A JSON-friendly description of an ensemble (for `darl ensemble info`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnsembleSummary {
    /// Task it was learned on.
    pub task: String,
    /// Method that learned it.
    pub algo: String,
    /// Number of members.
    pub members: usize,
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub act_dim: usize,
    /// Reward form.
    pub form: RewardForm,
    /// Whether the members have encoders.
    pub encoders: bool,
    /// Parameters over all members.
    pub n_params: usize,
    /// Snapshot iterations of the members.
    pub iterations: Vec<u32>,
    /// Provenance lines.
    pub provenance: Vec<String>,
}

impl Ensemble {
    /// An ensemble of `members` for `task`, learned by `algo`, reading observations
    /// through `obs_norm`. Dims come from the normalizer and the members, which must agree.
    pub fn new(
        task: impl Into<String>,
        algo: impl Into<String>,
        obs_norm: RunningNorm,
        members: Vec<Member>,
        form: RewardForm,
    ) -> Result<Self, RewardError> {
        let act_dim = members.first().map_or(0, |m| m.disc.act_dim());
        let e = Self {
            task: task.into(),
            algo: algo.into(),
            obs_dim: obs_norm.dim(),
            act_dim,
            obs_norm,
            form,
            members,
            provenance: Vec::new(),
            frozen: Frozen::default(),
        };
        e.validate()?;
        Ok(e)
    }

    /// Replaces the provenance lines (what data, which run, which commit, ...).
    pub fn with_provenance(mut self, lines: Vec<String>) -> Self {
        self.provenance = lines;
        self
    }

    /// Checks everything a file could get wrong.
    fn validate(&self) -> Result<(), RewardError> {
        let bad = |why: String| Err(RewardError::Config(why));
        if self.task.trim().is_empty() || self.algo.trim().is_empty() {
            return bad("task and algo names must not be empty".into());
        }
        if self.members.is_empty() {
            return bad("an ensemble needs at least one member".into());
        }
        if self.obs_dim == 0 || self.act_dim == 0 || self.obs_norm.dim() != self.obs_dim {
            return bad(format!(
                "obs {} (normalizer {}) / act {}",
                self.obs_dim,
                self.obs_norm.dim(),
                self.act_dim
            ));
        }
        if self.obs_norm.var().len() != self.obs_dim
            || self.obs_norm.mean().iter().any(|m| !m.is_finite())
            || self
                .obs_norm
                .var()
                .iter()
                .any(|v| !(v.is_finite() && *v >= 0.0))
            || !(self.obs_norm.clip.is_finite() && self.obs_norm.clip > 0.0)
        {
            return bad("observation normalizer has invalid statistics".into());
        }
        if let RewardForm::Normalized { c, space, learner } = self.form {
            if !(c > 0.0 && c <= 1.0) {
                return bad(format!("clip threshold c = {c} is not in (0, 1]"));
            }
            if let Some(i) = self
                .members
                .iter()
                .position(|m| m.anchor_pair(space, learner).is_none())
            {
                return bad(format!(
                    "member {i} has no {space}-space anchors on the learner {learner}, \
                     which the form {} needs (learned by an older build?)",
                    self.form
                ));
            }
        }
        for (i, m) in self.members.iter().enumerate() {
            m.disc
                .validate()
                .map_err(|e| RewardError::Config(format!("member {i}: {e}")))?;
            if m.disc.obs_dim() != self.obs_dim || m.disc.act_dim() != self.act_dim {
                return bad(format!(
                    "member {i} takes obs {} / act {}, the ensemble obs {} / act {}",
                    m.disc.obs_dim(),
                    m.disc.act_dim(),
                    self.obs_dim,
                    self.act_dim
                ));
            }
            if !(0.0..=1.0).contains(&m.d_expert) || !(0.0..=1.0).contains(&m.d_learner) {
                return bad(format!(
                    "member {i}: D_expert / D_learner not probabilities"
                ));
            }
        }
        Ok(())
    }

    /// A random-weight DARL-shaped ensemble (for benches and tests): `members` members,
    /// `D_learner_i ~ U(0.2, 0.45)`, `D_expert_i ~ U(0.55, 0.8)`, a random normalizer.
    pub fn synth(
        task: &str,
        obs_dim: usize,
        act_dim: usize,
        members: usize,
        seed: u64,
    ) -> Result<Self, RewardError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let cfg = DiscriminatorConfig::darl();
        let ms = (0..members)
            .map(|i| {
                let d = Discriminator::new(obs_dim, act_dim, &cfg, &mut rng)?;
                let (hi, lo) = (rng.random_range(0.55..0.8), rng.random_range(0.2..0.45));
                Member::new(d, hi, lo, i as u32)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mean = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        let var = (0..obs_dim).map(|_| rng.random_range(0.5..2.0)).collect();
        Ok(Self::new(
            task,
            "synth",
            RunningNorm::from_stats(mean, var, 1e4),
            ms,
            RewardForm::darl(),
        )?
        .with_provenance(vec![format!("synthetic random weights, seed {seed}")]))
    }

    /// Task name.
    pub fn task(&self) -> &str {
        &self.task
    }

    /// Method name.
    pub fn algo(&self) -> &str {
        &self.algo
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// The observation normalizer applied before every member.
    pub fn obs_norm(&self) -> &RunningNorm {
        &self.obs_norm
    }

    /// How member outputs become the reward.
    pub fn form(&self) -> RewardForm {
        self.form
    }

    /// The members, in snapshot order.
    pub fn members(&self) -> &[Member] {
        &self.members
    }

    /// What the reward is, as 8 hex digits: the CRC-32 of the file's body without its
    /// provenance (which names the process that wrote it), so the same reward learned
    /// twice has the same digest, and runs can say which reward they used.
    pub fn digest(&self) -> Result<String, RewardError> {
        let content = Self {
            provenance: Vec::new(),
            frozen: Frozen::default(),
            ..self.clone()
        };
        let crc = darl_protocol::codec::digest(&content).map_err(RewardError::Config)?;
        Ok(format!("{crc:08x}"))
    }

    /// Number of members.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Always false (an ensemble has at least one member); for clippy's `len` rule.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Provenance lines.
    pub fn provenance(&self) -> &[String] {
        &self.provenance
    }

    /// The same members under another reward form (e.g. the other space of Eq. 8–10:
    /// learning never reads the exported form, so this is what learning with that
    /// form would have exported). Provenance gets a line saying so.
    pub fn with_form(&self, form: RewardForm) -> Result<Self, RewardError> {
        let mut e = Self::new(
            self.task.clone(),
            self.algo.clone(),
            self.obs_norm.clone(),
            self.members.clone(),
            form,
        )?;
        e.provenance = self.provenance.clone();
        e.provenance
            .push(format!("reward form changed from {} to {form}", self.form));
        Ok(e)
    }

    /// The same members exported as `algo`'s reward under `form`, with `provenance`:
    /// what a method that learns exactly as the one that made these members, and only
    /// exports them otherwise, would have written (GAIL-E from GAIL's snapshots).
    pub fn exported_as(
        &self,
        algo: impl Into<String>,
        form: RewardForm,
        provenance: Vec<String>,
    ) -> Result<Self, RewardError> {
        Ok(Self::new(
            self.task.clone(),
            algo,
            self.obs_norm.clone(),
            self.members.clone(),
            form,
        )?
        .with_provenance(provenance))
    }

    /// FLOPs of one pair through every member (multiply-adds count 2).
    pub fn flops_per_pair(&self) -> usize {
        self.members
            .iter()
            .map(|m| {
                let d = &m.disc;
                d.head().flops_per_row()
                    + d.state_encoder().map_or(0, |e| e.flops_per_row())
                    + d.action_encoder().map_or(0, |e| e.flops_per_row())
            })
            .sum()
    }

    /// A JSON-friendly summary.
    pub fn summary(&self) -> EnsembleSummary {
        EnsembleSummary {
            task: self.task.clone(),
            algo: self.algo.clone(),
            members: self.members.len(),
            obs_dim: self.obs_dim,
            act_dim: self.act_dim,
            form: self.form,
            encoders: self.members.iter().all(|m| m.disc.has_encoders()),
            n_params: self.members.iter().map(|m| m.disc.n_params()).sum(),
            iterations: self.members.iter().map(|m| m.iteration).collect(),
            provenance: self.provenance.clone(),
        }
    }
}
