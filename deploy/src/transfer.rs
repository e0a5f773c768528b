//! `darl transfer`: a fresh PPO policy trained from scratch in the 20-env transfer
//! task (the paper's Appendix B.2, ξ = 1.5) on a frozen learned reward, served by a reward server on the
//! run's bus, or on the true reward (the oracle). Each round logs the returns of the
//! episodes that ended under both rewards; they give `J^r` and `J^r̂` per window of
//! at least 10,000 env steps, the reward consistency (Eq. 12), and a final
//! deterministic evaluation in the same 20 envs.

use crate::consistency::{Window, reward_consistency, windows};
use crate::launch::{RunOptions, Topology};
use crate::plot::{Series, lines};
use anyhow::{Context, Result};
use darl_learner::{Agent, EpisodeStats, RoundReturns};
use darl_protocol::record::Payloads;
use darl_sim::{Perturb, Task, TransferTask};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// The reward a transfer run trains on.
#[derive(Debug, Clone, PartialEq)]
pub enum RewardSource {
    /// The env's own reward (the oracle).
    True,
    /// A reward ensemble file, served by a reward server.
    Ensemble(PathBuf),
}

impl FromStr for RewardSource {
    type Err = std::convert::Infallible;
    /// `true`, or the path of a `reward.ensemble`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(if s == "true" {
            Self::True
        } else {
            Self::Ensemble(s.into())
        })
    }
}

impl std::fmt::Display for RewardSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::True => f.write_str("true"),
            Self::Ensemble(p) => write!(f, "{}", p.display()),
        }
    }
}

/// A transfer run.
#[derive(Debug, Clone)]
pub struct TransferConfig {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: Task,
    /// What the 20 envs perturb: none, gravity, dof_damping, gravity+dof_damping.
    pub perturb: String,
    /// Reward PPO trains on.
    pub reward: RewardSource,
    /// PPO rounds `B` (each `actors × envs × steps` samples).
    pub rounds: u32,
    /// Seed of the policy and of the transfer task's 20-env draw.
    pub seed: u64,
    /// Samples per round (10,000 in the paper), spread over the 20 envs.
    pub samples_per_round: usize,
    /// Fewest finished-episode steps behind each `J` estimate (10,000 in the paper).
    pub window_steps: u64,
    /// Deterministic evaluation episodes of the final policy in each of the 20 envs.
    pub eval_episodes_per_env: usize,
}

impl TransferConfig {
    /// The paper's shape: 10,000 samples per round, `J` from at least 10,000 steps.
    pub fn new(task: Task, perturb: &str, reward: RewardSource, rounds: u32, seed: u64) -> Self {
        Self {
            task,
            perturb: perturb.into(),
            reward,
            rounds,
            seed,
            samples_per_round: 10_000,
            window_steps: 10_000,
            eval_episodes_per_env: 1,
        }
    }

    /// The bus run: 2 actors × 10 envs, the 20 envs of the transfer task.
    pub fn topology(&self) -> Result<Topology> {
        let actors = 2;
        let envs = darl_sim::TRANSFER_ENVS / actors;
        let steps = self.samples_per_round.div_ceil(actors * envs).max(1);
        let mut t = Topology::new(self.task, actors, envs, steps, self.rounds);
        t.seed = self.seed;
        t.perturb = self.perturb.parse()?;
        t.checkpoint_every = (self.rounds / 5).max(1);
        if let RewardSource::Ensemble(p) = &self.reward {
            t.reward_ensemble = Some(p.clone());
        }
        t.validate()?;
        Ok(t)
    }
}

/// What a transfer run leaves in `transfer.json` (and prints last).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TransferReport {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: String,
    /// Perturbation of the 20 envs.
    pub perturb: String,
    /// `true` or the ensemble file.
    pub reward: String,
    /// Members of the ensemble (None for the true reward).
    pub members: Option<usize>,
    /// The ensemble's [`digest`](darl_reward::Ensemble::digest): which reward this
    /// was, wherever its file is now (None for the true reward and in runs made
    /// before runs recorded it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward_digest: Option<String>,
    /// Random seed (envs, networks, samples).
    pub seed: u64,
    /// PPO rounds.
    pub rounds: u32,
    /// Env steps of training.
    pub env_steps: u64,
    /// Fewest finished-episode steps behind each `J`.
    pub window_steps: u64,
    /// `J^r` and `J^r̂` per window, in training order.
    pub windows: Vec<Window>,
    /// Reward consistency (Eq. 12) over the windows.
    pub rc: Option<f64>,
    /// Mean true return of the final policy (deterministic) over the 20 envs.
    pub final_return: f64,
    /// Its standard error over the episodes.
    pub final_return_se: f64,
    /// The episodes' returns (episode `i` in env `i % 20`).
    pub final_returns: Vec<f64>,
    /// Whether the recording passed its audit.
    pub audit_ok: Option<bool>,
    /// Wall-clock seconds (of this invocation).
    pub seconds: f64,
    /// PPO rounds this invocation ran (fewer than `rounds` when it resumed from a
    /// checkpoint; None in files written before it was recorded).
    #[serde(default)]
    pub rounds_run: Option<u32>,
    /// Commit of the binary that made it (None in files written before it was recorded).
    #[serde(default)]
    pub commit: Option<String>,
}

