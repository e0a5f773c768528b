//! `darl demo`.

use super::print_json;
use anyhow::Result;
use darl_sim::Task;
use std::path::PathBuf;

/// Arguments of `darl demo`.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
    #[arg(long, default_value = "hopper")]
    pub task: Task,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Run folder.
    #[arg(long, default_value = "runs/demo")]
    pub out: PathBuf,
    /// Print the JSON summary (also in <out>/summary.json) instead of the
    /// summary for people.
    #[arg(long)]
    pub json: bool,
}

impl DemoArgs {
    /// Runs the command.
    pub fn run(self, _command_line: &str) -> Result<()> {
        let Self {
            task,
            seed,
            out,
            json,
        } = self;
        let s = crate::demo::run(task, seed, &out)?;
        if json {
            print_json(&s)
        } else {
            Ok(darl_protocol::print_line(s.human())?)
        }
    }
}
