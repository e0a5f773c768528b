//! PPO (clipped surrogate) with the paper's shared hyper-parameters.
//!
//! Order of work in one update, as in the code below: advantages by GAE → for each
//! epoch, a fresh permutation into `minibatches` slices → policy step (clipped
//! ratio loss, per-minibatch advantage normalization) and value step (MSE to the
//! GAE returns). Policy and value updates are independent, so they run on two
//! threads (`update_threads`), each network's GEMMs single-threaded.

use crate::agent::Agent;
use crate::error::LearnerError;
use crate::gae::gae;
use crate::rollout::Rollout;
use darl_nn::{Adam, GaussianPolicy, Mlp, MlpCache, RunningNorm, clip_grad_norm};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// PPO hyper-parameters (defaults: the paper's shared table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// Discount γ.
    pub gamma: f32,
    /// GAE λ.
    pub lambda: f32,
    /// Ratio clip ε.
    pub clip: f32,
    /// Passes over each rollout.
    pub epochs: usize,
    /// Minibatches per pass.
    pub minibatches: usize,
    /// Transitions per iteration (over all envs).
    pub samples_per_iter: usize,
    /// Policy Adam learning rate.
    pub policy_lr: f32,
    /// Value Adam learning rate.
    pub value_lr: f32,
    /// Global gradient-norm clip of each network.
    pub max_grad_norm: f32,
    /// Entropy bonus weight.
    pub ent_coef: f32,
    /// Hidden widths of policy and value networks.
    pub hidden: Vec<usize>,
    /// Initial log-std of the policy.
    pub init_log_std: f32,
    /// Divide rewards by the running std of the discounted return before GAE, so that
    /// value targets stay O(1) whatever the reward's scale (CleanRL's NormalizeReward).
    pub normalize_reward: bool,
    /// Threads of an update: 2 runs the policy and the value epochs side by side, 1
    /// one after the other (the same numbers either way: each has its own seed).
    /// How to run, not what to learn: never serialized, so checkpoints and policy
    /// files made before it existed still load (their bincode layout is unchanged).
    #[serde(skip, default = "two_threads")]
    pub update_threads: usize,
}

fn two_threads() -> usize {
    2
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            gamma: 0.99,
            lambda: 0.95,
            clip: 0.2,
            epochs: 10,
            minibatches: 5,
            samples_per_iter: 10_000,
            policy_lr: 3e-4,
            value_lr: 1.5e-4,
            max_grad_norm: 0.5,
            ent_coef: 0.0,
            hidden: vec![256, 128],
            init_log_std: -0.5,
            normalize_reward: true,
            update_threads: 2,
        }
    }
}

impl PpoConfig {
    /// Checks that an update has work in it: at least one epoch, and between one
    /// minibatch and one per sample of a round.
    pub fn validate(&self) -> Result<(), LearnerError> {
        if self.epochs == 0 || self.minibatches == 0 || self.samples_per_iter < self.minibatches {
            return Err(LearnerError::Mismatch(format!(
                "PPO config: {} epochs of {} minibatches over {} samples (want at least 1 \
                 epoch and 1..=samples minibatches)",
                self.epochs, self.minibatches, self.samples_per_iter
            )));
        }
        Ok(())
    }
}

/// What one update did.
#[derive(Debug, Clone, Default, Serialize)]
pub struct PpoStats {
    /// Mean clipped-surrogate loss over minibatches.
    pub policy_loss: f32,
    /// Mean value loss.
    pub value_loss: f32,
    /// Mean approximate KL(π_old ‖ π).
    pub approx_kl: f32,
    /// Fraction of samples whose ratio was clipped.
    pub clip_frac: f32,
    /// Policy entropy after the update.
    pub entropy: f32,
    /// Fraction of return variance the value function explains (before the update).
    pub explained_variance: f32,
}

