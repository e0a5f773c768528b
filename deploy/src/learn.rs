//! `darl learn`: reward learning (DARL or a comparison method) from the shipped
//! demonstrations, through recorder + learner + actors; writes `reward.ensemble`.

use crate::expert::Scale;
use crate::launch::{RunOptions, Topology};
use crate::plot::{Series, lines};
use anyhow::{Context, Result};
use darl_learner::{Algo, RewardConfig};
use darl_protocol::record::Payloads;
use darl_sim::Task;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What `learn` prints last.
#[derive(Debug, Serialize)]
pub struct LearnSummary {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: String,
    /// Method.
    pub algo: String,
    /// Iterations of Algorithm 2 (each `g_steps` PPO rounds).
    pub iterations: u32,
    /// PPO rounds.
    pub rounds: u32,
    /// Env steps taken.
    pub env_steps: u64,
    /// Mean true return of the training episodes of the last round that had any.
    pub last_true_return: Option<f64>,
    /// True return of the final policy, deterministic, 5 episodes of the original task.
    pub eval_true_return: Option<f64>,
    /// The learned reward.
    pub ensemble: String,
    /// Its members.
    pub members: usize,
    /// Its [`digest`](darl_reward::Ensemble::digest), which the transfer runs on it
    /// record too.
    pub reward_digest: String,
    /// Whether the recording passed its audit.
    pub audit_ok: Option<bool>,
    /// Wall-clock seconds of this invocation.
    pub seconds: f64,
    /// The checkpoint round this invocation went on from, when it resumed an
    /// interrupted run (`seconds` then covers only the rounds after it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resumed_from: Option<u32>,
    /// The copy of the network kernels the processes ran ([`darl_nn::Isa`]): the
    /// reward does not depend on it.
    pub nn_isa: &'static str,
    /// Commit of the binary that made it.
    pub commit: &'static str,
}

/// The topology of a reward-learning run: `iterations` of Algorithm 2 at `scale`
/// (each `g_steps` PPO rounds of 1,000 or 10,000 samples), with the default settings
/// ([`RewardConfig::defaults`]) but for `overrides`.
pub fn topology(
    task: Task,
    algo: Algo,
    scale: Scale,
    iterations: Option<u32>,
    seed: u64,
    demos: PathBuf,
    overrides: darl_learner::RewardOverrides,
) -> Result<Topology> {
    let mut rc = RewardConfig::defaults(algo, task)?;
    overrides.apply(&mut rc)?;
    let actors = 2;
    let (envs, steps, paper_iters) = scale.shape(actors);
    let iterations = iterations.unwrap_or(match scale {
        Scale::Tiny => 10,
        Scale::Paper => paper_iters,
    });
    let rounds = iterations * rc.g_steps as u32;
    let mut t = Topology::new(task, actors, envs, steps, rounds);
    t.seed = seed;
    t.algo = Some(algo);
    t.demos = Some(demos);
    t.reward_options = overrides;
    // GAIL-E's reward is GAIL's snapshots exported otherwise (compare's
    // `derive_gail_e`): one GAIL run serves both.
    t.keep_snapshots = algo == Algo::Gail;
    // The memory buffer makes checkpoints large: take one about every 25 iterations.
    t.checkpoint_every = (25 * rc.g_steps as u32).min(rounds);
    Ok(t)
}

/// Runs it into `out`; writes `learn.json` there last (a run folder with it and
/// `reward.ensemble` is a finished reward-learning run). An interrupted run of the
/// same topology goes on from its newest complete checkpoint (the learner's file
/// holds the reward learner: discriminator, encoders, transition net, memory buffer,
/// members so far and its random state), with the same result as a run never
/// interrupted. `payloads`: what its recording keeps of the trajectories.
pub fn run(
    topo: &Topology,
    out: &Path,
    progress: bool,
    payloads: Payloads,
) -> Result<LearnSummary> {
    let t0 = std::time::Instant::now();
    let _lock = crate::launch::RunLock::acquire(out)?;
    let ens_path = out.join("reward.ensemble");
    // Never leave a previous run's ensemble looking like this run's result.
    let _ = std::fs::remove_file(&ens_path);
    let _ = std::fs::remove_file(out.join("learn.json"));
    // GAIL-E's reward is made from these: never from another run's.
    let _ = std::fs::remove_file(out.join("snapshots.ensemble"));
    let resume = crate::launch::resumable(topo, out);
    let summary = crate::launch::run_locked(
        topo,
        out,
        RunOptions {
            progress,
            resume,
            payloads,
            ..RunOptions::default()
        },
    )?;
    let ens = darl_reward::Ensemble::load_for(
        &ens_path,
        topo.task.name(),
        topo.task.obs_dim(),
        topo.task.act_dim(),
    )
    .with_context(|| format!("reading the learned reward {}", ens_path.display()))?;
    let rows: Vec<serde_json::Value> = std::fs::read_to_string(out.join("metrics.jsonl"))?
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    let pts = |key: &str| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| Some((r["env_steps"].as_f64()?, r[key].as_f64()?)))
            .collect()
    };
    let algo = topo.algo.map(|a| a.to_string()).unwrap_or_default();
    let policy = darl_learner::PolicyFile::load(&out.join("policy.bin"))?;
    let eval = darl_learner::expert::evaluate(
        &policy.agent,
        topo.task,
        &[darl_sim::DynamicsParams::default()],
        5,
        topo.seed.wrapping_add(1_000_003),
    )?;
    lines(
        &out.join("learning_curve.png"),
        &format!("{}: {algo} reward learning (seed {})", topo.task, topo.seed),
        "env steps",
        "mean per episode / per step",
        &[
            Series {
                label: "true return of training episodes",
                points: pts("train_return"),
            },
            Series {
                label: "learned reward per step x 1000",
                points: pts("learned_reward")
                    .into_iter()
                    .map(|(x, y)| (x, y * 1000.0))
                    .collect(),
            },
        ],
    )?;
    let iterations = rows
        .iter()
        .filter_map(|r| r["reward"]["iteration"].as_u64())
        .max()
        .unwrap_or(0) as u32;
    let s = LearnSummary {
        task: topo.task.name().into(),
        algo,
        iterations,
        rounds: topo.rounds,
        env_steps: rows
            .last()
            .and_then(|r| r["env_steps"].as_u64())
            .unwrap_or(0),
        last_true_return: summary.last_return,
        eval_true_return: eval.mean_return(),
        ensemble: ens_path.display().to_string(),
        members: ens.len(),
        reward_digest: ens.digest()?,
        audit_ok: summary.audit.as_ref().map(|a| a.ok),
        seconds: t0.elapsed().as_secs_f64(),
        resumed_from: summary.resumed_from,
        nn_isa: darl_nn::Isa::active().name(),
        commit: crate::COMMIT,
    };
    crate::write_json(&out.join("learn.json"), &s)?;
    Ok(s)
}
