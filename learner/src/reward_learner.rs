//! Reward learning inside the PPO loop: Algorithm 2 of the paper for DARL, and the
//! GAIL family on the same machinery (same data path, update, snapshot and export).
//!
//! Per PPO round (one batch `B^π`, one policy update):
//! 1. [`RewardLearner::relabel`]: the PPO reward of every sample becomes
//!    `r̂ = −log(1 − D(E(s, a)))` under the current discriminator;
//! 2. PPO updates the policy (the caller);
//! 3. [`RewardLearner::after_round`]: `B^π` goes into the memory buffer `R`; after
//!    every `g_steps` rounds (one iteration `t` of Algorithm 2) come `d_steps`
//!    discriminator updates on `B^π ∪ B^E` (Eq. 7: GAIL loss + η · vCLUB), then
//!    `transition_steps` maximum-likelihood steps of `q(s'|z)` on `R` and `B^E`, then,
//!    when `(t − 1) mod H = 0`, a snapshot of the discriminator into the ensemble.
//!
//! Space: the discriminator, the encoders and `q` see observations normalized by
//! statistics of the expert demonstrations, fixed for the whole run (a running
//! normalizer would feed old ensemble members inputs they never saw), and actions
//! clipped to [-1, 1] as the env executes them (the policy's raw Gaussian samples
//! exceed the bounds, the expert's never do: unclipped, D could tell them apart by
//! magnitude alone). `q` predicts the normalized next state.

use crate::absorbing;
use crate::agent::Agent;
use crate::algo::Algo;
use crate::batch::Batch;
use crate::error::LearnerError;
use crate::expert::Demos;
use crate::memory::Memory;
use crate::reward_config::{DiscData, RewardConfig};
use crate::reward_model::{Model, ModelCache, Rows};
use crate::rollout::Rollout;
use darl_nn::RunningNorm;
use darl_reward::{
    Anchors, DiscriminatorOptimizer, Ensemble, MeanOutput, Member, TransitionCache,
    TransitionConfig, TransitionNet,
};
use darl_sim::Task;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// One iteration's reward-learning statistics (a field of the learner's metrics).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RewardStats {
    /// Iteration `t` of Algorithm 2 just completed.
    pub iteration: u32,
    /// GAIL loss of the last discriminator minibatch.
    pub bce: f32,
    /// vCLUB estimate of the last minibatch (0 without MI loss).
    pub mi: f32,
    /// Accuracy on expert rows of the last minibatch.
    pub acc_expert: f32,
    /// Accuracy on learner rows of the last minibatch.
    pub acc_learner: f32,
    /// Mean D on the expert rows after the update (all of `B^E`).
    pub d_expert: f32,
    /// Mean D on this iteration's `B^π` after the update.
    pub d_learner: f32,
    /// Mean D on a sample of the memory buffer `R` after the update (NaN when no
    /// snapshot was taken).
    pub d_learner_buffer: f32,
    /// `‖s' − μ(z)‖² / dim` of the last transition step (NaN without one).
    pub transition_mse: f32,
    /// Ensemble members so far.
    pub members: usize,
    /// Transitions in the memory buffer.
    pub memory: usize,
    /// Gradient penalty of the last minibatch (0 without one).
    pub gp: f32,
}

/// Scratch buffers (not part of a checkpoint).
#[derive(Debug, Default, Clone)]
struct Scratch {
    model: ModelCache,
    q_cache: TransitionCache,
    /// This round's `B^π` as the discriminator sees it (GAIL-DAC: its absorbing rows
    /// after the `n_real` real ones).
    learner: Batch,
    /// Real (non-absorbing) rows of `learner`.
    n_real: usize,
    /// `log π` of the expert rows under the current policy (AIRL).
    e_logp: Vec<f32>,
    /// One discriminator update's rows: learner rows, then as many expert rows.
    train: Batch,
    is_expert: Vec<bool>,
    /// `train`'s rows, shuffled.
    rows: Vec<u32>,
    /// One minibatch of `train`.
    mb: Batch,
    mb_is_expert: Vec<bool>,
    pi_cache: darl_nn::MlpCache,
    pi_norm: Vec<f32>,
    rewards: Vec<f32>,
}

