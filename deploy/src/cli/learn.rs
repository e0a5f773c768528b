//! `darl learn`.

use super::print_json;
use anyhow::Result;
use darl_sim::Task;
use std::path::PathBuf;

/// Arguments of `darl learn`.
#[derive(Debug, clap::Args)]
pub struct LearnArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long)]
    pub task: Task,
    /// darl, gail, gail-b, gail-dac, gail-e, vail, airl-sa, airl-so.
    #[arg(long, default_value = "darl")]
    pub algo: darl_learner::Algo,
    /// tiny: 10 iterations of 1,000-sample rounds (Hopper DARL: about 10 s); paper: 100
    /// iterations of 10,000-sample rounds (each iteration is g_steps rounds).
    #[arg(long, value_enum, default_value = "paper")]
    pub scale: crate::expert::Scale,
    /// Iterations of Algorithm 2 (default by scale).
    #[arg(long)]
    pub iterations: Option<u32>,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Demonstrations (default data/experts/<task>/demos.bin).
    #[arg(long)]
    pub demos: Option<PathBuf>,
    /// Run folder (default runs/learn-<algo>-<task>-s<seed>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Departures from the paper's reward-learning settings.
    #[command(flatten)]
    pub overrides: darl_learner::RewardOverrides,
    /// PPO minibatches per pass instead of the paper's 5 (results/diagnosis/ppo-updates:
    /// 50 learns Hopper's true reward 2.4× faster per env step).
    #[arg(long)]
    pub ppo_minibatches: Option<usize>,
    /// PPO passes over each round instead of the paper's 10.
    #[arg(long)]
    pub ppo_epochs: Option<usize>,
    /// The policy's initial log σ instead of PPO's −0.5 (results/diagnosis/learners:
    /// how much of a discriminator's verdict is the learner's exploration noise).
    #[arg(long, allow_negative_numbers = true)]
    pub init_log_std: Option<f32>,
    /// What the recording keeps of trajectory chunks and reward-audit pairs: full
    /// (every float, to read back) or digest (headers, float counts, CRC-32s: what
    /// the audit checks, a few hundred bytes a message).
    #[arg(long, default_value = "full")]
    pub payloads: darl_protocol::record::Payloads,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl LearnArgs {
    /// Runs the command.
    pub fn run(self, _command_line: &str) -> Result<()> {
        let Self {
            task,
            algo,
            scale,
            iterations,
            seed,
            demos,
            out,
            overrides,
            ppo_minibatches,
            ppo_epochs,
            init_log_std,
            payloads,
            quiet,
        } = self;
        let demos = demos.unwrap_or_else(|| crate::demos::shipped(task));
        let out = out.unwrap_or_else(|| PathBuf::from(format!("runs/learn-{algo}-{task}-s{seed}")));
        let mut topo =
            crate::learn::topology(task, algo, scale, iterations, seed, demos, overrides)?;
        // Written into the run folder's topology.toml with the rest.
        topo.ppo_minibatches = ppo_minibatches;
        topo.ppo_epochs = ppo_epochs;
        topo.init_log_std = init_log_std;
        topo.validate()?;
        print_json(&crate::learn::run(&topo, &out, !quiet, payloads)?)
    }
}
