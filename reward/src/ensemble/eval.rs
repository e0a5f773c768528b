//! Evaluating an ensemble on a batch: inputs prepared once, every member one
//! batched forward per tile of rows through its frozen copy.

use super::Ensemble;
use crate::discriminator::TILE_ROWS;
use crate::error::check_len;
use crate::loss::sigmoid;
use crate::{FrozenDiscriminator, FrozenDiscriminatorCache, RewardError};
use std::sync::OnceLock;

/// [`FrozenDiscriminator`]s derived from an ensemble's members (which never change
/// once the ensemble exists): equal whenever the members are, so not compared.
#[derive(Debug, Clone, Default)]
pub(super) struct Frozen(OnceLock<Vec<FrozenDiscriminator>>);

impl PartialEq for Frozen {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Reusable scratch of [`Ensemble`] evaluation (one per thread).
#[derive(Debug, Default, Clone)]
pub struct EnsembleScratch {
    inputs: MemberInputs,
    frozen: FrozenDiscriminatorCache,
    /// `[tile]` one member's logits.
    column: Vec<f32>,
    /// `[tile, members]` logits.
    logits: Vec<f32>,
}

/// What every member reads, prepared once per batch by [`Ensemble::prepare`]:
/// observations normalized, actions clipped to the action bounds.
#[derive(Debug, Default, Clone)]
pub struct MemberInputs {
    obs_dim: usize,
    act_dim: usize,
    /// `[rows, obs_dim]`.
    obs: Vec<f32>,
    /// `[rows, act_dim]`.
    act: Vec<f32>,
}

impl MemberInputs {
    /// Rows prepared.
    pub fn rows(&self) -> usize {
        self.act.len() / self.act_dim.max(1)
    }
}

impl Ensemble {
    /// Builds the members' inference copies now rather than on the first evaluation
    /// (a server calls it at load, so that its first answer is not slower than the
    /// rest: for 100 DARL members that is 24.5 MB laid out).
    pub fn freeze(&self) {
        self.frozen();
    }

    /// The members' discriminators frozen for inference (same logits as
    /// [`Discriminator::forward`]).
    fn frozen(&self) -> &[FrozenDiscriminator] {
        self.frozen.0.get_or_init(|| {
            self.members
                .iter()
                .map(|m| FrozenDiscriminator::new(&m.disc))
                .collect()
        })
    }

    /// Rewards `[N]` of raw observations `obs` (`[N, obs_dim]`) and actions `act`
    /// (`[N, act_dim]`), `N = out.len()`. Allocates scratch; hot loops use
    /// [`Ensemble::rewards_with`].
    pub fn rewards(&self, obs: &[f32], act: &[f32], out: &mut [f32]) -> Result<(), RewardError> {
        self.evaluate(obs, act, out, None, &mut EnsembleScratch::default())
    }

    /// [`Ensemble::rewards`] with reusable scratch.
    pub fn rewards_with(
        &self,
        obs: &[f32],
        act: &[f32],
        out: &mut [f32],
        scratch: &mut EnsembleScratch,
    ) -> Result<(), RewardError> {
        self.evaluate(obs, act, out, None, scratch)
    }