/// PPO: the agent and its optimizers.
pub struct Ppo {
    /// Hyper-parameters.
    pub config: PpoConfig,
    /// The agent being trained.
    pub agent: Agent,
    policy_opt: Adam,
    log_std_opt: Adam,
    value_opt: Adam,
    rng: ChaCha8Rng,
    reward_scale: RewardScaler,
    rewards: Vec<f32>,
    values: Vec<f32>,
    next_values: Vec<f32>,
    value_cache: MlpCache,
    advantages: Vec<f32>,
    returns: Vec<f32>,
}

/// A [`Ppo`]'s full state: agent, optimizer moments, RNG position, reward scaler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PpoState {
    config: PpoConfig,
    agent: Agent,
    policy_opt: Adam,
    log_std_opt: Adam,
    value_opt: Adam,
    rng: darl_sim::RngState,
    reward_scale: RewardScaler,
}

impl PpoState {
    /// Checks a (possibly deserialized) state for `obs_dim` → `act_dim` before PPO
    /// goes on from it: the agent ([`Agent::check`]), optimizer moments that fit its
    /// networks, and an update schedule that has work in it.
    pub fn check(&self, obs_dim: usize, act_dim: usize) -> Result<(), LearnerError> {
        let bad = |why: String| Err(LearnerError::Mismatch(format!("PPO state: {why}")));
        self.agent.check(obs_dim, act_dim)?;
        if !self.policy_opt.fits(self.agent.policy.net.n_params())
            || !self.log_std_opt.fits(act_dim)
            || !self.value_opt.fits(self.agent.value.n_params())
        {
            return bad("optimizer moments of other lengths than the networks".into());
        }
        self.config.validate()
    }
}

/// Running std of each env's discounted return; rewards are divided by it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct RewardScaler {
    ret: Vec<f64>,
    stats: darl_nn::RunningNorm,
}

impl RewardScaler {
    fn new() -> Self {
        Self {
            ret: Vec::new(),
            stats: darl_nn::RunningNorm::new(1),
        }
    }

    /// Writes `rewards / std(discounted return)` into `out` (time-major `[T, N]`).
    fn scale(
        &mut self,
        rewards: &[f32],
        done: &[bool],
        n_envs: usize,
        gamma: f32,
        out: &mut Vec<f32>,
    ) {
        self.ret.resize(n_envs, 0.0);
        let mut rets = Vec::with_capacity(rewards.len());
        for (k, &r) in rewards.iter().enumerate() {
            let i = k % n_envs;
            self.ret[i] = self.ret[i] * gamma as f64 + r as f64;
            rets.push(self.ret[i] as f32);
            if done[k] {
                self.ret[i] = 0.0;
            }
        }
        self.stats.update(&rets);
        let std = (self.stats.var()[0] + 1e-8).sqrt() as f32;
        out.clear();
        out.extend(rewards.iter().map(|r| r / std));
    }
}

/// Scratch of one network's minibatch step.
#[derive(Default)]
struct Scratch {
    cache: MlpCache,
    obs: Vec<f32>,
    actions: Vec<f32>,
    logp: Vec<f32>,
    adv: Vec<f32>,
    target: Vec<f32>,
    d_out: Vec<f32>,
    grads: Vec<f32>,
    d_log_std: Vec<f32>,
}

