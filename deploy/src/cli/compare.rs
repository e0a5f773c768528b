//! `darl compare`.

use super::print_json;
use anyhow::Result;
use darl_sim::Task;
use std::path::PathBuf;

/// Arguments of `darl compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long)]
    pub task: Task,
    /// Transfer setting: none, gravity, dof_damping or gravity+dof_damping.
    #[arg(long, default_value = "gravity")]
    pub perturb: String,
    /// Methods, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "darl,gail,gail-e,airl-so"
    )]
    pub algos: Vec<darl_learner::Algo>,
    /// Seeds 0..n.
    #[arg(long, default_value_t = 3)]
    pub seeds: u64,
    /// tiny (tests), small (fits a session), paper: samples per round and the
    /// default B.
    #[arg(long, value_enum, default_value = "small")]
    pub scale: crate::compare::CompareScale,
    /// paper: every method the paper's 100 iterations of Algorithm 2 with its own
    /// g_steps (DARL 500 PPO rounds, GAIL 100); equal-steps: the same env steps of
    /// reward learning for every method.
    #[arg(long, value_enum, default_value = "paper")]
    pub budget: crate::compare::Budget,
    /// PPO rounds B of each fresh policy in the transfer task (default by scale:
    /// tiny 8, small 50, paper 1000).
    #[arg(long)]
    pub transfer_rounds: Option<u32>,
    /// Departures from the default reward-learning settings, for every method
    /// (η for DARL only).
    #[command(flatten)]
    pub overrides: darl_learner::RewardOverrides,
    /// Demonstrations (default data/experts/<task>/demos.bin).
    #[arg(long)]
    pub demos: Option<PathBuf>,
    /// Result folder (default results/transfer/<task>-<perturb>, or
    /// results/transfer/equal-steps/<task>-<perturb>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Reward-learning runs, shared by the task's comparisons (default runs/compare/<task>-learn).
    #[arg(long)]
    pub learn_dir: Option<PathBuf>,
    /// Transfer runs (default runs/compare/<task>-<perturb>-<budget>-b<B>).
    #[arg(long)]
    pub runs_dir: Option<PathBuf>,
    /// Keep each finished run's checkpoints and a whole run.mcap (by default the
    /// runs record digests of their trajectories, which are deleted with the
    /// checkpoints once the run is done and its audit passed; `darl dynamics-check`
    /// and `darl ensemble members --run` need the whole files).
    #[arg(long)]
    pub keep_run_files: bool,
    /// List the runs still missing and their estimated time, run nothing.
    #[arg(long)]
    pub plan: bool,
    /// Only learn the comparison's rewards that are not there yet (every one, also
    /// those no transfer run still needs: after a fresh checkout, for
    /// `deploy/cross_engine/run.sh` or `darl serve`); prints their run folders.
    #[arg(long, conflicts_with = "plan")]
    pub learn_only: bool,
    /// With --learn-only: only this seed (of 0..--seeds), so that a user of one reward
    /// learns that one and no other (the rewards do not outlive a checkout).
    #[arg(long, requires = "learn_only")]
    pub only_seed: Option<u64>,
    /// Hide progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Make only machine k of n's share of the runs (`2/3`), for a comparison
    /// spread over machines; the result folders merge by their per-run JSON.
    #[arg(long)]
    pub share: Option<crate::compare::Share>,
}

impl CompareArgs {
    /// Runs the command.
    pub fn run(self, command_line: &str) -> Result<()> {
        let Self {
            task,
            perturb,
            algos,
            seeds,
            scale,
            budget,
            transfer_rounds,
            overrides,
            demos,
            out,
            learn_dir,
            runs_dir,
            keep_run_files,
            plan,
            learn_only,
            only_seed,
            quiet,
            share,
        } = self;
        use crate::compare::Budget;
        let b = transfer_rounds.unwrap_or(scale.transfer_rounds());
        let results = match budget {
            Budget::Paper => PathBuf::from("results/transfer"),
            Budget::EqualSteps => PathBuf::from("results/transfer/equal-steps"),
        };
        let cfg = crate::compare::CompareConfig {
            task,
            algos,
            seeds,
            scale,
            budget,
            transfer_rounds: b,
            overrides,
            demos: demos.unwrap_or_else(|| crate::demos::shipped(task)),
            out: out.unwrap_or_else(|| results.join(format!("{task}-{perturb}"))),
            learn_dir: learn_dir
                .unwrap_or_else(|| PathBuf::from(format!("runs/compare/{task}-learn"))),
            runs_dir: runs_dir.unwrap_or_else(|| {
                PathBuf::from(format!("runs/compare/{task}-{perturb}-{budget}-b{b}"))
            }),
            perturb,
            command: command_line.to_string(),
            prune: !keep_run_files,
            share,
        };
        if plan {
            let p = crate::campaign::plan::Plan::of(&[("compare".into(), cfg)])?;
            crate::say_text(&p.text());
            return print_json(&p);
        }
        if learn_only {
            return print_json(&crate::compare::learn_all(&cfg, only_seed, !quiet)?);
        }
        print_json(&crate::compare::run(&cfg, !quiet)?)
    }
}