/// The reward learner of one run: discriminator (with encoders for DARL), optimizer,
/// transition net, memory buffer, ensemble so far, expert data.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RewardLearner {
    config: RewardConfig,
    task: String,
    obs_dim: usize,
    act_dim: usize,
    /// Observation width as the discriminator sees it: `obs_dim`, plus one absorbing
    /// flag for GAIL-DAC.
    d_obs_dim: usize,
    /// Expert rows that are real transitions (GAIL-DAC appends absorbing rows after them).
    n_expert: usize,
    /// Fixed normalizer (expert statistics).
    norm: RunningNorm,
    /// `B^E`, normalized, actions clipped.
    expert_obs: Vec<f32>,
    expert_act: Vec<f32>,
    expert_next: Vec<f32>,
    /// Terminal flags of the expert rows (absorbing rows count as terminal).
    expert_done: Vec<bool>,
    /// Raw observations and actions of the real expert rows, for `log π` (AIRL).
    expert_raw_obs: Vec<f32>,
    expert_raw_act: Vec<f32>,
    model: Model,
    opt: DiscriminatorOptimizer,
    q: Option<TransitionNet>,
    members: Vec<Member>,
    memory: Memory,
    rng: ChaCha8Rng,
    iteration: u32,
    rounds: u32,
    #[serde(skip)]
    s: Scratch,
}

/// Discount of PPO (and of AIRL's shaping and DAC's absorbing value).
const GAMMA: f32 = 0.99;

/// Most rows of `R` behind a snapshot's buffer anchor (a batch's worth).
const BUFFER_SAMPLE: usize = 10_000;

/// `log π(a|s)` of raw `obs` (`[n, od]`) and `act` (`[n, ad]`) under `agent`.
fn log_pi(
    agent: &Agent,
    obs: &[f32],
    act: &[f32],
    out: &mut Vec<f32>,
    norm: &mut Vec<f32>,
    cache: &mut darl_nn::MlpCache,
) {
    let ad = agent.policy.act_dim();
    let n = act.len() / ad;
    norm.resize(obs.len(), 0.0);
    agent.obs_norm.normalize(obs, norm);
    let mean = agent.policy.mean(norm, n, cache);
    out.clear();
    out.extend(
        mean.chunks_exact(ad)
            .zip(act.chunks_exact(ad))
            .map(|(m, a)| agent.policy.log_prob(m, a)),
    );
}

/// Every expert row (absorbing rows included) as the model reads it, with `log_pi`
/// (AIRL's `log π` of the expert rows, filled by `after_round`) sized to match.
fn expert_rows<'a>(
    (obs, act, next): (&'a [f32], &'a [f32], &'a [f32]),
    done: &'a [bool],
    log_pi: &'a mut Vec<f32>,
) -> Rows<'a> {
    log_pi.resize(done.len(), 0.0);
    Rows {
        obs,
        act,
        next,
        done,
        log_pi,
    }
}

/// Appends `n` rows of `src` drawn uniformly with replacement to `out` (the expert
/// rows of a discriminator update or of a transition step; absorbing rows included).
fn sample_rows(
    rng: &mut ChaCha8Rng,
    src: Rows<'_>,
    n: usize,
    out: &mut Batch,
    d_obs_dim: usize,
    act_dim: usize,
) {
    let n_src = src.done.len();
    for _ in 0..n {
        let i = rand::Rng::random_range(rng, 0..n_src);
        out.push_row(src, i, d_obs_dim, act_dim);
    }
}