impl Ppo {
    /// A fresh agent for `obs_dim` → `act_dim`, seeded.
    pub fn new(
        config: PpoConfig,
        obs_dim: usize,
        act_dim: usize,
        seed: u64,
    ) -> Result<Self, darl_nn::NnError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let agent = Agent::new(
            obs_dim,
            act_dim,
            &config.hidden,
            config.init_log_std,
            &mut rng,
        )?;
        Ok(Self::from_agent(config, agent, rng))
    }

    /// Everything that determines future updates (for checkpoints).
    pub fn state(&self) -> PpoState {
        PpoState {
            config: self.config.clone(),
            agent: self.agent.clone(),
            policy_opt: self.policy_opt.clone(),
            log_std_opt: self.log_std_opt.clone(),
            value_opt: self.value_opt.clone(),
            rng: darl_sim::RngState::of(&self.rng),
            reward_scale: self.reward_scale.clone(),
        }
    }

    /// PPO continuing exactly from a [`Ppo::state`] (check a state read from a file
    /// with [`PpoState::check`] first).
    pub fn from_state(s: PpoState) -> Self {
        let mut p = Self::from_agent(s.config, s.agent, s.rng.to_rng());
        p.policy_opt = s.policy_opt;
        p.log_std_opt = s.log_std_opt;
        p.value_opt = s.value_opt;
        p.reward_scale = s.reward_scale;
        p
    }

    /// PPO around an existing agent.
    pub fn from_agent(config: PpoConfig, agent: Agent, rng: ChaCha8Rng) -> Self {
        Self {
            policy_opt: Adam::new(agent.policy.net.n_params(), config.policy_lr),
            log_std_opt: Adam::new(agent.policy.act_dim(), config.policy_lr),
            value_opt: Adam::new(agent.value.n_params(), config.value_lr),
            config,
            agent,
            rng,
            reward_scale: RewardScaler::new(),
            rewards: Vec::new(),
            values: Vec::new(),
            next_values: Vec::new(),
            value_cache: MlpCache::default(),
            advantages: Vec::new(),
            returns: Vec::new(),
        }
    }

    /// V(s) on the rollout's normalized observations and V(s') on its next
    /// observations normalized by the same statistics (`obs_norm`, the ones the
    /// policy acted through). A terminated step's V(s') is computed but unused.
    fn compute_values(&mut self, ro: &Rollout, obs_norm: &RunningNorm) {
        let total = ro.len();
        let v = self
            .agent
            .value
            .forward(&ro.obs_norm, total, &mut self.value_cache);
        self.values.clear();
        self.values.extend_from_slice(v);
        let mut next = vec![0.0; ro.next_obs.len()];
        obs_norm.normalize(&ro.next_obs, &mut next);
        let v = self
            .agent
            .value
            .forward(&next, total, &mut self.value_cache);
        self.next_values.clear();
        self.next_values.extend_from_slice(v);
    }

    /// One PPO update on a rollout collected with the current policy and
    /// normalizer, maximizing its `rewards`; then folds the rollout's observations
    /// into the normalizer for the next collection.
    pub fn update(&mut self, ro: &Rollout) -> PpoStats {
        let norm = self.agent.obs_norm.clone();
        self.compute_values(ro, &norm);
        self.agent.obs_norm.update(&ro.obs);
        let c = &self.config;
        let total = ro.len();
        self.advantages.resize(total, 0.0);
        self.returns.resize(total, 0.0);
        if c.normalize_reward {
            self.reward_scale
                .scale(&ro.rewards, &ro.done, ro.n_envs, c.gamma, &mut self.rewards);
        } else {
            self.rewards.clear();
            self.rewards.extend_from_slice(&ro.rewards);
        }
        gae(
            &self.rewards,
            &self.values,
            &self.next_values,
            &ro.terminated,
            &ro.done,
            ro.n_envs,
            c.gamma,
            c.lambda,
            &mut self.advantages,
            &mut self.returns,
        );
        let explained_variance = explained_variance(&self.values, &self.returns);
        let mb = (total / c.minibatches.max(1)).max(1);
        let seeds: (u64, u64) = (self.rng.random(), self.rng.random());
        let (adv, ret) = (&self.advantages, &self.returns);
        let (pol, pol_opt, ls_opt) = (
            &mut self.agent.policy,
            &mut self.policy_opt,
            &mut self.log_std_opt,
        );
        let (val, val_opt) = (&mut self.agent.value, &mut self.value_opt);
        let cfg = c.clone();
        let mut value_epochs = || {
            let mut rng = ChaCha8Rng::seed_from_u64(seeds.1);
            let mut sc = Scratch::default();
            let mut idx: Vec<usize> = (0..total).collect();
            let mut loss = 0.0;
            let mut n = 0;
            for _ in 0..cfg.epochs {
                idx.shuffle(&mut rng);
                for chunk in idx.chunks(mb) {
                    gather(&ro.obs_norm, chunk, val.input_dim(), &mut sc.obs);
                    sc.target.clear();
                    sc.target.extend(chunk.iter().map(|&k| ret[k]));
                    sc.grads.clear();
                    sc.grads.resize(val.n_params(), 0.0);
                    loss += value_loss_and_grad(val, &mut sc);
                    clip_grad_norm(&mut sc.grads, cfg.max_grad_norm);
                    val_opt.step(val.params_mut(), &sc.grads);
                    n += 1;
                }
            }
            loss / n.max(1) as f32
        };
        let mut policy_epochs = || {
            let mut rng = ChaCha8Rng::seed_from_u64(seeds.0);
            let mut sc = Scratch::default();
            let mut idx: Vec<usize> = (0..total).collect();
            let mut acc = PolicyStats::default();
            let mut n = 0;
            let (od, ad) = (pol.obs_dim(), pol.act_dim());
            for _ in 0..cfg.epochs {
                idx.shuffle(&mut rng);
                for chunk in idx.chunks(mb) {
                    gather(&ro.obs_norm, chunk, od, &mut sc.obs);
                    gather(&ro.actions, chunk, ad, &mut sc.actions);
                    sc.logp.clear();
                    sc.logp.extend(chunk.iter().map(|&k| ro.logp[k]));
                    sc.adv.clear();
                    sc.adv.extend(chunk.iter().map(|&k| adv[k]));
                    normalize(&mut sc.adv);
                    sc.grads.clear();
                    sc.grads.resize(pol.net.n_params(), 0.0);
                    sc.d_log_std.clear();
                    sc.d_log_std.resize(ad, 0.0);
                    let st = policy_loss_and_grad(pol, &mut sc, cfg.clip, cfg.ent_coef);
                    acc.loss += st.loss;
                    acc.approx_kl += st.approx_kl;
                    acc.clip_frac += st.clip_frac;
                    // One norm over both parameter groups, as a single network would have.
                    let mut all = std::mem::take(&mut sc.grads);
                    all.extend_from_slice(&sc.d_log_std);
                    clip_grad_norm(&mut all, cfg.max_grad_norm);
                    sc.d_log_std.copy_from_slice(&all[pol.net.n_params()..]);
                    all.truncate(pol.net.n_params());
                    pol_opt.step(pol.net.params_mut(), &all);
                    ls_opt.step(&mut pol.log_std, &sc.d_log_std);
                    sc.grads = all;
                    n += 1;
                }
            }
            let n = n.max(1) as f32;
            PolicyStats {
                loss: acc.loss / n,
                approx_kl: acc.approx_kl / n,
                clip_frac: acc.clip_frac / n,
            }
        };
        let (pstats, vloss) = if cfg.update_threads >= 2 {
            std::thread::scope(|s| {
                let value = s.spawn(value_epochs);
                let p = policy_epochs();
                // A panic in the value thread is a bug: re-raise it here rather than hide it.
                let v = value
                    .join()
                    .unwrap_or_else(|p| std::panic::resume_unwind(p));
                (p, v)
            })
        } else {
            let v = value_epochs();
            (policy_epochs(), v)
        };
        PpoStats {
            policy_loss: pstats.loss,
            value_loss: vloss,
            approx_kl: pstats.approx_kl,
            clip_frac: pstats.clip_frac,
            entropy: self.agent.policy.entropy(),
            explained_variance,
        }
    }
}

