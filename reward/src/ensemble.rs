//! The exported reward: an ensemble of frozen discriminators (Eq. 8–11) and its file.

use crate::anchors::{Anchors, LearnerData, NormSpace};
use crate::discriminator::TILE_ROWS;
use crate::error::check_len;
use crate::loss::sigmoid;
use crate::{
    Discriminator, DiscriminatorCache, DiscriminatorConfig, FrozenDiscriminator,
    FrozenDiscriminatorCache, RewardError,
};
use darl_nn::RunningNorm;
use darl_protocol::{FileKind, read_file, write_file};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::OnceLock;

/// A member whose `|D_expert_i − D_learner_i|` is below this is *degenerate*: Eq. 9
/// would divide by (almost) zero. 1e-6 is ~16 f32 ulps at 0.5, far below any separation
/// a trained discriminator reports, so only members that learned nothing fall under it.
pub const DEGENERATE_GAP: f32 = 1e-6;

/// One frozen snapshot `(φ, ψ)` of Algorithm 2 with its normalization constants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Member {
    disc: Discriminator,
    d_expert: f32,
    d_learner: f32,
    iteration: u32,
    /// Mean logits and the memory-buffer means, where the snapshot measured them
    /// (needed by the logit-space and buffer forms of Eq. 8–9).
    anchors: Option<Anchors>,
}

impl Member {
    /// A member from a discriminator and its mean outputs `D_expert_i`, `D_learner_i`
    /// (both in [0, 1]); `iteration` records when it was snapshotted.
    pub fn new(
        disc: Discriminator,
        d_expert: f32,
        d_learner: f32,
        iteration: u32,
    ) -> Result<Self, RewardError> {
        disc.validate()?;
        for (what, v) in [("D_expert", d_expert), ("D_learner", d_learner)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(RewardError::Config(format!(
                    "member {iteration}: {what} = {v} is not a probability"
                )));
            }
        }
        Ok(Self {
            disc,
            d_expert,
            d_learner,
            iteration,
            anchors: None,
        })
    }

    /// The member with the full set of mean outputs of its snapshot; their
    /// probabilities on expert data and on the batch must be `D_expert_i` and
    /// `D_learner_i`.
    pub fn with_anchors(mut self, anchors: Anchors) -> Result<Self, RewardError> {
        let what = format!("member {}", self.iteration);
        anchors.validate(&what)?;
        if anchors.expert.prob != self.d_expert || anchors.batch.prob != self.d_learner {
            return Err(RewardError::Config(format!(
                "{what}: anchors {anchors:?} disagree with D_expert {} / D_learner {}",
                self.d_expert, self.d_learner
            )));
        }
        self.anchors = Some(anchors);
        Ok(self)
    }

    /// All mean outputs of its snapshot, if measured.
    pub fn anchors(&self) -> Option<&Anchors> {
        self.anchors.as_ref()
    }

    /// `(learner, expert)` anchors of Eq. 9 in `space` on `learner` data; `None` when
    /// the snapshot did not measure them.
    pub fn anchor_pair(&self, space: NormSpace, learner: LearnerData) -> Option<(f32, f32)> {
        match (space, learner, &self.anchors) {
            (NormSpace::Probability, LearnerData::Batch, _) => {
                Some((self.d_learner, self.d_expert))
            }
            (_, _, Some(a)) => Some(a.pick(space, learner)),
            (_, _, None) => None,
        }
    }

    /// Snapshots `disc` at `iteration`: `D_expert_i` is its mean output on the expert
    /// rows (`[n_e, obs_dim]` normalized, `[n_e, act_dim]`), `D_learner_i` on the
    /// learner data of this iteration (`[n_l, ·]`).
    pub fn snapshot(
        disc: &Discriminator,
        expert_obs: &[f32],
        expert_act: &[f32],
        learner_obs: &[f32],
        learner_act: &[f32],
        iteration: u32,
        cache: &mut DiscriminatorCache,
    ) -> Result<Self, RewardError> {
        let rows = |obs: &[f32]| obs.len() / disc.obs_dim().max(1);
        let d_expert = disc.mean_probability(expert_obs, expert_act, rows(expert_obs), cache)?;
        let d_learner =
            disc.mean_probability(learner_obs, learner_act, rows(learner_obs), cache)?;
        Self::new(disc.clone(), d_expert, d_learner, iteration)
    }

    /// The frozen discriminator.
    pub fn discriminator(&self) -> &Discriminator {
        &self.disc
    }

    /// `D_expert_i`: mean output on expert data.
    pub fn d_expert(&self) -> f32 {
        self.d_expert
    }

    /// `D_learner_i`: mean output on the learner data of its snapshot iteration.
    pub fn d_learner(&self) -> f32 {
        self.d_learner
    }

    /// Iteration at which it was snapshotted.
    pub fn iteration(&self) -> u32 {
        self.iteration
    }

    /// Whether Eq. 9 is undefined for it (see [`DEGENERATE_GAP`]).
    pub fn is_degenerate(&self) -> bool {
        (self.d_expert - self.d_learner).abs() < DEGENERATE_GAP
    }
}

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

