//! How member outputs become the reward: Eq. 8-11 (and the single-discriminator
//! forms), from the members' logits.

use super::{DEGENERATE_GAP, Ensemble};
use crate::RewardError;
use crate::anchors::{LearnerData, NormSpace};
use crate::error::check_len;
use crate::loss::sigmoid;
use serde::{Deserialize, Serialize};

/// How member outputs become the reward.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum RewardForm {
    /// The paper's exported reward, Eq. 8–11, with clip threshold `c` (0.5 in the
    /// paper): DARL and GAIL-E.
    Normalized {
        /// Clip threshold of Eq. 10, in (0, 1].
        c: f32,
        /// Space of Eq. 8–10 (the paper: probabilities).
        space: NormSpace,
        /// Data behind `D_learner_i` (the paper is silent; `Batch` so far).
        learner: LearnerData,
    },
    /// `−log(1 − mean_i D_i)` (Eq. 7's `r_origin`); with one member, GAIL's own reward
    /// `−log(1 − D)` (GAIL, GAIL-B, GAIL-DAC, VAIL).
    MeanProbability,
    /// `mean_i logit_i`: members whose head is AIRL's `g`, the transfer reward of AIRL.
    MeanLogit,
}

impl RewardForm {
    /// The paper's DARL export: Eq. 8–11 with `c` = 0.5, in probability space,
    /// `D_learner_i` on the member's own batch.
    pub fn darl() -> Self {
        Self::normalized(NormSpace::Probability, LearnerData::Batch)
    }

    /// Eq. 8–11 with the paper's `c` in `space`, anchored on `learner` data.
    pub fn normalized(space: NormSpace, learner: LearnerData) -> Self {
        Self::Normalized {
            c: crate::paper::CLIP_C,
            space,
            learner,
        }
    }
}

impl std::fmt::Display for RewardForm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Normalized { c, space, learner } => write!(
                f,
                "Eq. 8-11 (c = {c}) in {space} space, D_learner_i on the learner {learner}"
            ),
            Self::MeanProbability => f.write_str("-log(1 - mean_i D_i)"),
            Self::MeanLogit => f.write_str("mean_i logit_i"),
        }
    }
}

/// Per-member constants of Eq. 8–9 in the form's space, hoisted out of the row loop.
struct Norm {
    /// `D_learner_i`.
    lo: f32,
    /// `1 / (D_expert_i − D_learner_i)`, or `None` for a degenerate member.
    inv_gap: Option<f32>,
}

impl Ensemble {
    /// Per member, `(learner, expert)` anchors of Eq. 9 in the form's space (the
    /// paper's probabilities for the forms that do not normalize).
    pub fn anchor_pairs(&self) -> Vec<(f32, f32)> {
        let (space, learner) = match self.form {
            RewardForm::Normalized { space, learner, .. } => (space, learner),
            _ => (NormSpace::Probability, LearnerData::Batch),
        };
        self.members
            .iter()
            .map(|m| {
                m.anchor_pair(space, learner)
                    .unwrap_or((m.d_learner, m.d_expert))
            })
            .collect()
    }

    /// `D^min = min_i D_learner_i` (Eq. 8), in the form's space.
    pub fn d_min(&self) -> f32 {
        self.anchor_pairs()
            .iter()
            .map(|p| p.0)
            .fold(f32::INFINITY, f32::min)
    }

    /// `D^max = max_i D_expert_i` (Eq. 8), in the form's space.
    pub fn d_max(&self) -> f32 {
        self.anchor_pairs()
            .iter()
            .map(|p| p.1)
            .fold(f32::NEG_INFINITY, f32::max)
    }

    /// The lowest contribution Eq. 10 can give a member, reached when Eq. 9 clips at
    /// 0: `D^min` (its sigmoid in logit space). `None` for the other forms.
    pub fn floor(&self) -> Option<f32> {
        match self.form {
            RewardForm::Normalized { space, c, .. } => Some(
                match space {
                    NormSpace::Probability => self.d_min(),
                    NormSpace::Logit => crate::sigmoid(self.d_min()),
                }
                .min(c),
            ),
            _ => None,
        }
    }

    /// Rewards `out [n]` from every member's logits `logits [n, M]` (Eq. 8-11 or the
    /// other forms; see [`Ensemble::evaluate`]), and each member's contribution into
    /// `per_member [n, M]` when given.
    pub fn rewards_from_logits(
        &self,
        logits: &[f32],
        out: &mut [f32],
        per_member: Option<&mut [f32]>,
    ) -> Result<(), RewardError> {
        let m_count = self.members.len();
        let n = out.len();
        check_len("ensemble logits", logits.len(), n * m_count)?;
        let mut per_member = per_member;
        if let Some(pm) = per_member.as_deref() {
            check_len("ensemble per_member", pm.len(), n * m_count)?;
        }
        let pairs = self.anchor_pairs();
        let d_min = pairs.iter().map(|p| p.0).fold(f32::INFINITY, f32::min);
        let d_max = pairs.iter().map(|p| p.1).fold(f32::NEG_INFINITY, f32::max);
        let span = d_max - d_min;
        let norms: Vec<Norm> = pairs
            .iter()
            .map(|&(lo, hi)| Norm {
                lo,
                inv_gap: ((hi - lo).abs() >= DEGENERATE_GAP).then(|| 1.0 / (hi - lo)),
            })
            .collect();
        let inv_m = 1.0 / m_count as f32;
        for (r, (o, row)) in out.iter_mut().zip(logits.chunks_exact(m_count)).enumerate() {
            let mut sum = 0.0f32;
            for (i, (&l, nm)) in row.iter().zip(&norms).enumerate() {
                let (v, acc) = match self.form {
                    RewardForm::Normalized { c, space, .. } => {
                        let x = match space {
                            NormSpace::Probability => sigmoid(l),
                            NormSpace::Logit => l,
                        };
                        let tilde = match nm.inv_gap {
                            Some(inv) => ((x - nm.lo) * inv).clamp(0.0, 1.0),
                            None => 0.5,
                        };
                        let norm = tilde * span + d_min;
                        let v = match space {
                            NormSpace::Probability => norm,
                            NormSpace::Logit => sigmoid(norm),
                        }
                        .min(c);
                        (v, v)
                    }
                    // Accumulate 1 − D_i = σ(−l) directly: no cancellation near D = 1.
                    RewardForm::MeanProbability => (sigmoid(l), sigmoid(-l)),
                    RewardForm::MeanLogit => (l, l),
                };
                sum += acc;
                if let Some(pm) = per_member.as_deref_mut() {
                    pm[r * m_count + i] = v;
                }
            }
            let mean = sum * inv_m;
            *o = match self.form {
                // mean ≤ c < 1 in the paper; the floor only guards c = 1.
                RewardForm::Normalized { .. } => -(-mean.min(1.0 - f32::EPSILON)).ln_1p(),
                RewardForm::MeanProbability => -mean.max(f32::MIN_POSITIVE).ln(),
                RewardForm::MeanLogit => mean,
            };
        }
        Ok(())
    }
}
