//! `darl policy-dependency`.

use super::print_json;
use anyhow::Result;
use darl_sim::Task;
use std::path::PathBuf;

/// Arguments of `darl policy-dependency`.
#[derive(Debug, clap::Args)]
pub struct PolicyDependencyArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long, default_value = "halfcheetah")]
    pub task: Task,
    /// Iterations of each run.
    #[arg(long, default_value_t = 50)]
    pub iterations: u32,
    /// Rows of each iteration's data that are evaluated.
    #[arg(long, default_value_t = 1000)]
    pub rows: usize,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Demonstrations (default data/experts/<task>/demos.bin).
    #[arg(long)]
    pub demos: Option<PathBuf>,
    /// Folder of the runs (default runs/policy-dependency-<task>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Folder of the report and pictures.
    #[arg(long, default_value = "results/policy-dependency")]
    pub results: PathBuf,
    /// Hide progress bars.
    #[arg(long)]
    pub quiet: bool,
}

impl PolicyDependencyArgs {
    /// Runs the command.
    pub fn run(self, _command_line: &str) -> Result<()> {
        let Self {
            task,
            iterations,
            rows,
            seed,
            demos,
            out,
            results,
            quiet,
        } = self;
        let cfg = crate::policy_dependency::Config {
            task,
            iterations,
            seed,
            rows,
            demos: demos.unwrap_or_else(|| crate::demos::shipped(task)),
            out: out.unwrap_or_else(|| PathBuf::from(format!("runs/policy-dependency-{task}"))),
            results,
        };
        let r = crate::policy_dependency::run(&cfg, !quiet)?;
        print_json(&serde_json::json!({
            "task": r.task,
            "iterations": r.iterations,
            "gail_final_rank_correlation": r.gail.final_rank_correlation,
            "darl_final_rank_correlation": r.darl.final_rank_correlation,
            "results": cfg.results,
        }))
    }
}
