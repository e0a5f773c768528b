//! `darl demos`: record a policy's deterministic episodes into a demo file (and .npz).

use crate::expert::git_commit;
use anyhow::{Context, Result};
use darl_learner::expert::collect_demos;
use darl_sim::Task;
use serde::Serialize;
use std::path::Path;

/// The shipped demonstrations of `task` (`data/experts/<task>/demos.bin`, relative
/// to the repository root): every command's default.
pub fn shipped(task: impl std::fmt::Display) -> std::path::PathBuf {
    std::path::PathBuf::from(format!("data/experts/{task}/demos.bin"))
}

/// What `demos` prints last.
#[derive(Debug, Serialize)]
pub struct DemosSummary {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: String,
    /// Episodes recorded.
    pub episodes: usize,
    /// Transitions recorded.
    pub transitions: usize,
    /// Mean episode return.
    pub mean_return: f64,
    /// Per-episode returns.
    pub returns: Vec<f64>,
    /// Per-episode lengths.
    pub lengths: Vec<u32>,
    /// The demo file.
    pub out: String,
}

/// Records `episodes` episodes of `policy` on `task` into `out` (and `npz`).
pub fn run(
    task: Task,
    policy: &Path,
    episodes: usize,
    seed: u64,
    out: &Path,
    npz: Option<&Path>,
    command: &str,
) -> Result<DemosSummary> {
    anyhow::ensure!(episodes > 0, "--episodes must be at least 1");
    let file = crate::policy::load_for(task, policy)?;
    let demos = collect_demos(&file.agent, task, episodes, seed, &git_commit(), command)?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    demos.save(out)?;
    if let Some(path) = npz {
        crate::npz::write_demos(path, &demos)?;
    }
    Ok(DemosSummary {
        task: task.name().into(),
        episodes,
        transitions: demos.len(),
        mean_return: demos.episode_returns.iter().sum::<f64>() / episodes as f64,
        returns: demos.episode_returns.clone(),
        lengths: demos.episode_lengths.clone(),
        out: out.display().to_string(),
    })
}
