//! `darl rollout`: run episodes of a built-in policy and summarize their returns.

use crate::policy::{Actor, PolicySpec};
use anyhow::{Context, Result};
use darl_sim::{DampingScale, DynamicsParams, EnvBuilder, Task, env_seed};
use serde::Serialize;
use std::io::Write as _;

/// What to roll out.
#[derive(Debug, Clone)]
pub struct RolloutConfig {
    /// Task name.
    pub task: Task,
    /// Action source.
    pub policy: PolicySpec,
    /// Number of episodes.
    pub episodes: usize,
    /// Seed of episode `i` is derived from `(seed, i)`.
    pub seed: u64,
    /// Dynamics of the env.
    pub dynamics: DynamicsParams,
    /// Multiplier on the task's reset noise (1: Gymnasium's; 0: the exact initial state).
    pub reset_noise: f32,
    /// A CSV file to write every step into: `episode,t,obs_0..,act_0..,reward,terminated,truncated`
    /// (`obs` is the observation the action was taken in, `act` the action as given).
    pub trace: Option<std::path::PathBuf>,
}

/// The summary `rollout` prints as its last line.
#[derive(Debug, Clone, Serialize)]
pub struct RolloutSummary {
    /// Task name.
    pub task: String,
    /// Policy name.
    pub policy: String,
    /// Episodes run.
    pub episodes: usize,
    /// Random seed (envs, networks, samples).
    pub seed: u64,
    /// Gravity multiplier used.
    pub gravity_scale: f32,
    /// Damping multiplier used.
    pub damping_scale: DampingScale,
    /// Mean episode return.
    pub mean_return: f64,
    /// Standard deviation of the episode return.
    pub std_return: f64,
    /// Mean episode length.
    pub mean_length: f64,
    /// Episodes that ended in a terminal state.
    pub terminated: usize,
    /// Episodes that hit the step limit.
    pub truncated: usize,
    /// Per-episode returns.
    pub returns: Vec<f64>,
    /// Per-episode lengths.
    pub lengths: Vec<u32>,
}

/// Runs the episodes one after another.
pub fn run(cfg: &RolloutConfig) -> Result<RolloutSummary> {
    anyhow::ensure!(cfg.episodes > 0, "--episodes must be at least 1");
    let mut env = EnvBuilder::new(cfg.task)
        .dynamics(cfg.dynamics.clone())
        .reset_noise(cfg.reset_noise)
        .build()
        .context("building the env")?;
    let (od, ad) = (cfg.task.obs_dim(), cfg.task.act_dim());
    let mut trace = match &cfg.trace {
        Some(p) => {
            let f =
                std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?;
            let mut w = std::io::BufWriter::new(f);
            let cols: Vec<String> = (0..od)
                .map(|i| format!("obs_{i}"))
                .chain((0..ad).map(|i| format!("act_{i}")))
                .collect();
            writeln!(
                w,
                "episode,t,{},reward,terminated,truncated",
                cols.join(",")
            )?;
            Some(w)
        }
        None => None,
    };
    let mut actor = Actor::new(&cfg.policy, cfg.task, cfg.seed)?;
    let mut obs = vec![0.0; cfg.task.obs_dim()];
    let mut act = vec![0.0; cfg.task.act_dim()];
    let mut stats = darl_learner::EpisodeStats::default();
    let (mut terminated, mut truncated) = (0, 0);
    for ep in 0..cfg.episodes {
        env.reset(env_seed(cfg.seed, ep), &mut obs)?;
        let (mut ret, mut len) = (0.0f64, 0u32);
        loop {
            actor.act(&obs, &mut act);
            let before = trace.is_some().then(|| obs.clone());
            let out = env.step(&act, &mut obs)?;
            if let (Some(w), Some(o)) = (trace.as_mut(), before) {
                let row: Vec<String> = o.iter().chain(&act).map(|v| v.to_string()).collect();
                writeln!(
                    w,
                    "{ep},{len},{},{},{},{}",
                    row.join(","),
                    out.reward,
                    out.terminated as u8,
                    out.truncated as u8
                )?;
            }
            ret += out.reward as f64;
            len += 1;
            if out.terminated || out.truncated {
                terminated += out.terminated as usize;
                truncated += out.truncated as usize;
                break;
            }
        }
        tracing::debug!(episode = ep, ret, len, "episode done");
        stats.returns.push(ret);
        stats.lengths.push(len);
    }
    if let Some(mut w) = trace {
        w.flush()?;
    }
    Ok(RolloutSummary {
        task: cfg.task.name().into(),
        policy: cfg.policy.name(),
        episodes: cfg.episodes,
        seed: cfg.seed,
        gravity_scale: cfg.dynamics.gravity_scale,
        damping_scale: cfg.dynamics.damping_scale.clone(),
        // `episodes > 0` was checked above, so every statistic exists.
        mean_return: stats.mean_return().unwrap_or(f64::NAN),
        std_return: stats.std_return().unwrap_or(f64::NAN),
        mean_length: stats.mean_length().unwrap_or(f64::NAN),
        terminated,
        truncated,
        returns: stats.returns,
        lengths: stats.lengths,
    })
}