/// Deterministic episodes of `agent` in the transfer task's 20 envs (episode `i` in
/// env `i % 20`): the evaluation of every method, and the "transferred policy".
pub fn evaluate_in_transfer(
    agent: &Agent,
    task: Task,
    perturb: &str,
    seed: u64,
    episodes_per_env: usize,
) -> Result<EpisodeStats> {
    let p: Perturb = perturb.parse()?;
    let params = if p == Perturb::NONE {
        vec![darl_sim::DynamicsParams::default(); darl_sim::TRANSFER_ENVS]
    } else {
        TransferTask::new(task, p, seed).sample()?
    };
    let n = params.len() * episodes_per_env.max(1);
    Ok(darl_learner::expert::evaluate(
        agent,
        task,
        &params,
        n,
        seed.wrapping_add(1_000_003),
    )?)
}

/// Mean and standard error of the mean (NaN, written as JSON null, from one value).
pub fn mean_se(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = xs.iter().sum::<f64>() / n;
    if xs.len() < 2 {
        return (m, f64::NAN);
    }
    let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Reads the per-round returns of a run folder's `metrics.jsonl`.
pub fn round_returns(out: &Path) -> Result<Vec<(u64, RoundReturns)>> {
    let path = out.join("metrics.jsonl");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    text.lines()
        .enumerate()
        .map(|(i, l)| {
            let v: serde_json::Value = serde_json::from_str(l)
                .with_context(|| format!("{} line {}", path.display(), i + 1))?;
            let steps = v["env_steps"]
                .as_u64()
                .with_context(|| format!("{} line {}: no env_steps", path.display(), i + 1))?;
            let r: RoundReturns = serde_json::from_value(v["returns"].clone())
                .with_context(|| format!("{} line {}: no returns", path.display(), i + 1))?;
            Ok((steps, r))
        })
        .collect()
}

/// Runs it into `out`; an interrupted run of the same topology resumes from its last
/// checkpoint. Writes `transfer.json` and `learning_curve.png`. `payloads`: what its
/// recording keeps of the trajectories and reward queries.
pub fn run(
    cfg: &TransferConfig,
    out: &Path,
    progress: bool,
    payloads: Payloads,
) -> Result<TransferReport> {
    let t0 = std::time::Instant::now();
    let topo = cfg.topology()?;
    let _lock = crate::launch::RunLock::acquire(out)?;
    let report_path = out.join("transfer.json");
    let _ = std::fs::remove_file(&report_path);
    let resume = crate::launch::resumable(&topo, out);
    let from = if resume {
        darl_learner::checkpoint::latest_complete(&darl_learner::checkpoint::dir(out), topo.actors)
            .unwrap_or(0)
    } else {
        0
    };
    let summary = crate::launch::run_locked(
        &topo,
        out,
        RunOptions {
            progress,
            resume,
            payloads,
            ..RunOptions::default()
        },
    )?;
    let rounds = round_returns(out)?;
    let w = windows(&rounds, cfg.window_steps);
    let policy = darl_learner::PolicyFile::load(&out.join("policy.bin"))
        .with_context(|| format!("reading the trained policy in {}", out.display()))?;
    let eval = evaluate_in_transfer(
        &policy.agent,
        cfg.task,
        &cfg.perturb,
        cfg.seed,
        cfg.eval_episodes_per_env,
    )?;
    let (final_return, final_return_se) = mean_se(&eval.returns);
    let (members, reward_digest) = match &cfg.reward {
        RewardSource::True => (None, None),
        RewardSource::Ensemble(p) => {
            let e = darl_reward::Ensemble::load(p)?;
            (Some(e.len()), Some(e.digest()?))
        }
    };
    let report = TransferReport {
        task: cfg.task.name().into(),
        perturb: cfg.perturb.clone(),
        reward: cfg.reward.to_string(),
        members,
        reward_digest,
        seed: cfg.seed,
        rounds: cfg.rounds,
        env_steps: rounds.last().map_or(0, |r| r.0),
        window_steps: cfg.window_steps,
        rc: reward_consistency(&w),
        windows: w,
        final_return,
        final_return_se,
        final_returns: eval.returns,
        audit_ok: summary.audit.as_ref().map(|a| a.ok),
        seconds: t0.elapsed().as_secs_f64(),
        rounds_run: Some(cfg.rounds.saturating_sub(from)),
        commit: Some(crate::COMMIT.into()),
    };
    plot_run(&report, &out.join("learning_curve.png"))?;
    crate::write_json(&report_path, &report)?;
    Ok(report)
}

/// `(min, max)` of `ys` (`(inf, -inf)` when empty).
pub fn range(ys: impl IntoIterator<Item = f64>) -> (f64, f64) {
    ys.into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        })
}