impl RewardLearner {
    /// A fresh learner for `task` from its expert demonstrations.
    pub fn new(
        config: RewardConfig,
        task: Task,
        demos: &Demos,
        seed: u64,
    ) -> Result<Self, LearnerError> {
        config.validate()?;
        let (od, ad) = (task.obs_dim(), task.act_dim());
        if demos.task != task.name() || demos.obs_dim != od || demos.act_dim != ad {
            return Err(LearnerError::Mismatch(format!(
                "demos of {} ({} obs, {} actions) cannot teach {task} ({od} obs, {ad} actions)",
                demos.task, demos.obs_dim, demos.act_dim
            )));
        }
        if demos.len() < 2 {
            return Err(LearnerError::Mismatch(
                "demos hold fewer than 2 transitions".into(),
            ));
        }
        let mut norm = RunningNorm::new(od);
        norm.update(&demos.obs);
        let absorbing = config.algo == Algo::GailDac;
        let d_obs_dim = od + usize::from(absorbing);
        let mut expert = Batch::default();
        let no_log_pi = vec![0.0; demos.len()];
        expert.push_normalized(
            &norm,
            &demos.obs,
            &demos.acts,
            &demos.next_obs,
            &demos.terminated,
            &no_log_pi,
            absorbing,
        );
        let n_expert = demos.len();
        if absorbing {
            absorbing::push_rows(&mut expert, &demos.terminated, od, ad);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_D15C);
        let model = Model::new(config.algo, d_obs_dim, ad, GAMMA, &mut rng)?;
        let opt = model.optimizer(config.disc_lr);
        let q = match (config.eta > 0.0, model.encoders()) {
            (true, Some(d)) => Some(TransitionNet::new(
                d.z_dim(),
                od,
                &TransitionConfig::paper(),
                &mut rng,
            )?),
            (true, None) => {
                return Err(LearnerError::Mismatch(
                    "η > 0 needs a model with encoders (darl)".into(),
                ));
            }
            (false, _) => None,
        };
        Ok(Self {
            memory: Memory::new(d_obs_dim, ad, config.memory_capacity),
            config,
            task: task.name().into(),
            obs_dim: od,
            act_dim: ad,
            d_obs_dim,
            n_expert,
            norm,
            expert_obs: expert.obs,
            expert_act: expert.act,
            expert_next: expert.next,
            expert_done: expert.done,
            expert_raw_obs: demos.obs.clone(),
            expert_raw_act: demos.acts.clone(),
            model,
            opt,
            q,
            members: Vec::new(),
            rng,
            iteration: 0,
            rounds: 0,
            s: Scratch::default(),
        })
    }

    /// Checks a learner read from a checkpoint before it is used for `task`: its
    /// configuration, widths, normalizer and expert rows, its discriminator and
    /// optimizer against the ones this build makes (an older build's architecture
    /// is refused), the transition net, the members and the memory buffer; an error
    /// names what does not fit instead of a panic in the first update.
    pub fn check(&self, task: Task) -> Result<(), LearnerError> {
        let bad = |why: String| Err(LearnerError::Mismatch(format!("reward learner: {why}")));
        self.config.validate()?;
        let (od, ad) = (task.obs_dim(), task.act_dim());
        let d_od = od + usize::from(self.config.algo == Algo::GailDac);
        if self.task != task.name()
            || (self.obs_dim, self.act_dim, self.d_obs_dim) != (od, ad, d_od)
        {
            return bad(format!(
                "made for {} ({} / {} / {} wide), not {task} ({od} / {ad} / {d_od})",
                self.task, self.obs_dim, self.act_dim, self.d_obs_dim
            ));
        }
        self.norm.check(od)?;
        let rows = self.expert_done.len();
        if rows < 2
            || self.n_expert > rows
            || self.expert_obs.len() != rows * d_od
            || self.expert_next.len() != rows * d_od
            || self.expert_act.len() != rows * ad
            || self.expert_raw_obs.len() != self.n_expert * od
            || self.expert_raw_act.len() != self.n_expert * ad
        {
            return bad(format!(
                "expert rows: {rows} flags, {} real, {} obs, {} next, {} act, {} raw obs, {} raw act values",
                self.n_expert,
                self.expert_obs.len(),
                self.expert_next.len(),
                self.expert_act.len(),
                self.expert_raw_obs.len(),
                self.expert_raw_act.len()
            ));
        }
        // Built with a fixed seed: only its shapes are compared.
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let fresh = Model::new(self.config.algo, d_od, ad, GAMMA, &mut rng)?;
        self.model.check_like(&fresh, self.config.disc_lr)?;
        self.opt
            .validate(fresh.optimizer(self.config.disc_lr).sizes())?;
        match (&self.q, self.model.encoders(), self.config.eta > 0.0) {
            (Some(q), Some(d), true) => q.validate(d.z_dim(), od)?,
            (None, _, false) => {}
            (q, _, eta) => {
                return bad(format!(
                    "transition net {} with η {} (want one exactly when η > 0 and the \
                     model has encoders)",
                    if q.is_some() { "present" } else { "absent" },
                    if eta { "> 0" } else { "= 0" }
                ));
            }
        }
        for m in &self.members {
            m.validate()?;
        }
        if let Some(w) = self
            .members
            .first()
            .map(|m| (m.discriminator().obs_dim(), m.discriminator().act_dim()))
            && self
                .members
                .iter()
                .any(|m| (m.discriminator().obs_dim(), m.discriminator().act_dim()) != w)
        {
            return bad("members of different widths".into());
        }
        self.memory.check(d_od, ad)
    }

    /// Its configuration.
    pub fn config(&self) -> &RewardConfig {
        &self.config
    }

