//! `darl render`.

use super::print_json;
use crate::policy::PolicySpec;
use anyhow::{Context, Result};
use darl_sim::Task;
use std::path::PathBuf;

/// Arguments of `darl render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long, default_value = "hopper")]
    pub task: Task,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Env steps of the episode.
    #[arg(long, default_value_t = 100)]
    pub steps: u32,
    /// zero, random or a policy file.
    #[arg(long, default_value = "random")]
    pub policy: PolicySpec,
    /// PNG file to write.
    #[arg(long)]
    pub out: PathBuf,
}

impl RenderArgs {
    /// Runs the command.
    pub fn run(self, _command_line: &str) -> Result<()> {
        let Self {
            task,
            seed,
            steps,
            policy,
            out,
        } = self;
        if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        print_json(&crate::render::render(task, seed, steps, &policy, &out)?)
    }
}
