//! `darl eval-policy`.

use super::print_json;
use crate::policy::PolicySpec;
use anyhow::Result;
use darl_sim::Task;

/// Arguments of `darl eval-policy`.
#[derive(Debug, clap::Args)]
pub struct EvalPolicyArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long)]
    pub task: Task,
    /// zero, random or a policy file.
    #[arg(long)]
    pub policy: PolicySpec,
    /// Episodes to run.
    #[arg(long, default_value_t = 5)]
    pub episodes: usize,
    /// Evaluate over the 20 envs of a transfer task: gravity, dof_damping, gravity+dof_damping.
    #[arg(long)]
    pub perturb: Option<String>,
    /// ξ of the transfer task (default: the task's).
    #[arg(long)]
    pub xi: Option<f32>,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

impl EvalPolicyArgs {
    /// Runs the command.
    pub fn run(self, _command_line: &str) -> Result<()> {
        let Self {
            task,
            policy,
            episodes,
            perturb,
            xi,
            seed,
        } = self;
        print_json(&crate::eval::run(
            task,
            &policy,
            episodes,
            perturb.as_deref(),
            xi,
            seed,
        )?)
    }
}