    /// Iterations of Algorithm 2 completed.
    pub fn iteration(&self) -> u32 {
        self.iteration
    }

    /// Converts `ro` into the discriminator's space (normalized, clipped); for
    /// GAIL-DAC every terminal transition adds one absorbing row after the `ro.len()`
    /// real ones.
    fn prepare(&mut self, ro: &Rollout) {
        let absorbing = self.config.algo == Algo::GailDac;
        let b = &mut self.s.learner;
        b.clear();
        b.push_normalized(
            &self.norm,
            &ro.obs,
            &ro.actions,
            &ro.next_obs,
            &ro.terminated,
            &ro.logp,
            absorbing,
        );
        if absorbing {
            absorbing::push_rows(b, &ro.terminated, self.obs_dim, self.act_dim);
        }
        self.s.n_real = ro.len();
    }

    /// Replaces the rewards of `ro` with `r̂ = −log(1 − D(E(s, a)))`; returns their mean.
    pub fn relabel(&mut self, ro: &mut Rollout) -> Result<f64, LearnerError> {
        self.prepare(ro);
        let n = ro.len();
        let rows = self.s.learner.len();
        self.s.rewards.resize(rows, 0.0);
        let s = &mut self.s;
        self.model
            .training_rewards(&s.learner.rows(), &mut s.rewards, &mut s.model)?;
        ro.rewards.copy_from_slice(&self.s.rewards[..n]);
        if self.config.algo == Algo::GailDac && rows > n {
            absorbing::add_value(&mut ro.rewards, &ro.terminated, self.s.rewards[n], GAMMA);
        }
        let rewards = &ro.rewards;
        Ok(rewards.iter().map(|&r| r as f64).sum::<f64>() / n.max(1) as f64)
    }

    /// Call after the PPO update on `ro` (the batch [`RewardLearner::relabel`] saw)
    /// with the updated `agent` (AIRL's discriminator contains its `log π`).
    /// Returns the iteration's statistics when this round completed one.
    pub fn after_round(
        &mut self,
        ro: &Rollout,
        agent: &Agent,
    ) -> Result<Option<RewardStats>, LearnerError> {
        if self.s.learner.len() < ro.len() {
            self.prepare(ro);
        }
        let b = &self.s.learner;
        self.memory.push(&b.obs, &b.act, &b.next);
        self.rounds += 1;
        if !(self.rounds as usize).is_multiple_of(self.config.g_steps) {
            return Ok(None);
        }
        self.iteration += 1;
        if self.model.needs_log_pi() {
            // log π of both classes under the current policy.
            let s = &mut self.s;
            log_pi(
                agent,
                &ro.obs,
                &ro.actions,
                &mut s.learner.log_pi,
                &mut s.pi_norm,
                &mut s.pi_cache,
            );
            log_pi(
                agent,
                &self.expert_raw_obs,
                &self.expert_raw_act,
                &mut s.e_logp,
                &mut s.pi_norm,
                &mut s.pi_cache,
            );
        }
        let mut stats = RewardStats {
            iteration: self.iteration,
            transition_mse: f32::NAN,
            d_learner_buffer: f32::NAN,
            ..Default::default()
        };
        for _ in 0..self.config.d_steps {
            self.discriminator_update(ro.len(), &mut stats)?;
        }
        if self.q.is_some() {
            for _ in 0..self.config.transition_steps {
                stats.transition_mse = self.transition_step()?;
            }
        }
        let (expert, batch) = self.mean_outputs()?;
        (stats.d_expert, stats.d_learner) = (expert.prob, batch.prob);
        if (self.config.algo.uses_ensemble() || self.config.keep_snapshots)
            && (self.iteration as usize - 1).is_multiple_of(self.config.backup_interval)
        {
            let buffer = self.buffer_mean_output()?;
            stats.d_learner_buffer = buffer.prob;
            let member = self
                .model
                .member(expert.prob, batch.prob, self.iteration)?
                .with_anchors(Anchors {
                    expert,
                    batch,
                    buffer,
                })?;
            self.members.push(member);
        }
        stats.members = self.members.len();
        stats.memory = self.memory.len();
        Ok(Some(stats))
    }