#[derive(Default)]
struct PolicyStats {
    loss: f32,
    approx_kl: f32,
    clip_frac: f32,
}

fn gather(src: &[f32], rows: &[usize], width: usize, out: &mut Vec<f32>) {
    out.clear();
    for &k in rows {
        out.extend_from_slice(&src[k * width..(k + 1) * width]);
    }
}

fn normalize(x: &mut [f32]) {
    let n = x.len().max(1) as f32;
    let mean = x.iter().sum::<f32>() / n;
    let std = (x.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / n).sqrt();
    x.iter_mut().for_each(|v| *v = (*v - mean) / (std + 1e-8));
}

fn explained_variance(pred: &[f32], target: &[f32]) -> f32 {
    let n = target.len().max(1) as f32;
    let mt = target.iter().sum::<f32>() / n;
    let var_t = target.iter().map(|t| (t - mt).powi(2)).sum::<f32>() / n;
    let diff: Vec<f32> = target.iter().zip(pred).map(|(t, p)| t - p).collect();
    let md = diff.iter().sum::<f32>() / n;
    let var_d = diff.iter().map(|d| (d - md).powi(2)).sum::<f32>() / n;
    if var_t == 0.0 {
        0.0
    } else {
        1.0 - var_d / var_t
    }
}

/// Clipped-surrogate loss of one minibatch, `-mean(min(ρA, clip(ρ)A)) - c_H·H`,
/// with its gradient added to `sc.grads` (mean network) and `sc.d_log_std`.
///
/// Shapes: `sc.obs` `[B, obs_dim]`, `sc.actions` `[B, act_dim]`, `sc.logp`/`sc.adv` `[B]`.
fn policy_loss_and_grad(
    pol: &GaussianPolicy,
    sc: &mut Scratch,
    clip: f32,
    ent_coef: f32,
) -> PolicyStats {
    let ad = pol.act_dim();
    let b = sc.logp.len();
    let mean = pol.mean(&sc.obs, b, &mut sc.cache).to_vec();
    sc.d_out.clear();
    sc.d_out.resize(b * ad, 0.0);
    let mut st = PolicyStats::default();
    for r in 0..b {
        let (m, a) = (
            &mean[r * ad..(r + 1) * ad],
            &sc.actions[r * ad..(r + 1) * ad],
        );
        let logp = pol.log_prob(m, a);
        let ratio = (logp - sc.logp[r]).exp();
        let adv = sc.adv[r];
        let clipped = ratio.clamp(1.0 - clip, 1.0 + clip);
        st.loss -= (ratio * adv).min(clipped * adv) / b as f32;
        st.approx_kl += (sc.logp[r] - logp) / b as f32;
        let is_clipped = (adv > 0.0 && ratio > 1.0 + clip) || (adv < 0.0 && ratio < 1.0 - clip);
        if is_clipped {
            st.clip_frac += 1.0 / b as f32;
        } else {
            // d(-ρA/B)/d log π = -ρA/B.
            let w = -ratio * adv / b as f32;
            pol.log_prob_grad(
                m,
                a,
                w,
                &mut sc.d_out[r * ad..(r + 1) * ad],
                &mut sc.d_log_std,
            );
        }
    }
    st.loss -= ent_coef * pol.entropy();
    sc.d_log_std.iter_mut().for_each(|g| *g -= ent_coef);
    let obs = std::mem::take(&mut sc.obs);
    pol.net
        .backward(&obs, &mut sc.cache, &sc.d_out, &mut sc.grads, None);
    sc.obs = obs;
    st
}

