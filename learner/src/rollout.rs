//! On-policy rollouts: the `[T, N]` buffer PPO learns from, and the collector that
//! fills it from a [`VecEnv`] with a policy and the normalizer it reads through.
//!
//! The collector needs no value function: values are the learner's business
//! ([`crate::Ppo::update`]), so an actor process can run this same code with only
//! the policy it received.

use darl_nn::{GaussianPolicy, MlpCache, RunningNorm};
use darl_sim::VecEnv;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// One rollout of `steps` × `n_envs` transitions, time-major (`k = t * n_envs + i`).
#[derive(Debug, Clone, Default)]
pub struct Rollout {
    /// Envs per step.
    pub n_envs: usize,
    /// Steps per env.
    pub steps: usize,
    /// `[T·N, obs_dim]` raw observations `s`.
    pub obs: Vec<f32>,
    /// `[T·N, obs_dim]` raw next observations `s'` (the final one when an episode ended).
    pub next_obs: Vec<f32>,
    /// `[T·N, obs_dim]` observations normalized by the agent at collection time.
    pub obs_norm: Vec<f32>,
    /// `[T·N, act_dim]` actions as sampled (before the env clips them).
    pub actions: Vec<f32>,
    /// `[T·N]` log π_old(a|s).
    pub logp: Vec<f32>,
    /// `[T·N]` true env rewards.
    pub rewards: Vec<f32>,
    /// `[T·N]` terminal transition flags.
    pub terminated: Vec<bool>,
    /// `[T·N]` episode ended here (terminated or truncated).
    pub done: Vec<bool>,
}

impl Rollout {
    /// A rollout of made-up transitions (for tests and benchmarks): uniform
    /// observations and actions in [-1, 1], rewards in [0, 1], log-probs near a
    /// unit Gaussian's, an episode ending every 100 steps (terminated every 300th).
    pub fn synthetic(
        steps: usize,
        n_envs: usize,
        obs_dim: usize,
        act_dim: usize,
        seed: u64,
    ) -> Self {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut ro = Rollout::default();
        ro.resize(steps, n_envs, obs_dim, act_dim);
        for v in [&mut ro.obs, &mut ro.next_obs, &mut ro.actions] {
            v.iter_mut().for_each(|x| *x = rng.random_range(-1.0..1.0));
        }
        ro.obs_norm.clone_from(&ro.obs);
        ro.logp
            .iter_mut()
            .for_each(|x| *x = rng.random_range(-1.5..-0.5) * act_dim as f32);
        ro.rewards
            .iter_mut()
            .for_each(|x| *x = rng.random_range(0.0..1.0));
        for (k, (d, t)) in ro.done.iter_mut().zip(&mut ro.terminated).enumerate() {
            let step = k / n_envs.max(1);
            *d = step % 100 == 99;
            *t = step % 300 == 299;
        }
        ro
    }

    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Sizes every array for `steps` × `n_envs` transitions.
    pub fn resize(&mut self, steps: usize, n_envs: usize, obs_dim: usize, act_dim: usize) {
        let total = steps * n_envs;
        self.n_envs = n_envs;
        self.steps = steps;
        for (v, w) in [
            (&mut self.obs, obs_dim),
            (&mut self.next_obs, obs_dim),
            (&mut self.obs_norm, obs_dim),
            (&mut self.actions, act_dim),
        ] {
            v.resize(total * w, 0.0);
        }
        self.logp.resize(total, 0.0);
        self.rewards.resize(total, 0.0);
        self.terminated.resize(total, false);
        self.done.resize(total, false);
    }

    /// Whether the rollout is empty.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }
}

/// Returns and lengths of finished episodes (of a collection or an evaluation).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct EpisodeStats {
    /// Returns of finished episodes (true reward).
    pub returns: Vec<f64>,
    /// Their lengths.
    pub lengths: Vec<u32>,
}

impl EpisodeStats {
    /// Mean return, or None when no episode finished.
    pub fn mean_return(&self) -> Option<f64> {
        (!self.returns.is_empty())
            .then(|| self.returns.iter().sum::<f64>() / self.returns.len() as f64)
    }
    /// Population standard deviation of the return, or None when no episode finished.
    pub fn std_return(&self) -> Option<f64> {
        let m = self.mean_return()?;
        let var =
            self.returns.iter().map(|r| (r - m).powi(2)).sum::<f64>() / self.returns.len() as f64;
        Some(var.sqrt())
    }
    /// Mean length, or None when no episode finished.
    pub fn mean_length(&self) -> Option<f64> {
        (!self.lengths.is_empty()).then(|| {
            self.lengths.iter().map(|&l| l as f64).sum::<f64>() / self.lengths.len() as f64
        })
    }
}