    /// Rewards `[N]` and, when `per_member` (`[N, M]`, row-major) is given, each member's
    /// contribution before the average: `D^norm_clip_i` (Eq. 10) for
    /// [`RewardForm::Normalized`](crate::RewardForm::Normalized), `D_i` for [`RewardForm::MeanProbability`](crate::RewardForm::MeanProbability), the logit
    /// for [`RewardForm::MeanLogit`](crate::RewardForm::MeanLogit).
    ///
    /// Evaluated tile by tile (1024 rows, so intermediates stay in cache) and member by
    /// member within a tile: every network runs one batched forward over the tile's
    /// rows, never one row at a time.
    ///
    /// # Which space Eq. 8–11 normalize in
    ///
    /// **Probability space**, exactly as the paper writes Eq. 8–11: `D_i = σ(logit_i)`
    /// is the member's output in [0, 1]; `D_expert_i`, `D_learner_i` are mean
    /// *outputs* (probabilities) stored with the member; Eq. 9
    /// `D̃_i = clip_[0,1]((D_i − D_learner_i) / (D_expert_i − D_learner_i))`; Eq. 8
    /// `D^norm_i = D̃_i (D^max − D^min) + D^min` with `D^min = min_i D_learner_i`,
    /// `D^max = max_i D_expert_i`; Eq. 10 `min(D^norm_i, c)`; Eq. 11
    /// `r = −log(1 − mean_i D^norm_clip_i)`. Why not logit space: the brief is the
    /// paper's algorithm, and its constants are defined on outputs — `c` = 0.5 is the
    /// "maximum output of the discriminator", and D^min/D^max are "discriminator
    /// outputs observed during training". The first author's later public code
    /// clamps logits to [learner_i, expert_i], maps them to [−R/2, R/2] and applies a
    /// sigmoid before the clip; that is a different function (a mean of sigmoids of
    /// rescaled logits is not an affine map of the probabilities). It is available as
    /// [`NormSpace::Logit`](crate::NormSpace::Logit): Eq. 9 on logits with the members' mean logits as anchors,
    /// Eq. 8 onto `[L^min, L^max]` (the extreme mean logits), then `σ` and Eq. 10.
    /// [`LearnerData`](crate::LearnerData) picks whether `D_learner_i` is the mean over the member's own
    /// batch (the default) or over a sample of the whole memory buffer `R`.
    ///
    /// # Degenerate members
    ///
    /// When `|D_expert_i − D_learner_i| <` [`DEGENERATE_GAP`](crate::DEGENERATE_GAP) Eq. 9 is 0/0 (or x/0): the
    /// member did not separate expert from learner, so it carries no reward
    /// information. We set `D̃_i = 0.5` for every input — the midpoint of its range, a
    /// constant that neither rewards nor punishes any `(s, a)` and keeps the other
    /// members' ordering; no NaN or infinity can arise. (The limit of Eq. 9 as the gap
    /// shrinks would be a hard step at `D_learner_i`, the most exploitable output
    /// possible, which is what the normalization exists to prevent.) A member with
    /// `D_expert_i < D_learner_i` is used as Eq. 9 reads, i.e. inverted.
    pub fn evaluate(
        &self,
        obs: &[f32],
        act: &[f32],
        out: &mut [f32],
        per_member: Option<&mut [f32]>,
        scratch: &mut EnsembleScratch,
    ) -> Result<(), RewardError> {
        let m_count = self.members.len();
        let n = out.len();
        check_len("ensemble obs", obs.len(), n * self.obs_dim)?;
        check_len("ensemble act", act.len(), n * self.act_dim)?;
        let mut per_member = per_member;
        if let Some(pm) = per_member.as_deref() {
            check_len("ensemble per_member", pm.len(), n * m_count)?;
        }
        let (od, ad) = (self.obs_dim, self.act_dim);
        let mut logits = std::mem::take(&mut scratch.logits);
        for (t, out_tile) in out.chunks_mut(TILE_ROWS).enumerate() {
            let (r0, rows) = (t * TILE_ROWS, out_tile.len());
            logits.resize(rows * m_count, 0.0);
            let run = self.member_logits(
                &obs[r0 * od..(r0 + rows) * od],
                &act[r0 * ad..(r0 + rows) * ad],
                0..m_count,
                &mut logits,
                scratch,
            );
            if let Err(e) = run {
                scratch.logits = logits;
                return Err(e);
            }
            let pm = per_member
                .as_deref_mut()
                .map(|pm| &mut pm[r0 * m_count..(r0 + rows) * m_count]);
            self.rewards_from_logits(&logits, out_tile, pm)?;
        }
        scratch.logits = logits;
        Ok(())
    }

    /// Normalizes `obs` (`[n, obs_dim]`, raw) and clips `act` (`[n, act_dim]`) into
    /// `inputs`: members were trained on actions as the env executes them, clipped to
    /// the robots' bounds [-1, 1] (a policy's raw Gaussian samples go beyond).
    pub fn prepare(
        &self,
        obs: &[f32],
        act: &[f32],
        inputs: &mut MemberInputs,
    ) -> Result<(), RewardError> {
        let (od, ad) = (self.obs_dim, self.act_dim);
        let n = obs.len() / od.max(1);
        check_len("ensemble obs", obs.len(), n * od)?;
        check_len("ensemble act", act.len(), n * ad)?;
        inputs.obs_dim = od;
        inputs.act_dim = ad;
        inputs.obs.resize(n * od, 0.0);
        self.obs_norm.normalize(obs, &mut inputs.obs);
        inputs.act.clear();
        inputs.act.extend(act.iter().map(|a| a.clamp(-1.0, 1.0)));
        Ok(())
    }