/// A frozen reward `r(s, a)`: members, observation normalizer, task, dims, provenance.
///
/// A single discriminator is an ensemble of one. Saved and loaded through
/// `darl_protocol::codec` as [`FileKind::Ensemble`].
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

/// [`FrozenDiscriminator`]s derived from an ensemble's members (which never change
/// once the ensemble exists): equal whenever the members are, so not compared.
#[derive(Debug, Clone, Default)]
struct Frozen(OnceLock<Vec<FrozenDiscriminator>>);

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

/// Per-member constants of Eq. 8–9 in the form's space, hoisted out of the row loop.
struct Norm {
    /// `D_learner_i`.
    lo: f32,
    /// `1 / (D_expert_i − D_learner_i)`, or `None` for a degenerate member.
    inv_gap: Option<f32>,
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
    /// [`RewardForm::Normalized`], `D_i` for [`RewardForm::MeanProbability`], the logit
    /// for [`RewardForm::MeanLogit`].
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
    /// outputs observed during training". The first author's later code (REFERENCE §4)
    /// clamps logits to [learner_i, expert_i], maps them to [−R/2, R/2] and applies a
    /// sigmoid before the clip; that is a different function (a mean of sigmoids of
    /// rescaled logits is not an affine map of the probabilities). It is available as
    /// [`NormSpace::Logit`]: Eq. 9 on logits with the members' mean logits as anchors,
    /// Eq. 8 onto `[L^min, L^max]` (the extreme mean logits), then `σ` and Eq. 10.
    /// [`LearnerData`] picks whether `D_learner_i` is the mean over the member's own
    /// batch (the default) or over a sample of the whole memory buffer `R`.
    ///
    /// # Degenerate members
    ///
    /// When `|D_expert_i − D_learner_i| <` [`DEGENERATE_GAP`] Eq. 9 is 0/0 (or x/0): the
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

    /// Writes the ensemble to `path` (atomically: a temporary file, then a rename).
    pub fn save(&self, path: &Path) -> Result<(), RewardError> {
        write_file(path, FileKind::Ensemble, self)?;
        Ok(())
    }

    /// Reads an ensemble file and checks its contents.
    pub fn load(path: &Path) -> Result<Self, RewardError> {
        let e: Self = read_file(path, FileKind::Ensemble)?;
        e.validate().map_err(|err| RewardError::Invalid {
            path: path.into(),
            why: match err {
                RewardError::Config(why) => why,
                other => other.to_string(),
            },
        })?;
        Ok(e)
    }

