//! The command line of the reward server, shared by `darl-reward-server` and `darl serve`.

use crate::server::{ServerBuilder, run};
use anyhow::{Context, Result};
use clap::Parser;
use darl_protocol::Argv;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Most pairs per request unless `--max-pairs` says otherwise.
pub const DEFAULT_MAX_PAIRS: usize = 65_536;

/// Arguments of the reward server.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(name = "darl-reward-server", about = "DARL-rs reward server")]
pub struct ServeArgs {
    /// The reward ensemble file (from `darl learn`).
    #[arg(long)]
    pub ensemble: PathBuf,
    /// Service name.
    #[arg(long, default_value = darl_protocol::bus::service::REWARD)]
    pub service: String,
    /// Bus prefix (with --root: an isolated bus; without: iceoryx2's defaults).
    #[arg(long, requires = "root")]
    pub prefix: Option<String>,
    /// Bus root folder.
    #[arg(long, requires = "prefix")]
    pub root: Option<PathBuf>,
    /// Most pairs per request.
    #[arg(long, default_value_t = DEFAULT_MAX_PAIRS)]
    pub max_pairs: usize,
    /// Evaluation threads (default: the cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Publish every k-th request and response on the audit topic (0: none).
    #[arg(long, default_value_t = 1)]
    pub audit_every: u64,
    /// Exit after this many seconds without requests.
    #[arg(long, value_parser = darl_protocol::argv::seconds)]
    pub idle_exit_s: Option<f64>,
    /// Touch this file once the service is open.
    #[arg(long)]
    pub ready_file: Option<PathBuf>,
}

impl ServeArgs {
    /// A server of `ensemble` with every other argument at its default.
    pub fn new(ensemble: PathBuf) -> Self {
        Self {
            ensemble,
            service: darl_protocol::bus::service::REWARD.into(),
            prefix: None,
            root: None,
            max_pairs: DEFAULT_MAX_PAIRS,
            threads: None,
            audit_every: 1,
            idle_exit_s: None,
            ready_file: None,
        }
    }

    /// The command line that parses back to these arguments (for launchers).
    pub fn argv(&self) -> Argv {
        let mut v = Argv::default();
        v.path("ensemble", &self.ensemble)
            .flag("service", &self.service)
            .opt("prefix", self.prefix.as_ref())
            .opt_path("root", self.root.as_deref())
            .flag("max-pairs", self.max_pairs)
            .opt("threads", self.threads)
            .flag("audit-every", self.audit_every)
            .opt("idle-exit-s", self.idle_exit_s)
            .opt_path("ready-file", self.ready_file.as_deref());
        v
    }
}

/// Runs the server inside a span; prints its final stats as JSON; maps errors to an
/// exit code.
pub fn main(a: ServeArgs) -> ExitCode {
    let span = tracing::info_span!("reward-server");
    let _guard = span.enter();
    match run_main(a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => darl_protocol::failure("darl-reward-server", &*e),
    }
}

fn run_main(a: ServeArgs) -> Result<()> {
    let mut b = ServerBuilder::new(&a.ensemble)
        .service(a.service)
        .max_pairs(a.max_pairs)
        .audit_every(a.audit_every)
        .idle_exit(a.idle_exit_s.map(Duration::from_secs_f64));
    if let (Some(p), Some(r)) = (a.prefix, a.root) {
        b = b.isolation(p, r);
    }
    if let Some(t) = a.threads {
        b = b.threads(t);
    }
    let cfg = b.build();
    let ready = a.ready_file.clone();
    let mut ready_err = None;
    let report = run(&cfg, || {
        if let Some(f) = &ready
            && let Err(e) = std::fs::write(f, b"ready\n")
        {
            ready_err = Some(e);
        }
    })
    .with_context(|| format!("serving {}", a.ensemble.display()))?;
    if let Some(e) = ready_err {
        return Err(anyhow::Error::from(e).context("writing the ready file"));
    }
    Ok(darl_protocol::print_line(serde_json::to_string(&report)?)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_has_the_command_line_defaults_and_argv_parses_back() {
        let plain =
            ServeArgs::try_parse_from(["x", "--ensemble", "/tmp/r.ensemble"]).expect("parses");
        assert_eq!(ServeArgs::new("/tmp/r.ensemble".into()), plain);
        // Every field away from its default, so that a flag argv() forgot shows up.
        let a = ServeArgs {
            ensemble: "/tmp/a b.ensemble".into(),
            service: "darl/other".into(),
            prefix: Some("run_1".into()),
            root: Some("/tmp/bus".into()),
            max_pairs: 17,
            threads: Some(3),
            audit_every: 4,
            idle_exit_s: Some(1.5),
            ready_file: Some("/tmp/ready".into()),
        };
        assert_eq!(
            ServeArgs::try_parse_from(a.argv().with_program("x")).expect("parses"),
            a
        );
    }
}