    /// Mean output on a uniform sample of the memory buffer `R` (as many rows as a
    /// batch, at most [`BUFFER_SAMPLE`]), drawn with a generator of its own so that
    /// measuring it changes nothing else in the run.
    fn buffer_mean_output(&mut self) -> Result<MeanOutput, LearnerError> {
        let (dod, ad) = (self.d_obs_dim, self.act_dim);
        let n = self.memory.len().min(BUFFER_SAMPLE);
        let mut rng = ChaCha8Rng::seed_from_u64(0xB0FF_E500 ^ u64::from(self.iteration));
        let mut b = Batch::default();
        self.memory
            .sample_into(n, &mut rng, &mut b.obs, &mut b.act, &mut b.next);
        b.pad_flags(ad);
        debug_assert_eq!(b.obs.len(), b.len() * dod);
        self.model.mean_output(&b.rows(), &mut self.s.model)
    }

    /// Mean output on the real expert rows and on the last batch's real rows.
    fn mean_outputs(&mut self) -> Result<(MeanOutput, MeanOutput), LearnerError> {
        let (dod, ad) = (self.d_obs_dim, self.act_dim);
        let (n, n_e) = (self.s.n_real, self.n_expert);
        self.s.e_logp.resize(self.expert_done.len(), 0.0);
        let s = &mut self.s;
        let expert = Rows {
            obs: &self.expert_obs[..n_e * dod],
            act: &self.expert_act[..n_e * ad],
            next: &self.expert_next[..n_e * dod],
            done: &self.expert_done[..n_e],
            log_pi: &s.e_logp[..n_e],
        };
        let d_e = self.model.mean_output(&expert, &mut s.model)?;
        let d_l = if n == 0 {
            MeanOutput {
                prob: 0.5,
                logit: 0.0,
            }
        } else {
            self.model
                .mean_output(&s.learner.head(n, dod, ad), &mut s.model)?
        };
        Ok((d_e, d_l))
    }

    /// One discriminator update: `n` learner rows (this batch, or drawn from `R` for
    /// the replay methods) and `n` expert rows drawn with replacement, shuffled and
    /// split into `disc_minibatches` RMSProp steps.
    fn discriminator_update(
        &mut self,
        n: usize,
        stats: &mut RewardStats,
    ) -> Result<(), LearnerError> {
        let (od, ad) = (self.d_obs_dim, self.act_dim);
        let s = &mut self.s;
        s.train.clear();
        s.is_expert.clear();
        if self.config.algo.uses_replay() {
            // The replay methods are GAIL variants: no done flags or log π needed.
            let t = &mut s.train;
            self.memory
                .sample_into(n, &mut self.rng, &mut t.obs, &mut t.act, &mut t.next);
            t.pad_flags(ad);
        } else if self.config.disc_data == DiscData::Iteration && self.config.g_steps > 1 {
            // Every batch of this iteration: the newest g_steps batches of R (their
            // done flags and log π matter to AIRL only, which this mode refuses).
            let t = &mut s.train;
            let rows = self.config.g_steps * s.learner.len();
            self.memory
                .newest_into(rows, &mut t.obs, &mut t.act, &mut t.next);
            t.pad_flags(ad);
        } else {
            s.train.extend(&s.learner);
        }
        let n_l = s.train.len();
        s.is_expert.resize(n_l, false);
        let expert = expert_rows(
            (&self.expert_obs, &self.expert_act, &self.expert_next),
            &self.expert_done,
            &mut s.e_logp,
        );
        sample_rows(&mut self.rng, expert, n_l, &mut s.train, od, ad);
        s.is_expert.resize(s.train.len(), true);
        let total = s.train.len();
        s.rows.clear();
        s.rows.extend(0..total as u32);
        s.rows.shuffle(&mut self.rng);
        let mb = total.div_ceil(self.config.disc_minibatches);
        let eta = self.config.eta;
        for chunk in s.rows.chunks(mb) {
            s.mb.clear();
            s.mb_is_expert.clear();
            for &r in chunk {
                s.mb.push_row(s.train.rows(), r as usize, od, ad);
                s.mb_is_expert.push(s.is_expert[r as usize]);
            }
            // A minibatch needs both classes for the GAIL loss; with shuffled halves
            // that fails only for absurdly small batches.
            if s.mb_is_expert.iter().all(|&e| e) || s.mb_is_expert.iter().all(|&e| !e) {
                continue;
            }
            let u = self.model.step(
                &mut self.opt,
                self.q.as_ref(),
                &s.mb.rows(),
                &s.mb_is_expert,
                eta,
                self.config.grad_penalty,
                &mut self.rng,
                &mut s.model,
            )?;
            stats.bce = u.bce;
            stats.gp = u.gp;
            stats.mi = u.mi;
            stats.acc_expert = u.acc_expert;
            stats.acc_learner = u.acc_learner;
        }
        Ok(())
    }