/// The paper's normalization of final returns over the methods of one task: the
/// best method 1, the worst 0 (all 1 where every method ends equal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BestWorst {
    lo: f64,
    hi: f64,
}

impl BestWorst {
    /// The scale of the returns `ys`.
    pub fn of(ys: impl IntoIterator<Item = f64>) -> Self {
        let (lo, hi) = range(ys);
        Self { lo, hi }
    }

    /// `y` on it: `(y - worst) / (best - worst)`.
    pub fn value(&self, y: f64) -> f64 {
        if self.hi > self.lo {
            (y - self.lo) / (self.hi - self.lo)
        } else {
            1.0
        }
    }

    /// A standard error on the same scale (none where every method ends equal).
    pub fn se(&self, se: f64) -> Option<f64> {
        (self.hi > self.lo).then(|| se / (self.hi - self.lo))
    }
}

/// Min-max normalizes `ys` to [0, 1] (flat series map to 0.5).
pub fn normalized(ys: &[f64]) -> Vec<f64> {
    let (lo, hi) = range(ys.iter().copied());
    ys.iter()
        .map(|&y| if hi > lo { (y - lo) / (hi - lo) } else { 0.5 })
        .collect()
}

fn plot_run(r: &TransferReport, path: &Path) -> Result<()> {
    let x: Vec<f64> = r.windows.iter().map(|w| w.env_steps as f64).collect();
    let jt: Vec<f64> = r.windows.iter().map(|w| w.true_return).collect();
    let jl: Vec<f64> = r.windows.iter().map(|w| w.learned_return).collect();
    let zip = |ys: Vec<f64>| x.iter().copied().zip(ys).collect::<Vec<_>>();
    let rc = r.rc.map_or("n/a".into(), |v| format!("{v:.2}"));
    lines(
        path,
        &format!(
            "{} {}: fresh PPO on reward {} (seed {}), RC {rc}",
            r.task,
            r.perturb,
            Path::new(&r.reward)
                .parent()
                .and_then(|p| p.file_name())
                .map_or(r.reward.clone(), |n| n.to_string_lossy().to_string()),
            r.seed
        ),
        "env steps",
        "return, normalized to [0, 1] over the run",
        &[
            Series {
                label: "true return J^r",
                points: zip(normalized(&jt)),
            },
            Series {
                label: "learned-reward return J^r_hat",
                points: zip(normalized(&jl)),
            },
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_normalized_and_mean_se() {
        assert_eq!(range([3.0, -1.0, 2.0]), (-1.0, 3.0));
        assert_eq!(range([]), (f64::INFINITY, f64::NEG_INFINITY));
        assert_eq!(normalized(&[1.0, 3.0, 2.0]), vec![0.0, 1.0, 0.5]);
        assert_eq!(normalized(&[4.0, 4.0]), vec![0.5, 0.5]);
        // The paper's: best 1, worst 0, the se on the same scale.
        let b = BestWorst::of([200.0, -100.0, 500.0]);
        assert_eq!(
            [b.value(500.0), b.value(-100.0), b.value(200.0)],
            [1.0, 0.0, 0.5]
        );
        assert_eq!(b.se(60.0), Some(0.1));
        let flat = BestWorst::of([7.0, 7.0]);
        assert_eq!((flat.value(7.0), flat.se(1.0)), (1.0, None));
        let (m, se) = mean_se(&[1.0, 3.0]);
        assert_eq!(m, 2.0);
        assert!((se - 1.0).abs() < 1e-12, "{se}");
        assert!(mean_se(&[5.0]).1.is_nan());
    }
}
