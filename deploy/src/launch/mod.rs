//! `darl run <topology.toml>`: starts the recorder, the learner and N actors as
//! separate OS processes on an isolated bus, supervises them (a crashed or silent
//! actor is restarted; a crashed learner ends the run and names its last
//! checkpoint), gathers their logs into the run folder, shows progress, stops every
//! child on Ctrl-C, and audits the recorded `run.mcap` at the end.

//!
//! In these files: `topology` (what a run is), `lock` (one run per folder),
//! `bus_dir` (the run's own bus), `roles` (each role's command line), `actors`
//! (one host's actor processes), `supervise` (the loop that starts, watches and
//! stops them; `signals` its beat), and for a run across hosts `cluster` (which bridge a host starts)
//! and `away` (the loop of a host other than the learner's).

mod actors;
mod away;
mod bus_dir;
mod cluster;
mod lock;
mod roles;
mod signals;
mod supervise;
mod topology;

pub use away::HostSummary;
pub use cluster::bridge_binary;
pub use cluster::{BRIDGE_ENV, CREDENTIALS_ENV};
pub use lock::RunLock;
pub use supervise::read_progress;
pub use topology::{ActorGroup, Host, Placement, Topology};

use anyhow::{Context, Result};
use darl_protocol::record::Payloads;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// How `run` behaves.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Show a progress bar.
    pub progress: bool,
    /// Continue from the newest complete checkpoint in the run folder.
    pub resume: bool,
    /// With `resume`: from this checkpoint round instead of the newest.
    pub resume_round: Option<u32>,
    /// What the recording keeps of trajectory chunks and reward-audit pairs: every
    /// float, or digests where the recording is deleted once audited.
    pub payloads: Payloads,
}

/// A run stopped by a signal (Ctrl-C, SIGTERM). Callers that retry a failed run
/// (a campaign restarting a run whose checkpoint no longer loads) must pass it on.
#[derive(Debug)]
pub struct Interrupted {
    /// The signal.
    pub why: &'static str,
    /// Where the partial results or logs are.
    pub detail: String,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "interrupted ({}); {}", self.why, self.detail)
    }
}

impl std::error::Error for Interrupted {}

impl Interrupted {
    /// Whether `e`, or an error it wraps, is an interruption.
    pub fn is_in(e: &anyhow::Error) -> bool {
        e.chain().any(|c| c.is::<Interrupted>())
    }
}

/// The audit of the recorded file, as `run` reports it.
#[derive(Debug, Serialize)]
pub struct AuditBrief {
    /// Path of the recorded MCAP file.
    pub file: String,
    /// Every check passed.
    pub ok: bool,
    /// Messages recorded.
    pub messages: u64,
    /// Messages per topic.
    pub topics: std::collections::BTreeMap<String, u64>,
    /// The first violations, if any.
    pub violations: Vec<String>,
}

/// What `run` prints last.
#[derive(Debug, Serialize)]
pub struct RunSummary {
    /// Run folder.
    pub out: String,
    /// Rounds completed (lines of metrics.jsonl).
    pub rounds: usize,
    /// Mean training return of the last round with finished episodes.
    pub last_return: Option<f64>,
    /// Crashed or silent actors that were restarted.
    pub actor_restarts: u32,
    /// The checkpoint round this run resumed from.
    pub resumed_from: Option<u32>,
    /// The audit of the recording (None when not recorded).
    pub audit: Option<AuditBrief>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The role processes are this same binary (`darl learner`, `darl actor`, `darl
/// recorder`), so a run needs nothing but `darl` (the `darl-learner`, `darl-actor`
/// and `darl-recorder` binaries are the same entry points for operators).
///
/// On Linux that is `/proc/<pid>/exe`, this process's own binary even after its file
/// is replaced (a rebuild under a long campaign): a role started or restarted later
/// runs the same build as its parent, instead of failing on a deleted path or
/// starting whatever the path holds by then.
pub(crate) fn this_binary() -> Result<PathBuf> {
    let own = PathBuf::from(format!("/proc/{}/exe", std::process::id()));
    if own.exists() {
        return Ok(own);
    }
    std::env::current_exe().context("locating the darl binary")
}

/// Where this binary was started from (its folder holds `darl-bridge`); the path as
/// given, without Linux's ` (deleted)` mark of a replaced file.
pub(crate) fn binary_path() -> Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the darl binary")?;
    let s = exe.to_string_lossy();
    Ok(match s.strip_suffix(" (deleted)") {
        Some(p) => PathBuf::from(p),
        None => exe,
    })
}

/// A random number (run secrets of benchmarks), from the OS's hash seed.
pub fn random_u64() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(darl_protocol::bus::unix_ns());
    h.finish()
}

