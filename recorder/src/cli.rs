//! Command lines of the recorder and of the audit, shared by `darl-recorder` and `darl`.

use crate::{RecorderConfig, audit, repair, run};
use anyhow::{Context, Result};
use clap::Parser;
use darl_protocol::Argv;
use darl_protocol::record::Payloads;
use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Arguments of the recorder process.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(
    name = "darl-recorder",
    about = "DARL-rs recorder: every topic into MCAP"
)]
pub struct RecorderArgs {
    /// Bus prefix of the run (with --root; without both: iceoryx2's default bus).
    #[arg(long, requires = "root")]
    pub prefix: Option<String>,
    /// Bus root folder of the run.
    #[arg(long, requires = "prefix")]
    pub root: Option<PathBuf>,
    /// MCAP file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// A TOML or text file stored whole as metadata `config` (key `text`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Touch this file when subscribed (for launchers).
    #[arg(long)]
    pub ready_file: Option<PathBuf>,
    /// Also record the audit topic of this reward service (repeatable).
    #[arg(long)]
    pub reward_service: Vec<String>,
    /// What to keep of trajectory chunks and reward-audit pairs: `full` (every
    /// float) or `digest` (headers, float counts, non-finite counts and CRC-32s:
    /// what the audit checks, for a recording deleted once audited).
    #[arg(long, default_value = "full")]
    pub payloads: Payloads,
}

impl RecorderArgs {
    /// The command line that parses back to these arguments (for launchers).
    pub fn argv(&self) -> Argv {
        let mut v = Argv::default();
        v.opt("prefix", self.prefix.as_ref())
            .opt_path("root", self.root.as_deref())
            .path("out", &self.out)
            .opt_path("config", self.config.as_deref())
            .opt_path("ready-file", self.ready_file.as_deref());
        for s in &self.reward_service {
            v.flag("reward-service", s);
        }
        if self.payloads != Payloads::Full {
            v.flag("payloads", self.payloads);
        }
        v
    }
}

/// Runs the recorder inside a span; maps the outcome to an exit code.
pub fn main(a: RecorderArgs) -> ExitCode {
    let span = tracing::info_span!("recorder");
    let _guard = span.enter();
    match run_main(a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => darl_protocol::failure("darl-recorder", &*e),
    }
}

fn run_main(a: RecorderArgs) -> Result<()> {
    let mut metadata = BTreeMap::new();
    if let Some(p) = &a.config {
        let text =
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
        metadata.insert("text".to_string(), text);
        metadata.insert("path".to_string(), p.display().to_string());
    }
    let cfg = RecorderConfig {
        isolation: a.prefix.zip(a.root),
        out: a.out,
        metadata,
        ready_file: a.ready_file,
        flush_every: Duration::from_secs(1),
        linger: Duration::from_millis(300),
        reward_services: a.reward_service,
        payloads: a.payloads,
    };
    let stats = run(&cfg).context("recording")?;
    Ok(darl_protocol::print_line(serde_json::to_string(&stats)?)?)
}

/// Arguments of `darl audit`.
#[derive(Parser)]
pub struct AuditArgs {
    /// The recorded file (run.mcap).
    pub file: PathBuf,
    /// Rewrite the readable part of a damaged or truncated file into this new file,
    /// then audit that.
    #[arg(long)]
    pub repair: Option<PathBuf>,
}

/// Audits (and optionally repairs) a file; the last stdout line is the JSON report.
/// Exit code 1 on a violation, 2 when the file cannot be read at all.
pub fn audit_main(a: AuditArgs) -> ExitCode {
    // writeln!, not eprintln!/println!: those panic when the stream is closed
    // (`darl audit f | head`), and the report or error would be lost in a panic.
    let mut err = std::io::stderr();
    let target = match &a.repair {
        Some(out) => match repair(&a.file, out) {
            Ok(r) => {
                let _ = writeln!(
                    err,
                    "repaired: {} messages, {} metadata records into {}{}",
                    r.messages,
                    r.metadata,
                    r.out,
                    r.stopped
                        .as_deref()
                        .map(|s| format!(" (reading stopped: {s})"))
                        .unwrap_or_default()
                );
                out.clone()
            }
            Err(e) => {
                let text = darl_protocol::error_text(&e);
                let _ = writeln!(err, "darl audit: repair failed: {text}");
                return ExitCode::from(2);
            }
        },
        None => a.file.clone(),
    };
    match audit(&target) {
        Ok(rep) => {
            for v in &rep.violations {
                let _ = writeln!(err, "violation: {v}");
            }
            match serde_json::to_string(&rep) {
                Ok(s) => {
                    if let Err(e) = darl_protocol::print_line(s) {
                        let _ = writeln!(err, "darl audit: {e}");
                        return ExitCode::from(2);
                    }
                }
                Err(e) => {
                    let _ = writeln!(err, "darl audit: {e}");
                    return ExitCode::from(2);
                }
            }
            if rep.ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
        Err(e) => {
            let _ = writeln!(err, "darl audit: {}", darl_protocol::error_text(&e));
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod argv_tests {
    use super::*;

    #[test]
    fn argv_parses_back_to_the_same_arguments() {
        // Every field away from its default, so that a flag argv() forgot shows up.
        let a = RecorderArgs {
            prefix: Some("run_1".into()),
            root: Some("/tmp/bus root".into()),
            out: "/tmp/run.mcap".into(),
            config: Some("/tmp/topology.toml".into()),
            ready_file: Some("/tmp/ready".into()),
            reward_service: vec!["darl/reward".into(), "darl/other".into()],
            payloads: Payloads::Digest,
        };
        assert_eq!(
            RecorderArgs::try_parse_from(a.argv().with_program("x")).expect("parses"),
            a
        );
    }
}