/// A [`Collector`]'s state between rounds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CollectorState {
    /// Every env's replayable episode.
    pub venv: darl_sim::VecEnvSnapshot,
    /// Action-noise RNG.
    pub rng: darl_sim::RngState,
}

/// Steps a vector env with an agent's stochastic policy.
pub struct Collector {
    venv: VecEnv,
    rng: ChaCha8Rng,
    pi_cache: MlpCache,
    norm_buf: Vec<f32>,
    act_buf: Vec<f32>,
    logp_buf: Vec<f32>,
}

impl Collector {
    /// Resets `venv` with `seed`; action noise is drawn from a stream of the same seed.
    pub fn new(mut venv: VecEnv, seed: u64) -> Result<Self, darl_sim::SimError> {
        venv.reset(seed)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(11);
        Ok(Self {
            venv,
            rng,
            pi_cache: MlpCache::default(),
            norm_buf: Vec::new(),
            act_buf: Vec::new(),
            logp_buf: Vec::new(),
        })
    }

    /// The envs' episodes and the action-noise RNG position (for checkpoints).
    pub fn snapshot(&self) -> Result<CollectorState, darl_sim::SimError> {
        Ok(CollectorState {
            venv: self.venv.snapshot()?,
            rng: darl_sim::RngState::of(&self.rng),
        })
    }

    /// Continues exactly from a [`Collector::snapshot`] of the same envs.
    pub fn restore(&mut self, s: &CollectorState) -> Result<(), darl_sim::SimError> {
        self.venv.restore(&s.venv)?;
        self.rng = s.rng.to_rng();
        Ok(())
    }

    /// The vector env.
    pub fn venv(&self) -> &VecEnv {
        &self.venv
    }

    /// Collects `steps` steps of every env into `out`, acting with `policy` on
    /// observations normalized by `obs_norm`.
    pub fn collect(
        &mut self,
        policy: &GaussianPolicy,
        obs_norm: &RunningNorm,
        steps: usize,
        out: &mut Rollout,
    ) -> Result<EpisodeStats, darl_sim::SimError> {
        let task = self.venv.task();
        let (n, od, ad) = (self.venv.len(), task.obs_dim(), task.act_dim());
        out.resize(steps, n, od, ad);
        self.norm_buf.resize(n * od, 0.0);
        self.act_buf.resize(n * ad, 0.0);
        self.logp_buf.resize(n, 0.0);
        let mut stats = EpisodeStats::default();

        for t in 0..steps {
            let rows = t * n..(t + 1) * n;
            let obs = self.venv.obs();
            obs_norm.normalize(obs, &mut self.norm_buf);
            out.obs[rows.start * od..rows.end * od].copy_from_slice(obs);
            out.obs_norm[rows.start * od..rows.end * od].copy_from_slice(&self.norm_buf);
            policy.sample(
                &self.norm_buf,
                n,
                &mut self.pi_cache,
                &mut self.rng,
                &mut self.act_buf,
                &mut self.logp_buf,
            );
            out.actions[rows.start * ad..rows.end * ad].copy_from_slice(&self.act_buf);
            out.logp[rows.clone()].copy_from_slice(&self.logp_buf);

            self.venv.step(&self.act_buf)?;
            out.rewards[rows.clone()].copy_from_slice(self.venv.rewards());
            for i in 0..n {
                let k = t * n + i;
                out.terminated[k] = self.venv.terminated()[i];
                out.done[k] = self.venv.done(i);
                let src = if out.done[k] {
                    self.venv.final_obs()
                } else {
                    self.venv.obs()
                };
                out.next_obs[k * od..(k + 1) * od].copy_from_slice(&src[i * od..(i + 1) * od]);
                if let Some((r, l)) = self.venv.finished_episode(i) {
                    stats.returns.push(r as f64);
                    stats.lengths.push(l);
                }
            }
        }
        Ok(stats)
    }
}