/// Whether `out` holds an interrupted run of exactly `topo` that `--resume` can
/// continue (same topology file, a complete checkpoint short of the end).
pub fn resumable(topo: &Topology, out: &Path) -> bool {
    let same = match (
        std::fs::read_to_string(out.join("topology.toml")),
        toml::to_string(topo),
    ) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    same && darl_learner::checkpoint::latest_complete(
        &darl_learner::checkpoint::dir(out),
        topo.actors,
    )
    .is_some_and(|r| r < topo.rounds)
}

/// Runs the topology into `out`; returns when the learner has finished.
pub fn run(topo: &Topology, out: &Path, opts: RunOptions) -> Result<RunSummary> {
    let _lock = RunLock::acquire(out)?;
    run_locked(topo, out, opts)
}

/// [`run`] in a run folder whose [`RunLock`] the caller holds.
pub fn run_locked(topo: &Topology, out: &Path, opts: RunOptions) -> Result<RunSummary> {
    topo.validate()?;
    if let Some(p) = &topo.placement {
        let names: Vec<&str> = topo.hosts.iter().map(|h| h.name.as_str()).collect();
        anyhow::bail!(
            "this topology runs on several hosts ({}): start it on each with `darl run <topology> --host <name>` (the learner's host is {})",
            names.join(", "),
            p.learner
        );
    }
    start(topo, out, opts, None)
}

/// What `darl run --host` ends with: the run's summary on the learner's host, this
/// host's on any other.
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub enum HostOutcome {
    /// The learner's host: the whole run.
    Run(RunSummary),
    /// Another host: its actors and bridge.
    Host(HostSummary),
}

/// Runs `host`'s share of a topology across hosts into `out` (on the learner's
/// host, the run folder; elsewhere, that host's logs and checkpoints).
pub fn run_host(topo: &Topology, out: &Path, opts: RunOptions, host: &str) -> Result<HostOutcome> {
    topo.validate()?;
    let p = topo.placement.as_ref().with_context(|| {
        format!(
            "--host {host}: the topology has no [[hosts]] and [placement]; run it without --host"
        )
    })?;
    topo.host(host)?;
    let _lock = RunLock::acquire(out)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    if host == p.learner {
        start(topo, out, opts, Some(host)).map(HostOutcome::Run)
    } else {
        // This host's actors resume from their own files; each actor checks that the
        // learner's host resumed from the same round (`darl_actor::ActorError::OutOfStep`).
        let resume = resume_round(topo, out, opts, Some(host))?;
        std::fs::write(out.join("topology.toml"), toml::to_string(topo)?)?;
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()?;
        rt.block_on(away::supervise_away(topo, out, host, resume))
            .map(HostOutcome::Host)
    }
}

