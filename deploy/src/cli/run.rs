//! `darl run`.

use super::print_json;
use anyhow::Result;
use std::path::PathBuf;

/// Arguments of `darl run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Topology file, e.g. deploy/topologies/hopper.toml.
    pub topology: PathBuf,
    /// Run folder (default runs/run-<topology name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Continue from the newest complete checkpoint in the run folder (in a run
    /// across hosts: start every host with it).
    #[arg(long)]
    pub resume: bool,
    /// Continue from the checkpoint of this round (implies --resume): where the
    /// hosts of a run across hosts hold different newest ones.
    #[arg(long, value_name = "ROUND")]
    pub resume_round: Option<u32>,
    /// This machine's name in a topology across hosts (`[[hosts]]`): start only
    /// its roles. Every host runs the same topology file.
    #[arg(long)]
    pub host: Option<String>,
    /// What the recording keeps of trajectory chunks and reward-audit pairs: full
    /// (every float, to read back) or digest (headers, float counts, CRC-32s: what
    /// the audit checks, a few hundred bytes a message).
    #[arg(long, default_value = "full")]
    pub payloads: darl_protocol::record::Payloads,
}

impl RunArgs {
    /// Runs the command.
    pub fn run(self, _command_line: &str) -> Result<()> {
        let Self {
            topology,
            out,
            quiet,
            resume,
            resume_round,
            host,
            payloads,
        } = self;
        let topo = crate::launch::Topology::load(&topology)?;
        let name = topology
            .file_stem()
            .map_or("run".into(), |s| s.to_string_lossy().to_string());
        let out = out.unwrap_or_else(|| PathBuf::from(format!("runs/run-{name}")));
        let opts = crate::launch::RunOptions {
            progress: !quiet,
            resume: resume || resume_round.is_some(),
            resume_round,
            payloads,
        };
        match host {
            Some(h) => print_json(&crate::launch::run_host(&topo, &out, opts, &h)?),
            None => print_json(&crate::launch::run(&topo, &out, opts)?),
        }
    }
}
