//! `darl campaign plan|run|report <file>`.

use super::print_json;
use crate::campaign::{Campaign, plan::Plan};
use anyhow::Result;
use clap::Subcommand;
use std::path::PathBuf;

/// The subcommands.
#[derive(Subcommand)]
pub enum CampaignCommand {
    /// List the runs still missing per comparison, robot and setting, with their
    /// time estimated from the runs done; the JSON plan is the last line.
    Plan {
        /// The campaign file (e.g. results/transfer/campaign.toml).
        file: PathBuf,
        /// Also rewrite the plan block of the file's `plan_in` Markdown (of the whole
        /// campaign: not with --only or --tasks).
        #[arg(long, conflicts_with_all = ["only", "tasks"])]
        write: bool,
        /// Only these comparisons (comma-separated names).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Only these robots (comma-separated): what one session's `run --tasks` has
        /// to make, and how long it should take.
        #[arg(long, value_delimiter = ',')]
        tasks: Vec<darl_sim::Task>,
        /// Only machine k of n's share of the runs (see `run --share`).
        #[arg(long)]
        share: Option<crate::compare::Share>,
    },
    /// Make what is missing, seed by seed over the comparisons (resumes; the
    /// plan block of `plan_in` is rewritten after every robot × setting).
    Run {
        /// The campaign file.
        file: PathBuf,
        /// Only these comparisons (comma-separated names).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Only these robots of the comparisons (comma-separated, e.g.
        /// `hopper,halfcheetah`): a machine whose run folders do not outlive a session
        /// finishes one robot's rewards and every transfer on them before the next.
        #[arg(long, value_delimiter = ',')]
        tasks: Vec<darl_sim::Task>,
        /// Hide progress bars.
        #[arg(long)]
        quiet: bool,
        /// Start no block (a comparison's robot, setting and seed) that the runs done
        /// so far estimate would end later than this after the start (`90m`, `2h30m`);
        /// such a block is skipped and a shorter one after it may still start: for a
        /// machine or allocation that ends at a known time, where a cut-off run is
        /// lost.
        #[arg(long, value_parser = crate::campaign::parse_duration)]
        stop_after: Option<std::time::Duration>,
        /// Make only machine k of n's share (`2/3`): a run goes to one machine by
        /// its robot, reward method and seed, so the machines never repeat each
        /// other's work; copy their result folders together and `report`.
        #[arg(long)]
        share: Option<crate::compare::Share>,
        /// Also make again the results on mixed rewards (`plan` counts them): where a
        /// method and seed's results in the settings that share a reward were made on
        /// more than one, or on one not recorded, or some are still to make, those
        /// not made on the reward there now (learned first if need be) are kept
        /// aside in `runs/replaced/` and made again on it. A scale check's baseline
        /// shares its rewards, but only chosen comparisons are made
        /// (`--only table1,scale`).
        #[arg(long)]
        redo_mixed: bool,
    },
    /// Write each comparison's report (`<report_dir>/<name>.md`, `.json`, and the
    /// bar grid `.png` of a return grid) from the runs there are; prints the files.
    Report {
        /// The campaign file.
        file: PathBuf,
    },
}

impl CampaignCommand {
    /// Runs the command.
    pub fn run(self, command_line: &str) -> Result<()> {
        match self {
            Self::Plan {
                file,
                write,
                only,
                tasks,
                share,
            } => {
                let mut c = Campaign::load(&file)?;
                c.share = share;
                let select = crate::campaign::Select {
                    comparisons: only,
                    tasks,
                };
                select.comparisons(&c)?;
                let p = Plan::of_rows(&c.all_configs(command_line), &c.links(), |n, cfg| {
                    select.keeps(n, cfg)
                })?;
                crate::say_text(&p.text());
                if write {
                    let Some(readme) = &c.plan_in else {
                        anyhow::bail!("{}: --write needs plan_in = \"<file.md>\"", file.display());
                    };
                    p.write_into(readme)?;
                }
                print_json(&p)
            }
            Self::Run {
                file,
                only,
                tasks,
                quiet,
                stop_after,
                share,
                redo_mixed,
            } => {
                let mut c = Campaign::load(&file)?;
                c.share = share;
                let select = crate::campaign::Select {
                    comparisons: only,
                    tasks,
                };
                crate::campaign::run(&c, &select, !quiet, stop_after, redo_mixed, command_line)?;
                let p = Plan::of_linked(&c.all_configs(command_line), &c.links())?;
                if let Some(readme) = &c.plan_in {
                    p.write_into(readme)?;
                }
                print_json(&p)
            }
            Self::Report { file } => {
                let c = Campaign::load(&file)?;
                let files = crate::campaign::report::write(&c, command_line)?;
                for f in &files {
                    crate::say!("wrote {}", f.display());
                }
                print_json(&files)
            }
        }
    }
}