/// The checkpoint round this host's roles start from (None: a fresh run, whose
/// folder's older checkpoints [`clear_checkpoints`] clears): the newest round, or `opts.resume_round`,
/// at which the run folder holds every file this host keeps (the learner's on its
/// host, and this host's actors').
fn resume_round(
    topo: &Topology,
    out: &Path,
    opts: RunOptions,
    host: Option<&str>,
) -> Result<Option<u32>> {
    let dir = darl_learner::checkpoint::dir(out);
    if !opts.resume {
        clear_checkpoints(&dir, host.is_some())?;
        return Ok(None);
    }
    let (learner, actors) = kept_on(topo, host);
    let mut rounds = complete_on(topo, out, host);
    if !learner {
        // The learner's host may hold an older round only (the learner stopped in its
        // last round's update), never a newer one: the end is nothing to go on from.
        rounds.retain(|&r| r < topo.rounds);
    }
    let whose = match (learner, actors.len()) {
        (true, n) if n == topo.actors => format!("learner and all {n} actors"),
        (true, 0) => "the learner".to_string(),
        (true, _) => format!("the learner and actors {actors:?}"),
        (false, _) => format!("actors {actors:?}"),
    };
    let r = match opts.resume_round {
        Some(r) => {
            anyhow::ensure!(
                rounds.contains(&r),
                "--resume-round {r}: no complete checkpoint of round {r} ({whose}) in {}; \
                 complete rounds there: {rounds:?}",
                dir.display()
            );
            r
        }
        None => *rounds.last().with_context(|| {
            format!(
                "--resume: no complete checkpoint ({whose}) in {}",
                dir.display()
            )
        })?,
    };
    anyhow::ensure!(
        r < topo.rounds,
        "the checkpoint is at round {r}, the topology ends at {}: nothing to resume",
        topo.rounds
    );
    crate::say!(
        "{}: going on from its checkpoint at round {r} of {}",
        out.display(),
        topo.rounds
    );
    Ok(Some(r))
}

/// A fresh run owns its folder: an older run's checkpoints (another topology, say)
/// must neither outrank this run's files when they are pruned nor be taken for this
/// run's when it is resumed. On one host they are deleted; a host of a run across
/// hosts sets them aside in `checkpoints.prev/` (replacing an older one), because
/// one host started without `--resume` while the others resume must not lose the
/// run.
fn clear_checkpoints(dir: &Path, across_hosts: bool) -> Result<()> {
    let gone = |r: std::io::Result<()>, what: &str, p: &Path| match r {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("{what} {}", p.display()))
        }
        _ => Ok(()),
    };
    if !across_hosts || !dir.exists() {
        return gone(std::fs::remove_dir_all(dir), "deleting", dir);
    }
    let prev = dir.with_file_name("checkpoints.prev");
    gone(std::fs::remove_dir_all(&prev), "deleting", &prev)?;
    gone(std::fs::rename(dir, &prev), "moving aside", dir)?;
    crate::say!(
        "a fresh run: the folder's earlier checkpoints are set aside in {}",
        prev.display()
    );
    Ok(())
}

/// Starts this host's roles of `topo` (all of them for `host` None) and supervises
/// them to the end.
fn start(topo: &Topology, out: &Path, opts: RunOptions, host: Option<&str>) -> Result<RunSummary> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let resume_round = resume_round(topo, out, opts, host)?;
    record_part(out, resume_round)?;
    std::fs::write(out.join("topology.toml"), toml::to_string(topo)?)?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    rt.block_on(supervise::supervise(topo, out, opts, resume_round, host))
}

/// Whose checkpoint files `host` keeps in its run folder (`None`: the one host of
/// the run): whether the learner's, and which actors'.
fn kept_on(topo: &Topology, host: Option<&str>) -> (bool, Vec<u32>) {
    let learner = host.is_none_or(|h| topo.placement.as_ref().is_some_and(|p| p.learner == h));
    let actors = topo.actors_on(host).iter().map(|&i| i as u32).collect();
    (learner, actors)
}

/// The checkpoint rounds, ascending, at which `out` holds every file `host` keeps.
pub(super) fn complete_on(topo: &Topology, out: &Path, host: Option<&str>) -> Vec<u32> {
    let (learner, actors) = kept_on(topo, host);
    darl_learner::checkpoint::complete_rounds(&darl_learner::checkpoint::dir(out), learner, &actors)
}

