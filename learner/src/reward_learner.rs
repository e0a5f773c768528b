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

use crate::algo::Algo;
use crate::error::LearnerError;
use crate::expert::Demos;
use crate::memory::Memory;
use crate::rollout::Rollout;
use darl_nn::RunningNorm;
use darl_reward::{
    Discriminator, DiscriminatorBatch, DiscriminatorCache, DiscriminatorConfig,
    DiscriminatorOptimizer, DiscriminatorUpdate, Ensemble, Member, RewardForm, TransitionCache,
    TransitionConfig, TransitionNet, paper,
};
use darl_sim::Task;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The knobs of reward learning; [`RewardConfig::paper`] fills them from the paper's tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardConfig {
    /// Method.
    pub algo: Algo,
    /// MI weight η (DARL; 0 for the others).
    pub eta: f32,
    /// PPO rounds per iteration of Algorithm 2.
    pub g_steps: usize,
    /// Discriminator updates per iteration.
    pub d_steps: usize,
    /// Gradient steps per discriminator update: the learner batch (and as many expert
    /// rows) is split into this many minibatches (the paper does not say; 5 = PPO's).
    pub disc_minibatches: usize,
    /// Discriminator learning rate (RMSProp).
    pub disc_lr: f32,
    /// Transition-net steps per iteration.
    pub transition_steps: usize,
    /// Rows per transition-net step (half from `R`, half from `B^E`).
    pub transition_batch: usize,
    /// Snapshot interval H, in iterations.
    pub backup_interval: usize,
    /// Capacity of the memory buffer `R`, in transitions.
    pub memory_capacity: usize,
}

impl RewardConfig {
    /// The paper's settings of `algo` on `task`.
    pub fn paper(algo: Algo, task: Task) -> Result<Self, LearnerError> {
        if !algo.implemented() {
            return Err(LearnerError::Mismatch(format!(
                "algo {algo} is not implemented in this build (implemented: darl, gail, gail-b, gail-e)"
            )));
        }
        let name = task.name();
        let eta = match algo {
            Algo::Darl => paper::eta(name).ok_or_else(|| {
                LearnerError::Mismatch(format!("the paper gives no η for {name}"))
            })?,
            _ => 0.0,
        };
        Ok(Self {
            algo,
            eta,
            g_steps: paper::g_steps(algo.name(), name),
            d_steps: paper::d_steps(algo.name()),
            disc_minibatches: 5,
            disc_lr: paper::DISCRIMINATOR_LR,
            transition_steps: paper::TRANSITION_STEPS,
            transition_batch: paper::TRANSITION_BATCH,
            backup_interval: paper::backup_interval(name),
            memory_capacity: 5_000_000,
        })
    }

    fn validate(&self) -> Result<(), LearnerError> {
        let bad = |w: &str| Err(LearnerError::Mismatch(format!("reward config: {w}")));
        if !self.algo.implemented() {
            return bad(&format!("algo {} is not implemented", self.algo));
        }
        if self.g_steps == 0 || self.d_steps == 0 || self.disc_minibatches == 0 {
            return bad("g_steps, d_steps and disc_minibatches must be positive");
        }
        if self.backup_interval == 0 || self.transition_batch < 2 {
            return bad("backup_interval must be positive and transition_batch at least 2");
        }
        if !(self.eta >= 0.0 && self.eta.is_finite()) {
            return bad("eta must be a finite number >= 0");
        }
        if self.eta > 0.0 && self.algo != Algo::Darl {
            return bad("only darl uses eta");
        }
        Ok(())
    }
}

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
    /// `‖s' − μ(z)‖² / dim` of the last transition step (NaN without one).
    pub transition_mse: f32,
    /// Ensemble members so far.
    pub members: usize,
    /// Transitions in the memory buffer.
    pub memory: usize,
}