    /// [`Ensemble::load`], refusing an ensemble of another task or other dims.
    pub fn load_for(
        path: &Path,
        task: &str,
        obs_dim: usize,
        act_dim: usize,
    ) -> Result<Self, RewardError> {
        let e = Self::load(path)?;
        if e.task != task {
            return Err(RewardError::WrongTask {
                path: path.into(),
                found: e.task,
                expected: task.into(),
            });
        }
        if e.obs_dim != obs_dim || e.act_dim != act_dim {
            return Err(RewardError::WrongDims {
                path: path.into(),
                task: e.task,
                found_obs: e.obs_dim,
                found_act: e.act_dim,
                expected_obs: obs_dim,
                expected_act: act_dim,
            });
        }
        Ok(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::training_reward;
    use crate::{Anchors, MeanOutput};
    use darl_protocol::CodecError;
    use std::path::PathBuf;

    /// A plain member with `logit = w · s_0 + b` on 1-wide states and actions.
    fn linear_member(w: f32, b: f32, d_expert: f32, d_learner: f32, it: u32) -> Member {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut d =
            Discriminator::new(1, 1, &DiscriminatorConfig::plain(&[]), &mut rng).expect("ok");
        // Head layout: W [2, 1] (state weight, action weight), then the bias.
        d.set_params_flat(&[w, 0.0, b]).expect("3 params");
        Member::new(d, d_expert, d_learner, it).expect("valid")
    }

    fn unit_norm() -> RunningNorm {
        RunningNorm::from_stats(vec![0.0], vec![1.0], 1.0)
    }

    fn hand_ensemble(c: f32) -> Ensemble {
        let l3 = 3f32.ln();
        let members = vec![
            linear_member(1.0, 0.0, 0.75, 0.25, 0),
            linear_member(1.0, -l3, 0.5, 0.1, 1),
            // Degenerate: D_expert = D_learner.
            linear_member(1.0, 0.0, 0.6, 0.6, 2),
        ];
        Ensemble::new(
            "toy",
            "darl",
            unit_norm(),
            members,
            RewardForm::Normalized {
                c,
                space: NormSpace::Probability,
                learner: LearnerData::Batch,
            },
        )
        .expect("valid")
    }

    /// Two linear members with every anchor measured (means given by hand).
    fn anchored_ensemble(form: RewardForm) -> Result<Ensemble, RewardError> {
        let mo = |prob, logit| MeanOutput { prob, logit };
        let members = vec![
            linear_member(1.0, 0.0, 0.75, 0.25, 0).with_anchors(Anchors {
                expert: mo(0.75, 2.0),
                batch: mo(0.25, -2.0),
                buffer: mo(0.1, -3.0),
            })?,
            linear_member(1.0, -(3f32.ln()), 0.5, 0.1, 1).with_anchors(Anchors {
                expert: mo(0.5, 1.0),
                batch: mo(0.1, -3.0),
                buffer: mo(0.05, -4.0),
            })?,
        ];
        Ensemble::new("toy", "darl", unit_norm(), members, form)
    }

    #[test]
    fn logit_space_and_buffer_anchors_match_hand_computed_eq_8_to_11() {
        let obs = [0.0, -2.0];
        let act = [0.0, 0.0];
        let check = |form: RewardForm, floor: f32, want_pm: [[f32; 2]; 2], want: [f32; 2]| {
            let e = anchored_ensemble(form).expect("valid");
            assert!((e.floor().expect("normalized") - floor).abs() < 1e-7);
            let (mut r, mut pm) = ([0.0; 2], [0.0; 4]);
            e.evaluate(
                &obs,
                &act,
                &mut r,
                Some(&mut pm),
                &mut EnsembleScratch::default(),
            )
            .expect("shapes");
            for (row, w) in pm.chunks(2).zip(&want_pm) {
                for (g, w) in row.iter().zip(w) {
                    assert!((g - w).abs() < 1e-6, "{form}: {pm:?} vs {want_pm:?}");
                }
            }
            for (g, w) in r.iter().zip(&want) {
                assert!((g - w).abs() < 1e-5, "{form}: {r:?} vs {want:?}");
            }
        };
        // Logit space: anchors (−2, 2) and (−3, 1), L^min −3, L^max 2. Row s = 0:
        // logits (0, −ln 3) → D̃ (0.5, 0.475) → σ(−0.5), σ(−0.623). Row s = −2: both
        // below their learner anchor → the floor σ(−3).
        let floor_logit = 0.047_425_87;
        check(
            RewardForm::normalized(NormSpace::Logit, LearnerData::Batch),
            floor_logit,
            [[0.377_540_67, 0.349_039_16], [floor_logit, floor_logit]],
            [0.451_440_85, 0.048_587_35],
        );
        // Probability space on buffer anchors (0.1, 0.75) and (0.05, 0.5): D^min 0.05.
        // Row s = 0: D (0.5, 0.25) → (0.480769, 0.361111). Row s = −2: D (0.1192,
        // 0.0432) → (0.070680, floor 0.05).
        check(
            RewardForm::normalized(NormSpace::Probability, LearnerData::Buffer),
            0.05,
            [[0.480_769_23, 0.361_111_1], [0.070_680_07, 0.05]],
            [0.546_349_5, 0.062_237_21],
        );
        // The paper's form reads the plain D_learner_i and ignores the anchors.
        let paper = anchored_ensemble(RewardForm::darl()).expect("valid");
        assert_eq!(
            (paper.d_min(), paper.d_max(), paper.floor()),
            (0.1, 0.75, Some(0.1))
        );
    }

    #[test]
    fn a_form_needing_anchors_is_refused_without_them_and_reform_keeps_members() {
        let logit = RewardForm::normalized(NormSpace::Logit, LearnerData::Batch);
        let err = Ensemble::new(
            "toy",
            "darl",
            unit_norm(),
            vec![linear_member(1.0, 0.0, 0.75, 0.25, 0)],
            logit,
        )
        .expect_err("no anchors");
        assert!(err.to_string().contains("no logit-space anchors"), "{err}");
        let e = anchored_ensemble(RewardForm::darl()).expect("valid");
        let r = e.with_form(logit).expect("anchors there");
        assert_eq!((r.members(), r.form()), (e.members(), logit));
        assert!(r.provenance().last().expect("line").contains("logit space"));
        // Anchors that contradict D_expert / D_learner are refused.
        let bad = linear_member(1.0, 0.0, 0.75, 0.25, 0).with_anchors(Anchors {
            expert: MeanOutput {
                prob: 0.7,
                logit: 1.0,
            },
            batch: MeanOutput {
                prob: 0.25,
                logit: -1.0,
            },
            buffer: MeanOutput {
                prob: 0.2,
                logit: -1.5,
            },
        });
        assert!(bad.is_err());
    }

    #[test]
    fn reward_matches_hand_computed_eq_8_to_11() {
        let e = hand_ensemble(0.5);
        assert_eq!((e.d_min(), e.d_max()), (0.1, 0.75));
        let l3 = 3f32.ln();
        // s_0 = −ln 3, 0, ln 3, ln 9; the action is ignored by these members.
        let obs = [-l3, 0.0, l3, 9f32.ln()];
        let act = [0.3, -0.7, 0.1, 0.9];
        let mut r = [0.0; 4];
        let mut pm = [0.0; 12];
        e.evaluate(
            &obs,
            &act,
            &mut r,
            Some(&mut pm),
            &mut EnsembleScratch::default(),
        )
        .expect("shapes");
        // D^min = 0.1, D^max = 0.75, span 0.65; the degenerate member sits at
        // D̃ = 0.5 → 0.1 + 0.325 = 0.425.
        // Row 0: D = (0.25, 0.1, ·) → D̃ = (0, 0, ½) → (0.1, 0.1, 0.425), mean 0.208333.
        // Row 1: D = (0.5, 0.25, ·) → D̃ = (½, 0.375, ½) → (0.425, 0.34375, 0.425).
        // Row 2: D = (0.75, 0.5, ·) → D̃ = (1, 1, ½) → (0.75, 0.75, 0.425) → clip c:
        //        (0.5, 0.5, 0.425), mean 0.475. Row 3: D = (0.9, 0.75) clips to D̃ = 1 too.
        let want_pm = [
            [0.1, 0.1, 0.425],
            [0.425, 0.34375, 0.425],
            [0.5, 0.5, 0.425],
            [0.5, 0.5, 0.425],
        ];
        for (row, want) in pm.chunks(3).zip(&want_pm) {
            for (g, w) in row.iter().zip(want) {
                assert!((g - w).abs() < 1e-6, "{row:?} vs {want:?}");
            }
        }
        // −ln(1 − 0.208333), −ln(1 − 0.397917), −ln(1 − 0.475).
        let want = [0.233_614_85, 0.507_359_4, 0.644_357, 0.644_357];
        for (g, w) in r.iter().zip(&want) {
            assert!((g - w).abs() < 1e-5, "{r:?} vs {want:?}");
        }
        // Without the clip (c = 1) row 2 averages (0.75, 0.75, 0.425) = 0.641667.
        let mut r1 = [0.0; 4];
        hand_ensemble(1.0)
            .rewards(&obs, &act, &mut r1)
            .expect("shapes");
        assert!((r1[2] - 1.026_291_6).abs() < 1e-5, "{r1:?}");
        assert!((r1[0] - r[0]).abs() < 1e-6, "rows under c are unchanged");
    }

    #[test]
    fn degenerate_members_give_finite_constant_rewards() {
        let only = Ensemble::new(
            "toy",
            "darl",
            unit_norm(),
            vec![linear_member(3.0, 0.5, 0.6, 0.6, 0)],
            RewardForm::darl(),
        )
        .expect("valid");
        assert!(only.members()[0].is_degenerate());
        let obs = [-100.0, -1.0, 0.0, 2.0, 100.0];
        let mut r = [0.0; 5];
        only.rewards(&obs, &[0.0; 5], &mut r).expect("shapes");
        // D^min = D^max = 0.6 → D^norm = 0.6 → clipped to 0.5 → ln 2 everywhere.
        for v in r {
            assert!((v - 2f32.ln()).abs() < 1e-6, "{r:?}");
        }
        let mut gap = linear_member(3.0, 0.5, 0.6, 0.6 - 0.5 * DEGENERATE_GAP, 0);
        gap.d_learner = 0.6 - 0.5 * DEGENERATE_GAP;
        assert!(gap.is_degenerate(), "below the gap counts as degenerate");
    }

    #[test]
    fn mean_probability_and_logit_forms() {
        let one = |form| {
            Ensemble::new(
                "toy",
                "gail",
                unit_norm(),
                vec![linear_member(10.0, 0.0, 0.7, 0.3, 0)],
                form,
            )
            .expect("valid")
        };
        // Logits 10 · s_0 = −30, 0, ln 3, 50 (the normalizer clips states at ±10).
        let obs = [-3.0, 0.0, 0.1 * 3f32.ln(), 5.0];
        let mut r = [0.0; 4];
        one(RewardForm::MeanProbability)
            .rewards(&obs, &[0.0; 4], &mut r)
            .expect("ok");
        // A single member gives GAIL's −log(1 − D) = softplus(logit), finite at D ≈ 1.
        for (g, &s) in r.iter().zip(&obs) {
            let want = training_reward(10.0 * s);
            assert!((g - want).abs() < 1e-5 * (1.0 + want), "{r:?}");
        }
        assert!((r[3] - 50.0).abs() < 1e-3 && r[0] < 1e-12);
        one(RewardForm::MeanLogit)
            .rewards(&obs, &[0.0; 4], &mut r)
            .expect("ok");
        for (g, &s) in r.iter().zip(&obs) {
            assert!((g - 10.0 * s).abs() < 1e-5, "{r:?}");
        }
    }

    #[test]
    fn tiled_batches_match_row_by_row_evaluation() {
        let e = Ensemble::synth("hopper", 11, 3, 3, 9).expect("valid");
        let n = 2 * TILE_ROWS + 37;
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let obs: Vec<f32> = (0..n * 11).map(|_| rng.random_range(-2.0..2.0)).collect();
        let act: Vec<f32> = (0..n * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut all = vec![0.0; n];
        let mut s = EnsembleScratch::default();
        e.rewards_with(&obs, &act, &mut all, &mut s)
            .expect("shapes");
        let mut probs = vec![0.0; n * 3];
        e.member_probabilities(&obs, &act, &mut probs, &mut s)
            .expect("shapes");
        for i in (0..n).step_by(41) {
            let mut one = [0.0];
            e.rewards_with(
                &obs[i * 11..(i + 1) * 11],
                &act[i * 3..(i + 1) * 3],
                &mut one,
                &mut s,
            )
            .expect("shapes");
            assert!(
                (one[0] - all[i]).abs() < 1e-5,
                "row {i}: {} vs {}",
                one[0],
                all[i]
            );
        }
        assert!(
            all.iter()
                .all(|r| r.is_finite() && *r >= 0.0 && *r <= 2f32.ln() + 1e-6)
        );
        assert!(probs.iter().all(|p| (0.0..=1.0).contains(p)));
        assert!(
            e.rewards(&obs[..10], &act[..3], &mut [0.0]).is_err(),
            "short obs refused"
        );
    }

    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!(
            "darl-reward-{}-{name}.ensemble",
            std::process::id()
        ))
    }

    #[test]
    fn save_load_round_trip_is_bit_identical_and_bad_files_are_refused() {
        let e = Ensemble::synth("hopper", 11, 3, 4, 3).expect("valid");
        let path = temp("roundtrip");
        e.save(&path).expect("write");
        let back = Ensemble::load_for(&path, "hopper", 11, 3).expect("same task");
        assert_eq!(back, e);
        let n = 300;
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let obs: Vec<f32> = (0..n * 11).map(|_| rng.random_range(-3.0..3.0)).collect();
        let act: Vec<f32> = (0..n * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        e.rewards(&obs, &act, &mut a).expect("ok");
        back.rewards(&obs, &act, &mut b).expect("ok");
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
        assert_eq!(back.summary().members, 4);
        assert_eq!(back.summary().iterations, vec![0, 1, 2, 3]);

        let err = Ensemble::load_for(&path, "walker2d", 11, 3).expect_err("other task");
        assert!(matches!(err, RewardError::WrongTask { .. }), "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains("'hopper'") && msg.contains("'walker2d'"),
            "{msg}"
        );
        let err = Ensemble::load_for(&path, "hopper", 17, 6).expect_err("other dims");
        assert!(
            matches!(err, RewardError::WrongDims { found_obs: 11, .. }),
            "{err}"
        );

        let bytes = std::fs::read(&path).expect("read");
        let cut = temp("truncated");
        std::fs::write(&cut, &bytes[..bytes.len() - 17]).expect("write");
        let err = Ensemble::load(&cut).expect_err("truncated");
        assert!(
            matches!(err, RewardError::Codec(CodecError::Checksum { .. })),
            "{err}"
        );
        std::fs::write(&cut, &bytes[..10]).expect("write");
        assert!(matches!(
            Ensemble::load(&cut),
            Err(RewardError::Codec(CodecError::BadHeader { .. }))
        ));

        // A well-formed file whose contents disagree (member dims ≠ ensemble dims).
        let mut forged = e.clone();
        forged.act_dim = 4;
        write_file(&cut, FileKind::Ensemble, &forged).expect("write");
        let err = Ensemble::load(&cut).expect_err("inconsistent");
        assert!(matches!(err, RewardError::Invalid { .. }), "{err}");
        let mut forged = e.clone();
        forged.members.clear();
        write_file(&cut, FileKind::Ensemble, &forged).expect("write");
        assert!(matches!(
            Ensemble::load(&cut),
            Err(RewardError::Invalid { .. })
        ));
        for p in [&path, &cut] {
            std::fs::remove_file(p).expect("cleanup");
        }
    }

    #[test]
    fn construction_refuses_bad_members() {
        let m = linear_member(1.0, 0.0, 0.7, 0.3, 0);
        assert!(Ensemble::new("toy", "darl", unit_norm(), vec![], RewardForm::darl()).is_err());
        assert!(
            Ensemble::new(
                "toy",
                "darl",
                RunningNorm::new(2),
                vec![m.clone()],
                RewardForm::darl()
            )
            .is_err()
        );
        assert!(
            Ensemble::new(
                "toy",
                "darl",
                unit_norm(),
                vec![m.clone()],
                RewardForm::Normalized {
                    c: 0.0,
                    space: NormSpace::Probability,
                    learner: LearnerData::Batch,
                }
            )
            .is_err()
        );
        assert!(Member::new(m.disc.clone(), 1.5, 0.2, 0).is_err());
        assert!(Member::new(m.disc.clone(), f32::NAN, 0.2, 0).is_err());
        assert!(Ensemble::synth("toy", 0, 3, 2, 0).is_err());
    }

    #[test]
    fn member_columns_equal_the_row_major_logits_and_refuse_bad_calls() {
        let e = Ensemble::synth("hopper", 11, 3, 4, 3).expect("synth");
        let n = 1030; // two tiles
        let obs: Vec<f32> = (0..n * 11).map(|i| (i as f32 * 0.37).sin() * 3.0).collect();
        let act: Vec<f32> = (0..n * 3).map(|i| (i as f32 * 0.11).cos() * 1.5).collect();
        let mut sc = EnsembleScratch::default();
        let mut rows = vec![0.0; n * 4];
        e.member_logits(&obs, &act, 0..4, &mut rows, &mut sc)
            .expect("logits");
        let mut inputs = MemberInputs::default();
        e.prepare(&obs, &act, &mut inputs).expect("prepare");
        assert_eq!(inputs.rows(), n);
        let mut col = vec![0.0; n];
        for j in 0..4 {
            e.member_logit_column(j, &inputs, &mut col, &mut sc, Some(0))
                .expect("column");
            let want: Vec<f32> = rows.chunks_exact(4).map(|r| r[j]).collect();
            assert_eq!(col, want, "member {j}");
        }
        assert!(
            e.member_logit_column(4, &inputs, &mut col, &mut sc, None)
                .is_err()
        );
        assert!(
            e.member_logit_column(0, &inputs, &mut col, &mut sc, Some(4))
                .is_err()
        );
        assert!(
            e.member_logit_column(0, &inputs, &mut col[1..], &mut sc, None)
                .is_err()
        );
        let other = Ensemble::synth("walker2d", 17, 6, 1, 3).expect("synth");
        let mut wrong = MemberInputs::default();
        other
            .prepare(&vec![0.0; 10 * 17], &[0.0; 60], &mut wrong)
            .expect("prepare");
        assert!(
            e.member_logit_column(0, &wrong, &mut col[..10], &mut sc, None)
                .is_err()
        );
        assert!(e.prepare(&obs[1..], &act, &mut inputs).is_err());
    }

    #[test]
    fn flops_per_pair_counts_every_layer_of_every_member() {
        // Hopper DARL member: E_s 11-128-128-32, E_a 3-128-128-8, D 40-128-128-1.
        let macs = (11 * 128 + 128 * 128 + 128 * 32)
            + (3 * 128 + 128 * 128 + 128 * 8)
            + (40 * 128 + 128 * 128 + 128);
        let e = Ensemble::synth("hopper", 11, 3, 3, 1).expect("synth");
        assert_eq!(e.flops_per_pair(), 3 * 2 * macs);
    }
}