/// A run folder's `parts.jsonl`: one line per invocation that made rounds of it, its
/// first round and the commit of the binary, so that a run resumed by another build
/// says so. A fresh run starts the file over; a resumed one keeps the lines of the
/// parts before its checkpoint and warns when their commit differs from its own.
fn record_part(out: &Path, resume_round: Option<u32>) -> Result<()> {
    #[derive(Serialize, serde::Deserialize)]
    struct Part {
        from_round: u32,
        commit: String,
    }
    let path = out.join("parts.jsonl");
    let mut parts: Vec<Part> = match resume_round {
        None => Vec::new(),
        Some(r) => std::fs::read_to_string(&path)
            .unwrap_or_default()
            .lines()
            .filter_map(|l| serde_json::from_str::<Part>(l).ok())
            .filter(|p| p.from_round < r)
            .collect(),
    };
    if let Some(r) = resume_round {
        let others: Vec<&str> = parts
            .iter()
            .map(|p| p.commit.as_str())
            .filter(|c| *c != crate::COMMIT)
            .collect();
        if !others.is_empty() {
            crate::say!(
                "warning: {}: its rounds before {r} were made by {}, the rest will be by {} \
                 (parts.jsonl keeps the record)",
                out.display(),
                others.join(", "),
                crate::COMMIT
            );
        }
    }
    parts.push(Part {
        from_round: resume_round.unwrap_or(0),
        commit: crate::COMMIT.into(),
    });
    let mut text = String::new();
    for p in &parts {
        text.push_str(&serde_json::to_string(p)?);
        text.push('\n');
    }
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::Interrupted;
    use anyhow::Context;

    #[test]
    fn an_interruption_is_found_under_context_and_nothing_else_is_one() {
        let e: anyhow::Result<()> = Err(Interrupted {
            why: "Ctrl-C",
            detail: "partial results are in r".into(),
        }
        .into());
        let e = e
            .context("transfer run darl, seed 0")
            .expect_err("an error");
        assert!(Interrupted::is_in(&e));
        assert!(
            e.chain()
                .any(|c| c.to_string() == "interrupted (Ctrl-C); partial results are in r")
        );
        let other = anyhow::anyhow!("checkpoint 40: bad magic").context("transfer run darl");
        assert!(!Interrupted::is_in(&other));
    }

    #[test]
    fn parts_keep_the_commits_of_the_rounds_before_the_checkpoint() {
        let dir = std::env::temp_dir().join(format!("darl-parts-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let read = || std::fs::read_to_string(dir.join("parts.jsonl")).expect("parts");
        let me = crate::COMMIT;
        // An older build made rounds 0-9 and 10-19; the run goes on from round 15.
        std::fs::write(
            dir.join("parts.jsonl"),
            "{\"from_round\":0,\"commit\":\"aaa\"}\n{\"from_round\":10,\"commit\":\"bbb\"}\n",
        )
        .expect("write");
        super::record_part(&dir, Some(15)).expect("resumed");
        assert_eq!(
            read(),
            format!(
                "{{\"from_round\":0,\"commit\":\"aaa\"}}\n{{\"from_round\":10,\"commit\":\"bbb\"}}\n{{\"from_round\":15,\"commit\":\"{me}\"}}\n"
            )
        );
        // From round 10 the part of bbb is redone, so its line goes.
        super::record_part(&dir, Some(10)).expect("resumed");
        assert_eq!(
            read(),
            format!(
                "{{\"from_round\":0,\"commit\":\"aaa\"}}\n{{\"from_round\":10,\"commit\":\"{me}\"}}\n"
            )
        );
        // A fresh run starts the record over.
        super::record_part(&dir, None).expect("fresh");
        assert_eq!(
            read(),
            format!("{{\"from_round\":0,\"commit\":\"{me}\"}}\n")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