    /// One maximum-likelihood step of `q(s'|z)` on half `R`, half `B^E`, with `z` from
    /// the current encoders. Returns the step's transition loss.
    fn transition_step(&mut self) -> Result<f32, LearnerError> {
        let (od, ad) = (self.d_obs_dim, self.act_dim);
        let half = self.config.transition_batch / 2;
        let s = &mut self.s;
        let t = &mut s.train;
        t.clear();
        self.memory
            .sample_into(half, &mut self.rng, &mut t.obs, &mut t.act, &mut t.next);
        t.pad_flags(ad);
        let expert = expert_rows(
            (&self.expert_obs, &self.expert_act, &self.expert_next),
            &self.expert_done,
            &mut s.e_logp,
        );
        sample_rows(&mut self.rng, expert, half, t, od, ad);
        let b = t.len();
        let (Some(q), Some(enc)) = (self.q.as_mut(), self.model.encoders()) else {
            return Ok(f32::NAN);
        };
        let z = enc.encode(&t.obs, &t.act, b, &mut s.model.disc)?.to_vec();
        Ok(q.train_step(&z, &t.next, b, &mut s.q_cache)?.mse)
    }

    /// Every snapshot so far as an ensemble with the mean-probability form (for
    /// analyses of single-discriminator runs made with `keep_snapshots`).
    pub fn snapshots(&self) -> Result<Option<Ensemble>, LearnerError> {
        if self.members.is_empty() || self.d_obs_dim != self.obs_dim {
            return Ok(None);
        }
        Ok(Some(Ensemble::new(
            &self.task,
            format!("{}-snapshots", self.config.algo),
            self.norm.clone(),
            self.members.clone(),
            self.model.single_form(),
        )?))
    }

    /// GAIL-E's reward from the [`snapshots`](Self::snapshots) of a GAIL run with
    /// `keep_snapshots`: GAIL-E learns exactly as GAIL does (the same discriminator
    /// updates, the same `−log(1 − D)` for its policy, snapshots every H iterations)
    /// and differs only in what it exports, so this is the reward a GAIL-E run of
    /// the same seed exports, to the bit. `config` is GAIL-E's; every line of
    /// `provenance` is kept.
    pub fn gail_e_from_snapshots(
        snapshots: &Ensemble,
        config: &RewardConfig,
        provenance: Vec<String>,
    ) -> Result<Ensemble, LearnerError> {
        let want = format!("{}-snapshots", Algo::Gail);
        if config.algo != Algo::GailE || snapshots.algo() != want {
            return Err(LearnerError::Mismatch(format!(
                "GAIL-E's reward comes from the snapshots of a GAIL run ({want}) with GAIL-E's \
                 config; got {} with a {} config",
                snapshots.algo(),
                config.algo
            )));
        }
        Ok(snapshots.exported_as(config.algo.name(), config.ensemble_form(), provenance)?)
    }

