//! `darl rollout`.

use super::print_json;
use crate::policy::PolicySpec;
use anyhow::Result;
use darl_sim::{DampingScale, DynamicsParams, Task};

/// Arguments of `darl rollout`.
#[derive(Debug, clap::Args)]
pub struct RolloutArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long, default_value = "hopper")]
    pub task: Task,
    /// zero, random or a policy file.
    #[arg(long, default_value = "random")]
    pub policy: PolicySpec,
    /// Episodes to run.
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Multiplier on gravity.
    #[arg(long, default_value_t = 1.0)]
    pub gravity_scale: f32,
    /// Multiplier on every hinge's damping.
    #[arg(long, default_value_t = 1.0)]
    pub damping_scale: f32,
    /// Multiplier on the task's reset noise (1: Gymnasium's; 0: every episode starts
    /// at the model's exact initial state).
    #[arg(long, default_value_t = 1.0)]
    pub reset_noise: f32,
    /// Write every step (observation, action, reward, flags) to this CSV file.
    #[arg(long)]
    pub trace: Option<std::path::PathBuf>,
}

impl RolloutArgs {
    /// Runs the command.
    pub fn run(self, _command_line: &str) -> Result<()> {
        let Self {
            task,
            policy,
            episodes,
            seed,
            gravity_scale,
            damping_scale,
            reset_noise,
            trace,
        } = self;
        let dynamics = DynamicsParams {
            gravity_scale,
            damping_scale: DampingScale::Scalar(damping_scale),
            ..Default::default()
        };
        print_json(&crate::rollout::run(&crate::rollout::RolloutConfig {
            task,
            policy,
            episodes,
            seed,
            dynamics,
            reset_noise,
            trace,
        })?)
    }
}
