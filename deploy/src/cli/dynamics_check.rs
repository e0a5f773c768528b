//! `darl dynamics-check`.

use super::print_json;
use anyhow::Result;
use darl_sim::Task;
use std::path::PathBuf;

/// Arguments of `darl dynamics-check`.
#[derive(Debug, clap::Args)]
pub struct DynamicsCheckArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long, default_value = "halfcheetah")]
    pub task: Task,
    /// A run folder whose checkpoints hold the policies (e.g. a gravity transfer run).
    #[arg(long)]
    pub run: PathBuf,
    /// Reward learned with the MI loss.
    #[arg(long)]
    pub with_mi: PathBuf,
    /// Reward learned with eta = 0 (darl learn --eta 0).
    #[arg(long)]
    pub without_mi: PathBuf,
    /// Gravity scales on the grid.
    #[arg(long, default_value_t = 7)]
    pub gravities: usize,
    /// Half-width of the grid's exponent range (default: the task's ξ).
    #[arg(long)]
    pub xi: Option<f32>,
    /// Episodes of every policy at every gravity.
    #[arg(long, default_value_t = 4)]
    pub episodes: usize,
    /// Kept episodes' true returns lie within this fraction of the target.
    #[arg(long, default_value_t = 0.1)]
    pub band: f64,
    /// Target true return (default: the median of all episodes).
    #[arg(long)]
    pub target: Option<f64>,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Folder of the JSON and PNG.
    #[arg(long, default_value = "results/transfer/dynamics-check")]
    pub out: PathBuf,
}

impl DynamicsCheckArgs {
    /// Runs the command.
    pub fn run(self, _command_line: &str) -> Result<()> {
        let Self {
            task,
            run,
            with_mi,
            without_mi,
            gravities,
            xi,
            episodes,
            band,
            target,
            seed,
            out,
        } = self;
        let r = crate::dynamics_check::run(&crate::dynamics_check::Config {
            task,
            run,
            with_mi,
            without_mi,
            gravities,
            xi: xi.unwrap_or(task.default_xi()),
            episodes,
            band,
            target,
            seed,
            out,
        })?;
        print_json(&serde_json::json!({
            "task": r.task, "target": r.target, "bins": r.bins,
            "spread_with_mi": r.spread_with_mi, "spread_without_mi": r.spread_without_mi,
            "slope_with_mi": r.slope_with_mi, "slope_without_mi": r.slope_without_mi,
            "spread_true": r.spread_true,
        }))
    }
}
