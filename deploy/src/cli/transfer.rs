//! `darl transfer`.

use super::print_json;
use anyhow::Result;
use darl_sim::Task;
use std::path::PathBuf;

/// Arguments of `darl transfer`.
#[derive(Debug, clap::Args)]
pub struct TransferArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long)]
    pub task: Task,
    /// none, gravity, dof_damping or gravity+dof_damping.
    #[arg(long, default_value = "gravity")]
    pub perturb: String,
    /// A reward.ensemble file, or `true` for the oracle.
    #[arg(long)]
    pub reward: crate::transfer::RewardSource,
    /// PPO rounds B of 10,000 samples.
    #[arg(long, default_value_t = 100)]
    pub iters: u32,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Fewest finished-episode env steps behind each J estimate.
    #[arg(long, default_value_t = 10_000)]
    pub window_steps: u64,
    /// Run folder (default runs/transfer-<task>-<perturb>-s<seed>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// What the recording keeps of trajectory chunks and reward-audit pairs: full
    /// (every float, to read back) or digest (headers, float counts, CRC-32s: what
    /// the audit checks, a few hundred bytes a message).
    #[arg(long, default_value = "full")]
    pub payloads: darl_protocol::record::Payloads,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl TransferArgs {
    /// Runs the command.
    pub fn run(self, _command_line: &str) -> Result<()> {
        let Self {
            task,
            perturb,
            reward,
            iters,
            seed,
            window_steps,
            out,
            payloads,
            quiet,
        } = self;
        let out =
            out.unwrap_or_else(|| PathBuf::from(format!("runs/transfer-{task}-{perturb}-s{seed}")));
        let mut cfg = crate::transfer::TransferConfig::new(task, &perturb, reward, iters, seed);
        cfg.window_steps = window_steps;
        print_json(&crate::transfer::run(&cfg, &out, !quiet, payloads)?)
    }
}