    /// The logits `out [rows]` of member `j` on prepared `inputs`, one batched forward
    /// per tile of rows. `then` is the member the caller evaluates next on this thread,
    /// if known: its weights are pulled into L2 while this one runs.
    pub fn member_logit_column(
        &self,
        j: usize,
        inputs: &MemberInputs,
        out: &mut [f32],
        scratch: &mut EnsembleScratch,
        then: Option<usize>,
    ) -> Result<(), RewardError> {
        let (od, ad) = (self.obs_dim, self.act_dim);
        let frozen = self.frozen();
        if j >= frozen.len() || then.is_some_and(|t| t >= frozen.len()) {
            return Err(RewardError::Batch(format!(
                "member {j} (then {then:?}) of an ensemble of {}",
                frozen.len()
            )));
        }
        if (inputs.obs_dim, inputs.act_dim) != (od, ad) {
            return Err(RewardError::Batch(format!(
                "inputs prepared for dims ({}, {}), the ensemble's are ({od}, {ad})",
                inputs.obs_dim, inputs.act_dim
            )));
        }
        let n = inputs.rows();
        check_len("member logits", out.len(), n)?;
        let d = &frozen[j];
        let tiles = n.div_ceil(TILE_ROWS);
        for (t, o) in out.chunks_mut(TILE_ROWS).enumerate() {
            let (r0, rows) = (t * TILE_ROWS, o.len());
            // The next member only while the last tile runs (earlier tiles find this
            // member's weights in cache already).
            let next = if t + 1 < tiles {
                None
            } else {
                then.map(|t| &frozen[t])
            };
            let logits = d.logits(
                &inputs.obs[r0 * od..(r0 + rows) * od],
                &inputs.act[r0 * ad..(r0 + rows) * ad],
                rows,
                &mut scratch.frozen,
                next,
            );
            o.copy_from_slice(logits);
        }
        Ok(())
    }

    /// The logits of members `range` on `n` rows (`obs [n, od]`, `act [n, ad]`, raw)
    /// into `out [n, range.len()]`, row-major: [`Ensemble::prepare`], then
    /// [`Ensemble::member_logit_column`] member by member.
    pub fn member_logits(
        &self,
        obs: &[f32],
        act: &[f32],
        range: std::ops::Range<usize>,
        out: &mut [f32],
        scratch: &mut EnsembleScratch,
    ) -> Result<(), RewardError> {
        if range.end > self.members.len() || range.start > range.end {
            return Err(RewardError::Batch(format!(
                "members {range:?} of an ensemble of {}",
                self.members.len()
            )));
        }
        let mut inputs = std::mem::take(&mut scratch.inputs);
        let mut column = std::mem::take(&mut scratch.column);
        let run = (|| {
            self.prepare(obs, act, &mut inputs)?;
            let (n, w) = (inputs.rows(), range.len());
            check_len("ensemble member logits", out.len(), n * w)?;
            column.resize(n, 0.0);
            for j in range.clone() {
                let then = (j + 1 < range.end).then_some(j + 1);
                self.member_logit_column(j, &inputs, &mut column, scratch, then)?;
                for (r, &l) in column.iter().enumerate() {
                    out[r * w + j - range.start] = l;
                }
            }
            Ok(())
        })();
        scratch.inputs = inputs;
        scratch.column = column;
        run
    }

    /// Raw member outputs `D_i = σ(logit_i)` (`[N, M]`, row-major) for analysis (e.g. the
    /// classification precision of each member), `N = out.len() / M`.
    pub fn member_probabilities(
        &self,
        obs: &[f32],
        act: &[f32],
        out: &mut [f32],
        scratch: &mut EnsembleScratch,
    ) -> Result<(), RewardError> {
        self.member_logits(obs, act, 0..self.members.len(), out, scratch)?;
        out.iter_mut().for_each(|v| *v = sigmoid(*v));
        Ok(())
    }
}
