//! `darl expert`.

use super::print_json;
use anyhow::{Context, Result};
use darl_learner::expert::ExpertConfig;
use darl_sim::Task;
use std::path::PathBuf;

/// Arguments of `darl expert`.
#[derive(Debug, clap::Args)]
pub struct ExpertArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long)]
    pub task: Task,
    /// PPO rounds (default by scale; `--iterations` is its old name).
    #[arg(long, alias = "iterations")]
    pub rounds: Option<u32>,
    /// tiny: 1,000 samples per round; paper: 10,000.
    #[arg(long, value_enum, default_value = "paper")]
    pub scale: crate::expert::Scale,
    /// Actor processes.
    #[arg(long, default_value_t = 2)]
    pub actors: usize,
    /// Train in this process (no bus, no recording).
    #[arg(long)]
    pub in_process: bool,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Run folder (default runs/expert-<task>-s<seed>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Initial log-std of the policy (lower it for costly actions, e.g. energylim- tasks).
    #[arg(long, allow_hyphen_values = true)]
    pub init_log_std: Option<f32>,
    /// Continue the run in --out from its newest checkpoint up to --rounds (more than
    /// it had); every other setting is the run's own (its topology.toml).
    #[arg(long)]
    pub resume: bool,
}

impl ExpertArgs {
    /// Runs the command.
    pub fn run(self, command_line: &str) -> Result<()> {
        let Self {
            task,
            rounds,
            seed,
            out,
            init_log_std,
            scale,
            actors,
            in_process,
            quiet,
            resume,
        } = self;
        let out = out.unwrap_or_else(|| crate::expert::default_out(task.name(), seed));
        if resume {
            anyhow::ensure!(
                !in_process,
                "--resume continues a run over the bus, not --in-process"
            );
            let mut topo = crate::launch::Topology::load(&out.join("topology.toml"))
                .with_context(|| format!("--resume: {} holds no run to continue", out.display()))?;
            anyhow::ensure!(
                topo.task == task,
                "--resume: the run in {} trains {}, not {task}",
                out.display(),
                topo.task
            );
            topo.rounds = rounds.context("--resume needs --rounds: how far to continue")?;
            topo.keep_checkpoints = 0;
            return print_json(&crate::expert::run_bus(
                &topo,
                5,
                &out,
                !quiet,
                command_line,
                true,
            )?);
        }
        let (envs, steps, default_rounds) = scale.shape(actors.max(1));
        let rounds = rounds.unwrap_or(default_rounds);
        if in_process {
            let mut cfg = ExpertConfig::new(task, rounds, seed);
            cfg.ppo.samples_per_iter = envs * steps * actors.max(1);
            cfg.eval_every = (rounds / 10).max(1);
            if let Some(s) = init_log_std {
                cfg.ppo.init_log_std = s;
            }
            print_json(&crate::expert::run(&cfg, &out, command_line)?)
        } else {
            let mut topo = crate::launch::Topology::new(task, actors, envs, steps, rounds);
            topo.seed = seed;
            topo.init_log_std = init_log_std;
            topo.checkpoint_every = (rounds / 10).max(1);
            // Every checkpoint's policy is evaluated at the end: keep them all.
            topo.keep_checkpoints = 0;
            print_json(&crate::expert::run_bus(
                &topo,
                5,
                &out,
                !quiet,
                command_line,
                false,
            )?)
        }
    }
}
