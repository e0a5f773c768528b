//! `darl ensemble ...`: inspect, score and reform reward ensemble files.

use super::{parse_data, parse_labelled, print_json};
use anyhow::{Context, Result};
use clap::Subcommand;
use darl_sim::Task;
use std::path::PathBuf;

/// The subcommands.
#[derive(Subcommand)]
pub enum EnsembleCommand {
    /// Print a JSON summary (task, algo, members, dims, provenance) as the last line.
    Info {
        /// The ensemble file.
        file: PathBuf,
    },
    /// Write a valid ensemble with random DARL-shaped members (for tests and benches).
    Synth {
        /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
        #[arg(long)]
        task: Task,
        /// Ensemble members.
        #[arg(long)]
        members: usize,
        /// Random seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Ensemble file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// The same members under another reward form (Eq. 8-10 in logit space, or
    /// D_learner_i over the memory buffer): exact, since learning never reads the
    /// exported form. Prints the new summary.
    Reform {
        /// The ensemble file.
        file: PathBuf,
        /// probability (the paper) or logit.
        #[arg(long, default_value = "probability")]
        space: darl_reward::NormSpace,
        /// batch (the member's own batch) or buffer (a sample of the memory buffer R).
        #[arg(long, default_value = "batch")]
        d_learner: darl_reward::LearnerData,
        /// Where to write the reformed ensemble.
        #[arg(long)]
        out: PathBuf,
    },
    /// Per-member anchors (D_expert_i, D_learner_i, gap) and, on a transfer run's
    /// recorded batches, each member's share of pairs at the floor and at c; writes
    /// members.json and members.png, prints the JSON.
    Members {
        /// The ensemble file.
        file: PathBuf,
        /// A transfer run folder (with run.mcap) whose fresh policy's batches are read.
        #[arg(long)]
        run: Option<PathBuf>,
        /// Rounds of that run to read (1 = the first).
        #[arg(long, value_delimiter = ',', default_value = "1,10,25")]
        rounds: Vec<u64>,
        /// Pairs read per round.
        #[arg(long, default_value_t = 10_000)]
        rows: usize,
        /// Expert demonstrations scored as a reference (default
        /// data/experts/<task>/demos.bin when it exists).
        #[arg(long)]
        demos: Option<PathBuf>,
        /// Output folder (default: the ensemble's folder).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Several rewards on the same recorded pairs, averaged per bin of one observation
    /// feature (e.g. HalfCheetah's forward velocity, 8); JSON and PNG at --out.
    ByFeature {
        /// label=path of each ensemble.
        #[arg(long = "reward", value_parser = parse_labelled, required = true)]
        rewards: Vec<(String, PathBuf)>,
        /// run-folder:round,round,... to read pairs from (repeatable).
        #[arg(long = "data", value_parser = parse_data, required = true)]
        data: Vec<(PathBuf, Vec<u64>)>,
        /// Pairs read per round.
        #[arg(long, default_value_t = 2000)]
        rows: usize,
        /// The observation feature.
        #[arg(long)]
        feature: usize,
        /// Its name on the plot.
        #[arg(long)]
        feature_name: Option<String>,
        /// Bin width in the feature's raw units.
        #[arg(long, default_value_t = 1.0)]
        bin_width: f64,
        /// Fewest pairs a bin needs to be shown.
        #[arg(long, default_value_t = 20)]
        min_pairs: usize,
        /// Output path without extension (.json and .png are written).
        #[arg(long)]
        out: PathBuf,
    },
    /// The reward of every pair of some recorded rounds of a run, as CSV (round,
    /// reward, obs_*, act_*), for analyses outside.
    Score {
        /// The ensemble file.
        file: PathBuf,
        /// A run folder with run.mcap.
        #[arg(long)]
        run: PathBuf,
        /// Rounds to read (1 = the first).
        #[arg(long, value_delimiter = ',')]
        rounds: Vec<u64>,
        /// Pairs read per round.
        #[arg(long, default_value_t = 2000)]
        rows: usize,
        /// The CSV file.
        #[arg(long)]
        out: PathBuf,
    },
}

impl EnsembleCommand {
    /// Runs the command.
    pub fn run(self, command_line: &str) -> Result<()> {
        match self {
            EnsembleCommand::Synth {
                task,
                members,
                seed,
                out,
            } => {
                anyhow::ensure!(members >= 1, "--members must be at least 1");
                let e = darl_reward::Ensemble::synth(
                    task.name(),
                    task.obs_dim(),
                    task.act_dim(),
                    members,
                    seed,
                )?
                .with_provenance(vec![format!("synthetic: {command_line}")]);
                e.save(&out)
                    .with_context(|| format!("writing {}", out.display()))?;
                print_json(&e.summary())
            }
            EnsembleCommand::Reform {
                file,
                space,
                d_learner,
                out,
            } => {
                let e = darl_reward::Ensemble::load(&file)
                    .with_context(|| format!("reading {}", file.display()))?;
                anyhow::ensure!(
                    matches!(e.form(), darl_reward::RewardForm::Normalized { .. }),
                    "{} has the form {}, which does not normalize its members (only DARL and \
                     GAIL-E ensembles can be reformed)",
                    file.display(),
                    e.form()
                );
                let r = e.with_form(darl_reward::RewardForm::normalized(space, d_learner))?;
                r.save(&out)
                    .with_context(|| format!("writing {}", out.display()))?;
                print_json(&r.summary())
            }
            EnsembleCommand::Members {
                file,
                run,
                rounds,
                rows,
                demos,
                out,
            } => print_json(&crate::members::run(&crate::members::MembersConfig {
                ensemble: file,
                run,
                rounds,
                rows,
                demos,
                out,
            })?),
            EnsembleCommand::Score {
                file,
                run,
                rounds,
                rows,
                out,
            } => {
                let n = crate::members::score_csv(&file, &run, &rounds, rows, &out)?;
                print_json(&serde_json::json!({ "rows": n, "out": out.display().to_string() }))
            }
            EnsembleCommand::ByFeature {
                rewards,
                data,
                rows,
                feature,
                feature_name,
                bin_width,
                min_pairs,
                out,
            } => print_json(&crate::members::by_feature(
                &crate::members::ByFeatureConfig {
                    ensembles: rewards,
                    data,
                    rows,
                    feature,
                    feature_name,
                    bin_width,
                    min_pairs,
                    out,
                },
            )?),
            EnsembleCommand::Info { file } => {
                let e = darl_reward::Ensemble::load(&file)
                    .with_context(|| format!("reading {}", file.display()))?;
                print_json(&e.summary())
            }
        }
    }
}
