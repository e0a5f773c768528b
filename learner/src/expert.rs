//! Experts: PPO on the true reward, deterministic evaluation, and demonstrations.

use crate::agent::Agent;
use crate::error::LearnerError;
use crate::ppo::{Ppo, PpoConfig, PpoStats};
use crate::rollout::{Collector, EpisodeStats, Rollout};
use darl_nn::MlpCache;
use darl_protocol::{FileKind, read_file, write_file};
use darl_sim::{DynamicsParams, EnvBuilder, Task, VecEnv, env_seed};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// How to train an expert.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExpertConfig {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: Task,
    /// PPO rounds (each `ppo.samples_per_iter` env steps).
    pub rounds: u32,
    /// Seed of everything.
    pub seed: u64,
    /// Envs stepped together.
    pub n_envs: usize,
    /// Evaluate the deterministic policy every this many rounds (and at the end).
    pub eval_every: u32,
    /// Episodes per evaluation.
    pub eval_episodes: usize,
    /// PPO hyper-parameters.
    pub ppo: PpoConfig,
}

impl ExpertConfig {
    /// Paper-scale defaults for `task`.
    pub fn new(task: Task, rounds: u32, seed: u64) -> Self {
        Self {
            task,
            rounds,
            seed,
            n_envs: 20,
            eval_every: 10,
            eval_episodes: 5,
            ppo: PpoConfig::default(),
        }
    }
}

/// One line of an expert run's `metrics.jsonl`.
#[derive(Debug, Clone, Serialize)]
pub struct IterLog {
    /// Iteration (1-based).
    pub iteration: u32,
    /// Env steps so far.
    pub env_steps: u64,
    /// Mean return of the stochastic-policy episodes that finished this iteration.
    pub train_return: Option<f64>,
    /// Their mean length.
    pub train_length: Option<f64>,
    /// Deterministic-policy evaluation return, on evaluation iterations.
    pub eval_return: Option<f64>,
    /// Its mean length.
    pub eval_length: Option<f64>,
    /// PPO statistics.
    pub ppo: PpoStats,
    /// Seconds collecting and updating.
    pub collect_seconds: f64,
    /// Seconds in the PPO update.
    pub update_seconds: f64,
}

/// Trains PPO on the true reward; returns the agent with the best deterministic
/// evaluation and the per-iteration log. `on_iter` sees each line as it is made.
pub fn train(
    cfg: &ExpertConfig,
    mut on_iter: impl FnMut(&IterLog),
) -> Result<(Agent, f64, Vec<IterLog>), LearnerError> {
    let task = cfg.task;
    let envs = (0..cfg.n_envs)
        .map(|_| EnvBuilder::new(task).build())
        .collect::<Result<Vec<_>, _>>()?;
    let mut collector = Collector::new(VecEnv::new(envs)?, cfg.seed)?;
    let mut ppo = Ppo::new(cfg.ppo.clone(), task.obs_dim(), task.act_dim(), cfg.seed)?;
    let steps = cfg.ppo.samples_per_iter.div_ceil(cfg.n_envs);
    let mut ro = Rollout::default();
    let mut logs = Vec::new();
    let (mut best, mut best_return) = (ppo.agent.clone(), f64::NEG_INFINITY);
    for it in 1..=cfg.rounds {
        let t0 = Instant::now();
        let ep = collector.collect(&ppo.agent.policy, &ppo.agent.obs_norm, steps, &mut ro)?;
        let t1 = Instant::now();
        let stats = ppo.update(&ro);
        let t2 = Instant::now();
        let eval = if it % cfg.eval_every.max(1) == 0 || it == cfg.rounds {
            let e = evaluate(
                &ppo.agent,
                task,
                &[DynamicsParams::default()],
                cfg.eval_episodes,
                cfg.seed.wrapping_add(1_000_003),
            )?;
            let r = e.mean_return().unwrap_or(f64::NEG_INFINITY);
            if r > best_return {
                best_return = r;
                best = ppo.agent.clone();
            }
            Some(e)
        } else {
            None
        };
        let log = IterLog {
            iteration: it,
            env_steps: it as u64 * (steps * cfg.n_envs) as u64,
            train_return: ep.mean_return(),
            train_length: ep.mean_length(),
            eval_return: eval.as_ref().and_then(|e| e.mean_return()),
            eval_length: eval.as_ref().and_then(|e| e.mean_length()),
            ppo: stats,
            collect_seconds: (t1 - t0).as_secs_f64(),
            update_seconds: (t2 - t1).as_secs_f64(),
        };
        on_iter(&log);
        logs.push(log);
    }
    Ok((best, best_return, logs))
}