/// Value loss of one minibatch, `0.5 · mean((V(s) - R)²)`, gradient added to `sc.grads`.
fn value_loss_and_grad(val: &Mlp, sc: &mut Scratch) -> f32 {
    let b = sc.target.len();
    let v = val.forward(&sc.obs, b, &mut sc.cache);
    sc.d_out.clear();
    let mut loss = 0.0;
    for (p, t) in v.iter().zip(&sc.target) {
        loss += 0.5 * (p - t).powi(2) / b as f32;
        sc.d_out.push((p - t) / b as f32);
    }
    let obs = std::mem::take(&mut sc.obs);
    val.backward(&obs, &mut sc.cache, &sc.d_out, &mut sc.grads, None);
    sc.obs = obs;
    loss
}

#[cfg(test)]
// Finite-difference checks perturb parameter k and compare with gradient entry k.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use darl_nn::grad_check::assert_gradient;

    fn scratch(rng: &mut ChaCha8Rng, b: usize, od: usize, ad: usize) -> Scratch {
        let mut r = |n: usize| {
            (0..n)
                .map(|_| rng.random_range(-1.0f32..1.0))
                .collect::<Vec<_>>()
        };
        Scratch {
            obs: r(b * od),
            actions: r(b * ad),
            logp: r(b).iter().map(|v| v - 2.0).collect(),
            adv: r(b),
            target: r(b),
            ..Default::default()
        }
    }

    #[test]
    fn policy_loss_gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut pol = GaussianPolicy::new(3, 2, &[6], -0.2, &mut rng).expect("valid");
        // A larger last layer so that ratios leave 1 and some samples get clipped.
        pol.net.params_mut().iter_mut().for_each(|p| *p *= 3.0);
        let mut sc = scratch(&mut rng, 16, 3, 2);
        sc.grads = vec![0.0; pol.net.n_params()];
        sc.d_log_std = vec![0.0; 2];
        let st = policy_loss_and_grad(&pol, &mut sc, 0.2, 0.01);
        assert!(
            st.clip_frac > 0.0 && st.clip_frac < 1.0,
            "want a mix of clipped and unclipped samples: {}",
            st.clip_frac
        );
        let (g, gs) = (sc.grads.clone(), sc.d_log_std.clone());
        let loss_at = |pol: &GaussianPolicy, sc: &mut Scratch| {
            sc.grads = vec![0.0; pol.net.n_params()];
            sc.d_log_std = vec![0.0; 2];
            policy_loss_and_grad(pol, sc, 0.2, 0.01).loss as f64
        };
        let mut params = pol.net.params().to_vec();
        assert_gradient("param", &mut params, &g, 1e-3, 5e-3, |p| {
            pol.net.params_mut().copy_from_slice(p);
            loss_at(&pol, &mut sc)
        });
        pol.net.params_mut().copy_from_slice(&params);
        let mut log_std = pol.log_std.clone();
        assert_gradient("log_std", &mut log_std, &gs, 1e-3, 5e-3, |ls| {
            pol.log_std.copy_from_slice(ls);
            loss_at(&pol, &mut sc)
        });
    }

    #[test]
    fn clipped_loss_values_match_hand_computation() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let pol = GaussianPolicy::new(2, 1, &[4], -0.5, &mut rng).expect("valid");
        // One sample whose ratio π/π_old is `ratio`, advantage +1, no entropy bonus.
        let run = |ratio: f32| {
            let mut sc = Scratch {
                obs: vec![0.3, -0.7],
                actions: vec![0.2],
                adv: vec![1.0],
                ..Default::default()
            };
            let m = pol.mean(&sc.obs, 1, &mut sc.cache).to_vec();
            sc.logp = vec![pol.log_prob(&m, &sc.actions) - ratio.ln()];
            sc.grads = vec![0.0; pol.net.n_params()];
            sc.d_log_std = vec![0.0; 1];
            let st = policy_loss_and_grad(&pol, &mut sc, 0.2, 0.0);
            (st, sc.grads, sc.d_log_std)
        };
        // ρ = 1.5 > 1 + ε with A > 0: the loss is -clip(ρ)·A = -1.2, the sample clipped,
        // no gradient; approx KL = log π_old - log π = -ln 1.5.
        let (st, g, gs) = run(1.5);
        assert!((st.loss + 1.2).abs() < 1e-5, "{}", st.loss);
        assert_eq!(st.clip_frac, 1.0);
        assert!((st.approx_kl + 1.5f32.ln()).abs() < 1e-5);
        assert!(g.iter().chain(&gs).all(|&v| v == 0.0));
        // ρ = 0.5 with A > 0: min(ρA, clip(ρ)A) = 0.5, not clipped, a gradient.
        let (st, g, _) = run(0.5);
        assert!((st.loss + 0.5).abs() < 1e-5, "{}", st.loss);
        assert_eq!(st.clip_frac, 0.0);
        assert!(g.iter().any(|&v| v != 0.0));
    }

    #[test]
    fn a_config_without_work_in_an_update_is_refused() {
        assert!(PpoConfig::default().validate().is_ok());
        for bad in [
            PpoConfig {
                epochs: 0,
                ..Default::default()
            },
            PpoConfig {
                minibatches: 0,
                ..Default::default()
            },
            PpoConfig {
                samples_per_iter: 4,
                minibatches: 5,
                ..Default::default()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }

    #[test]
    fn reward_scaler_divides_by_the_std_of_the_discounted_return() {
        // One env, γ = 0.5, an episode ending at step 1: returns 1, 1.5, then 1 again.
        let mut rs = RewardScaler::new();
        let mut out = Vec::new();
        rs.scale(&[1.0, 1.0, 1.0], &[false, true, false], 1, 0.5, &mut out);
        // The running variance of {1, 1.5, 1} over the normalizer's prior (mean 0,
        // variance 1, count 1e-4), by the parallel-update formula.
        let (n, c) = (3.0f64, 1e-4f64);
        let bm: f64 = 3.5 / 3.0;
        let bv = ((1.0 - bm).powi(2) * 2.0 + (1.5 - bm).powi(2)) / 3.0;
        let var = (c + bv * n + bm * bm * c * n / (c + n)) / (c + n);
        let want = (1.0 / (var + 1e-8).sqrt()) as f32;
        assert!(
            out.iter().all(|&o| (o - want).abs() < 1e-5),
            "{out:?} vs {want}"
        );
        // The episode that did not end carries its return into the next call.
        assert_eq!(rs.ret, vec![1.0]);
    }

    #[test]
    fn value_loss_gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        // Tanh keeps the loss smooth for finite differences (ReLU kinks are covered in nn).
        let acts = [darl_nn::Activation::Tanh, darl_nn::Activation::Linear];
        let mut val = Mlp::new(3, &[5], 1, &acts, 1.0, &mut rng).expect("valid");
        let mut sc = scratch(&mut rng, 8, 3, 1);
        sc.grads = vec![0.0; val.n_params()];
        value_loss_and_grad(&val, &mut sc);
        let g = sc.grads.clone();
        let mut params = val.params().to_vec();
        assert_gradient("param", &mut params, &g, 1e-3, 2e-3, |p| {
            val.params_mut().copy_from_slice(p);
            sc.grads = vec![0.0; val.n_params()];
            value_loss_and_grad(&val, &mut sc) as f64
        });
    }

    #[test]
    fn update_threads_is_not_part_of_the_serialized_config() {
        let c = PpoConfig {
            update_threads: 1,
            ..PpoConfig::default()
        };
        let text = serde_json::to_string(&c).expect("json");
        assert!(!text.contains("update_threads"), "{text}");
        let back: PpoConfig = serde_json::from_str(&text).expect("back");
        assert_eq!(back.update_threads, 2, "read back: the default");
    }

    #[test]
    fn one_thread_or_two_give_the_same_update() {
        let ro = Rollout::synthetic(50, 4, 5, 2, 9);
        let run = |threads| {
            let cfg = PpoConfig {
                hidden: vec![16],
                epochs: 2,
                minibatches: 4,
                update_threads: threads,
                ..PpoConfig::default()
            };
            let mut ppo = Ppo::new(cfg, 5, 2, 3).expect("ppo");
            let st = ppo.update(&ro);
            (
                [st.policy_loss, st.value_loss, st.approx_kl],
                ppo.agent.policy.net.params().to_vec(),
                ppo.agent.value.params().to_vec(),
            )
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a, b);
        assert!(a.0.iter().all(|v| v.is_finite() && *v != 0.0), "{:?}", a.0);
    }

    #[test]
    fn explained_variance_is_one_for_perfect_predictions() {
        let t = [1.0, 2.0, 4.0];
        assert!((explained_variance(&t, &t) - 1.0).abs() < 1e-6);
        assert!(explained_variance(&[0.0; 3], &t).abs() < 1e-6);
    }
}