    /// The learned reward as a frozen ensemble: DARL and GAIL-E export their
    /// snapshots with Eq. 8-11; the single-discriminator methods export their final
    /// discriminator as an ensemble of one with `−log(1 − D)`.
    pub fn export(&mut self, provenance: Vec<String>) -> Result<Ensemble, LearnerError> {
        let (members, form) = if self.config.algo.uses_ensemble() {
            if self.members.is_empty() {
                return Err(LearnerError::Mismatch(
                    "no discriminator was snapshotted: run at least one iteration".into(),
                ));
            }
            (self.members.clone(), self.config.ensemble_form())
        } else {
            let (e, l) = self.mean_outputs()?;
            let (d_e, d_l) = (e.prob, l.prob);
            let member = match (self.d_obs_dim > self.obs_dim, self.model.discriminator()) {
                (true, Some(d)) => Member::new(
                    absorbing::drop_flag_input(d, self.obs_dim)?,
                    d_e,
                    d_l,
                    self.iteration,
                )?,
                _ => self.model.member(d_e, d_l, self.iteration)?,
            };
            (vec![member], self.model.single_form())
        };
        Ok(Ensemble::new(
            &self.task,
            self.config.algo.name(),
            self.norm.clone(),
            members,
            form,
        )?
        .with_provenance(provenance))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use darl_reward::{DiscriminatorCache, LearnerData, NormSpace, RewardForm};
    use darl_sim::Robot;

    fn demos() -> Demos {
        let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../data/experts/hopper/demos.bin");
        Demos::load(&p).expect("shipped demos")
    }

    /// A rollout of `steps` steps of 2 Hopper envs, observation value `k` being
    /// `obs(k)`, each `s'` equal to its `s`.
    fn hopper_rollout(steps: usize, obs: impl Fn(usize) -> f32) -> Rollout {
        let mut ro = Rollout::default();
        ro.resize(steps, 2, 11, 3);
        ro.obs.iter_mut().enumerate().for_each(|(i, v)| *v = obs(i));
        ro.next_obs.clone_from(&ro.obs);
        ro
    }

    #[test]
    fn dac_export_without_the_flag_input_gives_the_same_outputs_on_real_states() {
        let task = Task::new(Robot::Hopper);
        let rc = RewardConfig::paper(Algo::GailDac, task).expect("config");
        let d = demos();
        let mut rl = RewardLearner::new(rc, task, &d, 3).expect("learner");
        // Expert rows carry the flag; terminal demo steps added absorbing rows.
        let terminals = d.terminated.iter().filter(|&&t| t).count();
        assert!(terminals > 0, "the hopper demos have falls");
        assert_eq!(rl.expert_act.len() / 3, d.len() + terminals);
        assert_eq!(rl.expert_obs.len(), (d.len() + terminals) * 12);
        let n = 64;
        let mut with_flag = vec![0.0; n];
        rl.model
            .discriminator()
            .expect("plain")
            .probabilities(
                &rl.expert_obs[..n * 12],
                &rl.expert_act[..n * 3],
                n,
                &mut with_flag,
                &mut DiscriminatorCache::default(),
            )
            .expect("D");
        let e = rl.export(vec![]).expect("export");
        assert_eq!(e.obs_dim(), 11);
        let member = &e.members()[0];
        let mut plain = vec![0.0; n];
        let obs: Vec<f32> = rl.expert_obs[..n * 12]
            .chunks_exact(12)
            .flat_map(|r| r[..11].to_vec())
            .collect();
        member
            .discriminator()
            .probabilities(
                &obs,
                &rl.expert_act[..n * 3],
                n,
                &mut plain,
                &mut DiscriminatorCache::default(),
            )
            .expect("D");
        for (a, b) in with_flag.iter().zip(&plain) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
    }

    #[test]
    fn a_checkpointed_learner_is_checked_and_what_does_not_fit_is_named() {
        let task = Task::new(Robot::Hopper);
        let d = demos();
        for algo in [Algo::Darl, Algo::GailDac, Algo::AirlSo, Algo::Vail] {
            let rl = RewardLearner::new(
                RewardConfig::paper(algo, task).expect("config"),
                task,
                &d,
                1,
            )
            .expect("learner");
            rl.check(task).unwrap_or_else(|e| panic!("{algo}: {e}"));
        }
        // After an iteration: a member, a memory buffer, a trained transition net.
        let mut rc = RewardConfig::paper(Algo::Darl, task).expect("config");
        rc.g_steps = 1;
        let mut rl = RewardLearner::new(rc, task, &d, 5).expect("learner");
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let agent = Agent::new(11, 3, &[8], -0.5, &mut rng).expect("agent");
        let ro = hopper_rollout(8, |i| 0.01 * i as f32);
        rl.after_round(&ro, &agent)
            .expect("round")
            .expect("an iteration");
        assert!(!rl.members.is_empty() && !rl.memory.is_empty() && rl.q.is_some());
        rl.check(task).expect("a learner after an iteration fits");
        let refused = |rl: &RewardLearner, t: Task| rl.check(t).expect_err("refused").to_string();
        let e = refused(&rl, Task::new(Robot::Walker2d));
        assert!(e.contains("made for hopper"), "{e}");
        let mut short = rl.clone();
        short.expert_act.pop();
        assert!(refused(&short, task).contains("expert rows"));
        // Another architecture (GAIL's plain D in a DARL learner), another optimizer.
        let mut other = rl.clone();
        other.model = Model::new(Algo::Gail, 11, 3, GAMMA, &mut rng).expect("gail");
        assert!(
            refused(&other, task).contains("this build's"),
            "{}",
            refused(&other, task)
        );
        let mut opt = rl.clone();
        opt.opt = other.model.optimizer(1e-3);
        assert!(refused(&opt, task).contains("DiscriminatorOptimizer"));
        let mut no_q = rl.clone();
        no_q.q = None;
        assert!(refused(&no_q, task).contains("transition net absent"));
        let mut mem = rl.clone();
        mem.memory = Memory::new(12, 3, 10);
        assert!(refused(&mem, task).contains("memory buffer: widths 12"));
    }

    #[test]
    fn snapshots_carry_all_anchors_and_the_export_uses_the_chosen_ones() {
        let task = Task::new(Robot::Hopper);
        let mut rc = RewardConfig::paper(Algo::Darl, task).expect("config");
        rc.g_steps = 1;
        rc.d_learner = LearnerData::Buffer;
        rc.ensemble_space = NormSpace::Logit;
        let mut rl = RewardLearner::new(rc, task, &demos(), 5).expect("learner");
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let agent = Agent::new(11, 3, &[8], -0.5, &mut rng).expect("agent");
        // Every row the same transition: the buffer sample can only hold that row, so
        // its means must equal the batch's exactly.
        let mut ro = hopper_rollout(8, |i| 0.1 * (i % 11) as f32);
        ro.actions
            .iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v = 0.2 * (i % 3) as f32);
        let stats = rl
            .after_round(&ro, &agent)
            .expect("round")
            .expect("an iteration");
        let m = &rl.members[0];
        let a = *m.anchors().expect("measured");
        assert_eq!(
            (a.expert.prob, a.batch.prob),
            (stats.d_expert, stats.d_learner)
        );
        assert_eq!(a.buffer, a.batch, "{a:?}");
        assert_eq!(stats.d_learner_buffer, a.buffer.prob);
        assert!(a.expert.logit.is_finite() && a.batch.logit < a.expert.logit + 50.0);
        let e = rl.export(vec![]).expect("export");
        assert_eq!(
            e.form(),
            RewardForm::normalized(NormSpace::Logit, LearnerData::Buffer)
        );
        assert_eq!(e.anchor_pairs(), vec![(a.buffer.logit, a.expert.logit)]);
    }

