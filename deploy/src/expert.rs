//! `darl expert`: PPO on the true reward, in one process; writes the policy, the
//! per-iteration metrics and a learning curve into the run folder.

use crate::plot::{Series, lines};
use anyhow::{Context, Result};
use darl_learner::expert::{ExpertConfig, IterLog, train};
use darl_learner::{PolicyFile, Provenance};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What `expert` prints last.
#[derive(Debug, Serialize)]
pub struct ExpertSummary {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: String,
    /// PPO rounds trained.
    pub rounds: u32,
    /// Env steps trained.
    pub env_steps: u64,
    /// Best deterministic evaluation return (the saved policy's).
    pub best_eval_return: f64,
    /// Last deterministic evaluation return.
    pub last_eval_return: Option<f64>,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// The saved policy.
    pub policy: String,
}

/// Trains and writes `policy.bin`, `metrics.jsonl`, `config.json`, `learning_curve.png` to `out`.
pub fn run(cfg: &ExpertConfig, out: &Path, command: &str) -> Result<ExpertSummary> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    std::fs::write(out.join("config.json"), serde_json::to_string_pretty(cfg)?)?;
    let metrics_path = out.join("metrics.jsonl");
    let mut metrics = std::fs::File::create(&metrics_path)
        .with_context(|| format!("creating {}", metrics_path.display()))?;
    let bar = indicatif::ProgressBar::new(cfg.rounds as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} it  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let t0 = std::time::Instant::now();
    let mut write_err = None;
    let (agent, best, logs) = train(cfg, |l: &IterLog| {
        if let Err(e) = serde_json::to_string(l)
            .map_err(anyhow::Error::from)
            .and_then(|s| Ok(writeln!(metrics, "{s}")?))
        {
            write_err.get_or_insert(e);
        }
        let sps = l.env_steps as f64 / t0.elapsed().as_secs_f64();
        bar.set_message(format!(
            "return {:.0}  eval {}  {:.0} steps/s",
            l.train_return.unwrap_or(f64::NAN),
            l.eval_return.map_or("-".into(), |r| format!("{r:.0}")),
            sps
        ));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    if let Some(e) = write_err {
        return Err(e.context("writing metrics.jsonl"));
    }
    let last = logs.last();
    let env_steps = last.map_or(0, |l| l.env_steps);
    let policy_path = out.join("policy.bin");
    PolicyFile {
        task: cfg.task.name().into(),
        obs_dim: cfg.task.obs_dim(),
        act_dim: cfg.task.act_dim(),
        agent,
        provenance: Provenance {
            command: command.into(),
            seed: cfg.seed,
            iterations: cfg.rounds,
            env_steps,
            commit: git_commit(),
        },
    }
    .save(&policy_path)?;
    let steps = |l: &IterLog| l.env_steps as f64;
    lines(
        &out.join("learning_curve.png"),
        &format!("{}: PPO on the true reward (seed {})", cfg.task, cfg.seed),
        "env steps",
        "episode return",
        &[
            Series {
                label: "stochastic policy (training episodes)",
                points: logs
                    .iter()
                    .filter_map(|l| l.train_return.map(|r| (steps(l), r)))
                    .collect(),
            },
            Series {
                label: "deterministic policy (evaluation)",
                points: logs
                    .iter()
                    .filter_map(|l| l.eval_return.map(|r| (steps(l), r)))
                    .collect(),
            },
        ],
    )?;
    Ok(ExpertSummary {
        task: cfg.task.name().into(),
        rounds: cfg.rounds,
        env_steps,
        best_eval_return: best,
        last_eval_return: last.and_then(|l| l.eval_return),
        seconds: t0.elapsed().as_secs_f64(),
        policy: policy_path.display().to_string(),
    })
}

/// The current git commit, or "unknown" outside a checkout.
pub fn git_commit() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

/// The default run folder of an expert run.
pub fn default_out(task: &str, seed: u64) -> PathBuf {
    PathBuf::from(format!("runs/expert-{task}-s{seed}"))
}

/// Sizes of a run: `tiny` for tests and smoke checks (1,000 samples per round),
/// `paper` for the paper's 10,000 samples per round.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
pub enum Scale {
    /// 1,000 samples per round, 8 rounds by default.
    Tiny,
    /// 10,000 samples per round, 100 rounds by default.
    Paper,
}

impl Scale {
    /// (envs per actor, steps per env) for `actors` actors, and the default rounds.
    pub fn shape(self, actors: usize) -> (usize, usize, u32) {
        let (samples, rounds): (usize, u32) = match self {
            Self::Tiny => (1_000, 8),
            Self::Paper => (10_000, 100),
        };
        // Keep 20 envs in all when possible (the paper's vector env), else 4 per actor.
        let envs = match self {
            Self::Tiny => 4,
            Self::Paper => (20 / actors).max(1),
        };
        (envs, samples.div_ceil(actors * envs), rounds)
    }
}

/// The bus path of `darl expert`: learner + actors + recorder through `darl run`,
/// checkpoints every `eval_every` rounds; afterwards each checkpoint's policy is
/// evaluated and the best becomes `policy.bin` (as the in-process trainer does).
/// `resume`: continue the run in `out` from its newest checkpoint.
pub fn run_bus(
    topo: &crate::launch::Topology,
    eval_episodes: usize,
    out: &Path,
    progress: bool,
    command: &str,
    resume: bool,
) -> Result<ExpertSummary> {
    let t0 = std::time::Instant::now();
    let summary = crate::launch::run(
        topo,
        out,
        crate::launch::RunOptions {
            progress,
            resume,
            ..crate::launch::RunOptions::default()
        },
    )?;
    if let Some(a) = &summary.audit {
        anyhow::ensure!(
            a.ok,
            "the recording failed its audit: {:?} (see {})",
            a.violations,
            a.file
        );
    }
    let task = topo.task;
    let dir = darl_learner::checkpoint::dir(out);
    let params = vec![darl_sim::DynamicsParams::default()];
    let mut evals: Vec<(u32, f64, darl_learner::Agent)> = Vec::new();
    // The checkpoints there are: all of them, as `darl expert` keeps them.
    for r in darl_learner::checkpoint::learner_rounds(&dir)
        .into_iter()
        .filter(|&r| r <= topo.rounds)
    {
        let c = darl_learner::checkpoint::LearnerCheckpoint::load(&dir, r)?;
        c.ppo.check(task.obs_dim(), task.act_dim())?;
        let agent = darl_learner::Ppo::from_state(c.ppo).agent;
        let e = darl_learner::expert::evaluate(&agent, task, &params, eval_episodes, topo.seed)?;
        evals.push((r, e.mean_return().unwrap_or(f64::NEG_INFINITY), agent));
    }
    let final_policy = PolicyFile::load(&out.join("policy.bin"))?;
    if evals.last().is_none_or(|(r, _, _)| *r != topo.rounds) {
        let e = darl_learner::expert::evaluate(
            &final_policy.agent,
            task,
            &params,
            eval_episodes,
            topo.seed,
        )?;
        evals.push((
            topo.rounds,
            e.mean_return().unwrap_or(f64::NEG_INFINITY),
            final_policy.agent.clone(),
        ));
    }
    let (best_round, best, agent) = evals
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .cloned()
        .context("no policy to evaluate")?;
    let env_steps = (topo.rounds as usize * topo.samples_per_round()) as u64;
    let policy_path = out.join("policy.bin");
    PolicyFile {
        task: task.name().into(),
        obs_dim: task.obs_dim(),
        act_dim: task.act_dim(),
        agent,
        provenance: Provenance {
            command: command.into(),
            seed: topo.seed,
            iterations: best_round,
            env_steps,
            commit: git_commit(),
        },
    }
    .save(&policy_path)?;
    let per_round = topo.samples_per_round() as f64;
    let metrics = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap_or_default();
    let train: Vec<(f64, f64)> = metrics
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter_map(|v| Some((v["env_steps"].as_f64()?, v["train_return"].as_f64()?)))
        .collect();
    lines(
        &out.join("learning_curve.png"),
        &format!(
            "{task}: PPO on the true reward over the bus (seed {})",
            topo.seed
        ),
        "env steps",
        "episode return",
        &[
            Series {
                label: "stochastic policy (training episodes)",
                points: train,
            },
            Series {
                label: "deterministic policy (evaluation of checkpoints)",
                points: evals
                    .iter()
                    .map(|(r, e, _)| (*r as f64 * per_round, *e))
                    .collect(),
            },
        ],
    )?;
    Ok(ExpertSummary {
        task: task.name().into(),
        rounds: topo.rounds,
        env_steps,
        best_eval_return: best,
        last_eval_return: evals.last().map(|e| e.1),
        seconds: t0.elapsed().as_secs_f64(),
        policy: policy_path.display().to_string(),
    })
}