/// Deterministic-policy episodes; episode `i` runs in env `i % params.len()` with
/// dynamics `params[..]`, seeded from `(seed, i)`.
pub fn evaluate(
    agent: &Agent,
    task: Task,
    params: &[DynamicsParams],
    episodes: usize,
    seed: u64,
) -> Result<EpisodeStats, LearnerError> {
    let mut res = EpisodeStats::default();
    let mut cache = MlpCache::default();
    let mut norm = Vec::new();
    let mut obs = vec![0.0; task.obs_dim()];
    let mut act = vec![0.0; task.act_dim()];
    let mut envs = params
        .iter()
        .map(|p| EnvBuilder::new(task).dynamics(p.clone()).build())
        .collect::<Result<Vec<_>, _>>()?;
    if envs.is_empty() {
        return Err(LearnerError::Mismatch(
            "evaluation needs at least one env".into(),
        ));
    }
    for i in 0..episodes {
        let n_envs = envs.len();
        let env = &mut envs[i % n_envs];
        env.reset(env_seed(seed, i), &mut obs)?;
        let (mut ret, mut len) = (0.0f64, 0u32);
        loop {
            agent.act_deterministic(&obs, 1, &mut cache, &mut norm, &mut act);
            let out = env.step(&act, &mut obs)?;
            ret += out.reward as f64;
            len += 1;
            if out.terminated || out.truncated {
                break;
            }
        }
        res.returns.push(ret);
        res.lengths.push(len);
    }
    Ok(res)
}

/// Expert demonstrations: whole deterministic-policy episodes, concatenated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Demos {
    /// Task name.
    pub task: String,
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub act_dim: usize,
    /// `[N, obs_dim]` observations.
    pub obs: Vec<f32>,
    /// `[N, act_dim]` actions (the policy means, as the env received them).
    pub acts: Vec<f32>,
    /// `[N, obs_dim]` next observations.
    pub next_obs: Vec<f32>,
    /// `[N]` rewards.
    pub rews: Vec<f32>,
    /// `[N]` terminal flags.
    pub terminated: Vec<bool>,
    /// `[N]` truncation flags.
    pub truncated: Vec<bool>,
    /// Per-episode returns.
    pub episode_returns: Vec<f64>,
    /// Per-episode lengths (episodes are stored back to back).
    pub episode_lengths: Vec<u32>,
    /// Seed of the episodes.
    pub seed: u64,
    /// Git commit of the code that made them.
    pub commit: String,
    /// The command that made them.
    pub command: String,
}

impl Demos {
    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.rews.len()
    }
    /// Whether there are no transitions.
    pub fn is_empty(&self) -> bool {
        self.rews.is_empty()
    }
    /// Saves with the codec's header and checksum.
    pub fn save(&self, path: &Path) -> Result<(), LearnerError> {
        Ok(write_file(path, FileKind::Demos, self)?)
    }
    /// Loads and checks a demo file.
    pub fn load(path: &Path) -> Result<Self, LearnerError> {
        let d: Self = read_file(path, FileKind::Demos)?;
        let n = d.rews.len();
        let ok = d.obs_dim > 0
            && d.act_dim > 0
            && d.episode_returns.len() == d.episode_lengths.len()
            && d.obs.len() == n * d.obs_dim
            && d.next_obs.len() == n * d.obs_dim
            && d.acts.len() == n * d.act_dim
            && d.terminated.len() == n
            && d.truncated.len() == n
            && d.episode_lengths.iter().map(|&l| l as usize).sum::<usize>() == n;
        if !ok {
            return Err(LearnerError::Mismatch(format!(
                "{}: demo arrays have inconsistent lengths (or a width of 0)",
                path.display()
            )));
        }
        Ok(d)
    }
}

/// Records `episodes` deterministic-policy episodes of the original task.
pub fn collect_demos(
    agent: &Agent,
    task: Task,
    episodes: usize,
    seed: u64,
    commit: &str,
    command: &str,
) -> Result<Demos, LearnerError> {
    let (od, ad) = (task.obs_dim(), task.act_dim());
    let mut d = Demos {
        task: task.name().into(),
        obs_dim: od,
        act_dim: ad,
        obs: Vec::new(),
        acts: Vec::new(),
        next_obs: Vec::new(),
        rews: Vec::new(),
        terminated: Vec::new(),
        truncated: Vec::new(),
        episode_returns: Vec::new(),
        episode_lengths: Vec::new(),
        seed,
        commit: commit.into(),
        command: command.into(),
    };
    let mut env = EnvBuilder::new(task).build()?;
    let mut cache = MlpCache::default();
    let mut norm = Vec::new();
    let (mut obs, mut next) = (vec![0.0; od], vec![0.0; od]);
    let mut act = vec![0.0; ad];
    for i in 0..episodes {
        env.reset(env_seed(seed, i), &mut obs)?;
        let (mut ret, mut len) = (0.0, 0);
        loop {
            agent.act_deterministic(&obs, 1, &mut cache, &mut norm, &mut act);
            act.iter_mut().for_each(|a| *a = a.clamp(-1.0, 1.0));
            let out = env.step(&act, &mut next)?;
            d.obs.extend_from_slice(&obs);
            d.acts.extend_from_slice(&act);
            d.next_obs.extend_from_slice(&next);
            d.rews.push(out.reward);
            d.terminated.push(out.terminated);
            d.truncated.push(out.truncated);
            ret += out.reward as f64;
            len += 1;
            std::mem::swap(&mut obs, &mut next);
            if out.terminated || out.truncated {
                break;
            }
        }
        d.episode_returns.push(ret);
        d.episode_lengths.push(len);
    }
    Ok(d)
}