    #[test]
    fn disc_data_iteration_trains_on_every_batch_of_the_iteration() {
        let task = Task::new(Robot::Hopper);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let agent = Agent::new(11, 3, &[8], -0.5, &mut rng).expect("agent");
        let rows_of_update = |disc_data: DiscData| {
            let mut rc = RewardConfig::paper(Algo::Darl, task).expect("config");
            (rc.g_steps, rc.eta, rc.disc_data) = (3, 0.0, disc_data);
            let mut rl = RewardLearner::new(rc, task, &demos(), 5).expect("learner");
            let mut ro = Rollout::default();
            ro.resize(4, 2, 11, 3);
            let mut seen = Vec::new();
            for round in 0..3 {
                ro.obs.iter_mut().for_each(|v| *v = round as f32);
                ro.next_obs.clone_from(&ro.obs);
                rl.relabel(&mut ro).expect("relabel");
                let done = rl.after_round(&ro, &agent).expect("round");
                assert_eq!(done.is_some(), round == 2);
            }
            // η = 0: no transition step overwrote the update's rows.
            for (r, &e) in rl.s.train.obs.chunks_exact(11).zip(&rl.s.is_expert) {
                if !e && !seen.contains(&r[0].to_bits()) {
                    seen.push(r[0].to_bits());
                }
            }
            (rl.s.is_expert.iter().filter(|&&e| !e).count(), seen.len())
        };
        // Each batch is 8 rows of one distinct (normalized) state.
        assert_eq!(rows_of_update(DiscData::Last), (8, 1));
        assert_eq!(rows_of_update(DiscData::Iteration), (24, 3));
    }

    #[test]
    fn dac_adds_the_absorbing_value_to_terminal_steps_only() {
        let task = Task::new(Robot::Hopper);
        let rc = RewardConfig::paper(Algo::GailDac, task).expect("config");
        let mut rl = RewardLearner::new(rc, task, &demos(), 3).expect("learner");
        let mut ro = hopper_rollout(2, |i| (i as f32 * 0.1).sin());
        ro.terminated[1] = true;
        ro.done[1] = true;
        rl.relabel(&mut ro).expect("relabel");
        let r_abs = rl.s.rewards[4];
        let plain = rl.s.rewards[1];
        assert!((ro.rewards[1] - (plain + 0.99 * r_abs / 0.01)).abs() < 1e-3);
        assert_eq!(ro.rewards[0], rl.s.rewards[0]);
        assert_eq!(
            rl.s.learner.act.len(),
            5 * 3,
            "4 real rows + 1 absorbing row"
        );
    }
}
