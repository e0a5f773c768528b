//! `darl demos`.

use super::print_json;
use anyhow::Result;
use darl_sim::Task;
use std::path::PathBuf;

/// Arguments of `darl demos`.
#[derive(Debug, clap::Args)]
pub struct DemosArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long)]
    pub task: Task,
    /// Policy file (default data/experts/<task>/policy.bin).
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Episodes to run.
    #[arg(long, default_value_t = 8)]
    pub episodes: usize,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Demo file (default data/experts/<task>/demos.bin).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also export to this .npz file for Python users.
    #[arg(long)]
    pub npz: Option<PathBuf>,
}

impl DemosArgs {
    /// Runs the command.
    pub fn run(self, command_line: &str) -> Result<()> {
        let Self {
            task,
            policy,
            episodes,
            seed,
            out,
            npz,
        } = self;
        let dir = PathBuf::from(format!("data/experts/{task}"));
        let policy = policy.unwrap_or_else(|| dir.join("policy.bin"));
        let out = out.unwrap_or_else(|| dir.join("demos.bin"));
        print_json(&crate::demos::run(
            task,
            &policy,
            episodes,
            seed,
            &out,
            npz.as_deref(),
            command_line,
        )?)
    }
}
