//! `darl eval-policy`: deterministic episodes of a policy file, optionally over the
//! 20 envs of a transfer task (the paper's "transferred policy" baseline).

use crate::policy::PolicySpec;
use anyhow::{Result, bail};
use darl_learner::expert::evaluate;
use darl_sim::{DynamicsParams, Perturb, Task, TransferTask};
use serde::Serialize;

/// What `eval-policy` prints last.
#[derive(Debug, Serialize)]
pub struct EvalSummary {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: String,
    /// Policy file.
    pub policy: String,
    /// Perturbation (`none` without --perturb).
    pub perturb: String,
    /// ξ of the transfer task.
    pub xi: Option<f32>,
    /// Episodes evaluated.
    pub episodes: usize,
    /// Mean true return over those episodes.
    pub mean_return: f64,
    /// Standard deviation of the return.
    pub std_return: f64,
    /// Mean episode length.
    pub mean_length: f64,
    /// Per-episode returns.
    pub returns: Vec<f64>,
}

/// Evaluates `policy` on `task`; with `perturb`, episode `i` runs in env `i % 20` of the transfer task.
pub fn run(
    task: Task,
    policy: &PolicySpec,
    episodes: usize,
    perturb: Option<&str>,
    xi: Option<f32>,
    seed: u64,
) -> Result<EvalSummary> {
    let PolicySpec::File(path) = policy else {
        bail!("--policy must be a policy file")
    };
    anyhow::ensure!(episodes > 0, "--episodes must be at least 1");
    let file = crate::policy::load_for(task, path)?;
    let (params, xi_used) = match perturb {
        None | Some("none") => (vec![DynamicsParams::default()], None),
        Some(p) => {
            let mut tt = TransferTask::new(task, p.parse::<Perturb>()?, seed);
            if let Some(x) = xi {
                tt.xi = x;
            }
            (tt.sample()?, Some(tt.xi))
        }
    };
    let r = evaluate(&file.agent, task, &params, episodes, seed)?;
    Ok(EvalSummary {
        task: task.name().into(),
        policy: path.display().to_string(),
        perturb: perturb.unwrap_or("none").into(),
        xi: xi_used,
        episodes,
        // `episodes > 0` was checked above, so every statistic exists.
        mean_return: r.mean_return().unwrap_or(f64::NAN),
        std_return: r.std_return().unwrap_or(f64::NAN),
        mean_length: r.mean_length().unwrap_or(f64::NAN),
        returns: r.returns,
    })
}