/// Scratch buffers (not part of a checkpoint).
#[derive(Debug, Default, Clone)]
struct Scratch {
    update: DiscriminatorUpdate,
    cache: DiscriminatorCache,
    q_cache: TransitionCache,
    /// This round's `B^π` as the discriminator sees it.
    l_obs: Vec<f32>,
    l_act: Vec<f32>,
    l_next: Vec<f32>,
    /// Minibatch assembly.
    obs: Vec<f32>,
    act: Vec<f32>,
    next: Vec<f32>,
    is_expert: Vec<bool>,
    rows: Vec<u32>,
    mb_obs: Vec<f32>,
    mb_act: Vec<f32>,
    mb_next: Vec<f32>,
    mb_is_expert: Vec<bool>,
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
    /// Fixed normalizer (expert statistics).
    norm: RunningNorm,
    /// `B^E`, normalized, actions clipped.
    expert_obs: Vec<f32>,
    expert_act: Vec<f32>,
    expert_next: Vec<f32>,
    disc: Discriminator,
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

fn clip_actions(a: &[f32], out: &mut Vec<f32>) {
    out.clear();
    out.extend(a.iter().map(|x| x.clamp(-1.0, 1.0)));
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
        let normalize = |x: &[f32]| {
            let mut out = vec![0.0; x.len()];
            norm.normalize(x, &mut out);
            out
        };
        let expert_obs = normalize(&demos.obs);
        let expert_next = normalize(&demos.next_obs);
        let mut expert_act = Vec::new();
        clip_actions(&demos.acts, &mut expert_act);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_D15C);
        let disc_cfg = match config.algo {
            Algo::Darl => DiscriminatorConfig::darl(),
            _ => DiscriminatorConfig::gail(),
        };
        let disc = Discriminator::new(od, ad, &disc_cfg, &mut rng)?;
        let opt = DiscriminatorOptimizer::new(&disc, config.disc_lr);
        let q = if config.eta > 0.0 {
            Some(TransitionNet::new(
                disc.z_dim(),
                od,
                &TransitionConfig::paper(),
                &mut rng,
            )?)
        } else {
            None
        };
        Ok(Self {
            memory: Memory::new(od, ad, config.memory_capacity),
            config,
            task: task.name().into(),
            obs_dim: od,
            act_dim: ad,
            norm,
            expert_obs,
            expert_act,
            expert_next,
            disc,
            opt,
            q,
            members: Vec::new(),
            rng,
            iteration: 0,
            rounds: 0,
            s: Scratch::default(),
        })
    }

    /// Its configuration.
    pub fn config(&self) -> &RewardConfig {
        &self.config
    }

    /// Iterations of Algorithm 2 completed.
    pub fn iteration(&self) -> u32 {
        self.iteration
    }

    /// Converts `ro` into the discriminator's space (normalized, clipped).
    fn prepare(&mut self, ro: &Rollout) {
        let n = ro.len();
        let od = self.obs_dim;
        self.s.l_obs.resize(n * od, 0.0);
        self.s.l_next.resize(n * od, 0.0);
        self.norm.normalize(&ro.obs, &mut self.s.l_obs);
        self.norm.normalize(&ro.next_obs, &mut self.s.l_next);
        clip_actions(&ro.actions, &mut self.s.l_act);
    }

    /// Replaces the rewards of `ro` with `r̂ = −log(1 − D(E(s, a)))`; returns their mean.
    pub fn relabel(&mut self, ro: &mut Rollout) -> Result<f64, LearnerError> {
        self.prepare(ro);
        let n = ro.len();
        self.s.rewards.resize(n, 0.0);
        self.disc.training_rewards(
            &self.s.l_obs,
            &self.s.l_act,
            n,
            &mut self.s.rewards,
            &mut self.s.cache,
        )?;
        ro.rewards.copy_from_slice(&self.s.rewards);
        Ok(self.s.rewards.iter().map(|&r| r as f64).sum::<f64>() / n.max(1) as f64)
    }

    /// Call after the PPO update on `ro` (the batch [`RewardLearner::relabel`] saw).
    /// Returns the iteration's statistics when this round completed one.
    pub fn after_round(&mut self, ro: &Rollout) -> Result<Option<RewardStats>, LearnerError> {
        if self.s.l_act.len() != ro.len() * self.act_dim {
            self.prepare(ro);
        }
        self.memory
            .push(&self.s.l_obs, &self.s.l_act, &self.s.l_next);
        self.rounds += 1;
        if self.rounds as usize % self.config.g_steps != 0 {
            return Ok(None);
        }
        self.iteration += 1;
        let mut stats = RewardStats {
            iteration: self.iteration,
            transition_mse: f32::NAN,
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
        let n = ro.len();
        let n_e = self.expert_act.len() / self.act_dim;
        stats.d_expert = self.disc.mean_probability(
            &self.expert_obs,
            &self.expert_act,
            n_e,
            &mut self.s.cache,
        )?;
        stats.d_learner =
            self.disc
                .mean_probability(&self.s.l_obs, &self.s.l_act, n, &mut self.s.cache)?;
        if self.config.algo.uses_ensemble()
            && (self.iteration as usize - 1) % self.config.backup_interval == 0
        {
            self.members.push(Member::new(
                self.disc.clone(),
                stats.d_expert,
                stats.d_learner,
                self.iteration,
            )?);
        }
        stats.members = self.members.len();
        stats.memory = self.memory.len();
        Ok(Some(stats))
    }

    /// One discriminator update: `n` learner rows (this batch, or drawn from `R` for
    /// the replay methods) and `n` expert rows drawn with replacement, shuffled and
    /// split into `disc_minibatches` RMSProp steps.
    fn discriminator_update(
        &mut self,
        n: usize,
        stats: &mut RewardStats,
    ) -> Result<(), LearnerError> {
        let (od, ad) = (self.obs_dim, self.act_dim);
        let s = &mut self.s;
        s.obs.clear();
        s.act.clear();
        s.next.clear();
        s.is_expert.clear();
        if self.config.algo.uses_replay() {
            self.memory
                .sample_into(n, &mut self.rng, &mut s.obs, &mut s.act, &mut s.next);
        } else {
            s.obs.extend_from_slice(&s.l_obs);
            s.act.extend_from_slice(&s.l_act);
            s.next.extend_from_slice(&s.l_next);
        }
        let n_l = s.act.len() / ad;
        s.is_expert.resize(n_l, false);
        let n_e = self.expert_act.len() / ad;
        for _ in 0..n_l {
            let i = rand::Rng::random_range(&mut self.rng, 0..n_e);
            s.obs
                .extend_from_slice(&self.expert_obs[i * od..(i + 1) * od]);
            s.act
                .extend_from_slice(&self.expert_act[i * ad..(i + 1) * ad]);
            s.next
                .extend_from_slice(&self.expert_next[i * od..(i + 1) * od]);
            s.is_expert.push(true);
        }
        let total = s.is_expert.len();
        s.rows.clear();
        s.rows.extend(0..total as u32);
        s.rows.shuffle(&mut self.rng);
        let mb = total.div_ceil(self.config.disc_minibatches);
        let eta = self.config.eta;
        for chunk in s.rows.chunks(mb) {
            s.mb_obs.clear();
            s.mb_act.clear();
            s.mb_next.clear();
            s.mb_is_expert.clear();
            for &r in chunk {
                let r = r as usize;
                s.mb_obs.extend_from_slice(&s.obs[r * od..(r + 1) * od]);
                s.mb_act.extend_from_slice(&s.act[r * ad..(r + 1) * ad]);
                s.mb_next.extend_from_slice(&s.next[r * od..(r + 1) * od]);
                s.mb_is_expert.push(s.is_expert[r]);
            }
            // A minibatch needs both classes for the GAIL loss; with shuffled halves
            // that fails only for absurdly small batches.
            if s.mb_is_expert.iter().all(|&e| e) || s.mb_is_expert.iter().all(|&e| !e) {
                continue;
            }
            let batch = DiscriminatorBatch {
                obs: &s.mb_obs,
                act: &s.mb_act,
                next_obs: (eta > 0.0).then_some(&s.mb_next[..]),
                is_expert: &s.mb_is_expert,
            };
            let u = s.update.step(
                &mut self.disc,
                &mut self.opt,
                self.q.as_ref(),
                &batch,
                eta,
                &mut self.rng,
            )?;
            stats.bce = u.bce;
            stats.mi = u.mi;
            stats.acc_expert = u.acc_expert;
            stats.acc_learner = u.acc_learner;
        }
        Ok(())
    }

    /// One maximum-likelihood step of `q(s'|z)` on half `R`, half `B^E`, with `z` from
    /// the current encoders. Returns the step's transition loss.
    fn transition_step(&mut self) -> Result<f32, LearnerError> {
        let (od, ad) = (self.obs_dim, self.act_dim);
        let half = self.config.transition_batch / 2;
        let s = &mut self.s;
        s.obs.clear();
        s.act.clear();
        s.next.clear();
        self.memory
            .sample_into(half, &mut self.rng, &mut s.obs, &mut s.act, &mut s.next);
        let n_e = self.expert_act.len() / ad;
        for _ in 0..half {
            let i = rand::Rng::random_range(&mut self.rng, 0..n_e);
            s.obs
                .extend_from_slice(&self.expert_obs[i * od..(i + 1) * od]);
            s.act
                .extend_from_slice(&self.expert_act[i * ad..(i + 1) * ad]);
            s.next
                .extend_from_slice(&self.expert_next[i * od..(i + 1) * od]);
        }
        let b = s.act.len() / ad;
        let Some(q) = self.q.as_mut() else {
            return Ok(f32::NAN);
        };
        let z = self.disc.encode(&s.obs, &s.act, b, &mut s.cache)?.to_vec();
        Ok(q.train_step(&z, &s.next, b, &mut s.q_cache)?.mse)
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
            (self.members.clone(), RewardForm::darl())
        } else {
            let n_e = self.expert_act.len() / self.act_dim;
            let d_e = self.disc.mean_probability(
                &self.expert_obs,
                &self.expert_act,
                n_e,
                &mut self.s.cache,
            )?;
            let n_l = self.s.l_act.len() / self.act_dim;
            let d_l = if n_l > 0 {
                self.disc
                    .mean_probability(&self.s.l_obs, &self.s.l_act, n_l, &mut self.s.cache)?
            } else {
                0.5
            };
            (
                vec![Member::new(self.disc.clone(), d_e, d_l, self.iteration)?],
                RewardForm::MeanProbability,
            )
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
