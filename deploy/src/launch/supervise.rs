//! The launcher's loop: starts the roles in order (recorder, reward server, learner,
//! actors), restarts crashed or silent actors, ends the run when the learner ends
//! or a signal arrives, and says why a run failed.

use super::actors::Actors;
use super::bus_dir::BusDir;
use super::cluster;
use super::roles::{Roles, spawn, spawn_niced};
use super::{AuditBrief, RunOptions, RunSummary, Topology, this_binary};
use anyhow::{Context, Result, bail};
use darl_protocol::bus;
use iceoryx2::prelude::*;
use std::collections::HashMap;
use std::path::Path;
use std::time::{Duration, Instant};
use tokio::process::{Child, Command};

/// The launcher's own bus ports: control (to stop everyone) and heartbeats.
pub(super) struct Watch {
    _node: Node<ipc::Service>,
    control: bus::ControlPublisher,
    heartbeats: iceoryx2::port::subscriber::Subscriber<
        ipc::Service,
        [f32],
        darl_protocol::bus::HeartbeatHeader,
    >,
    control_in: iceoryx2::port::subscriber::Subscriber<
        ipc::Service,
        [f32],
        darl_protocol::bus::ControlHeader,
    >,
    pub(super) last_beat: HashMap<u32, Instant>,
    /// The newest policy version each role's heartbeat reported.
    pub(super) version: HashMap<u32, u64>,
}

impl Watch {
    pub(super) fn new(bus: &BusDir) -> Result<Self> {
        let node = bus::node(&bus.prefix, &bus.root)?;
        let control = bus::open_control(&node)?
            .publisher_builder()
            .create()
            .map_err(bus::ipc("control publisher"))?;
        let heartbeats = bus::open_heartbeat(&node)?
            .subscriber_builder()
            .create()
            .map_err(bus::ipc("heartbeat subscriber"))?;
        let control_in = bus::open_control(&node)?
            .subscriber_builder()
            .create()
            .map_err(bus::ipc("control subscriber"))?;
        Ok(Self {
            _node: node,
            control,
            heartbeats,
            control_in,
            last_beat: HashMap::new(),
            version: HashMap::new(),
        })
    }

    /// Whether a stop command has arrived (on another host: the learner's, through
    /// the bridge).
    pub(super) fn stop_heard(&self) -> bool {
        let mut stop = false;
        while let Ok(Some(s)) = self.control_in.receive() {
            stop |= s.user_header().command == darl_protocol::bus::Command::Stop as u32;
        }
        stop
    }

    pub(super) fn stop_everyone(&self) {
        // Best effort: the children are killed after a grace period anyway.
        let _ = bus::send_stop(&self.control);
    }

    pub(super) fn drain(&mut self) {
        while let Ok(Some(s)) = self.heartbeats.receive() {
            let h = s.user_header();
            self.last_beat.insert(h.role, Instant::now());
            self.version.insert(h.role, h.policy_version);
        }
    }
}

/// Starts a role that touches `ready` once it listens (removing a stale one first)
/// and waits for it, as [`wait_ready`] does.
pub(super) async fn start_ready(
    start: impl FnOnce(&Path) -> Result<Child>,
    ready: &Path,
    who: &str,
    log: &Path,
    within: Duration,
) -> Result<Child> {
    let _ = std::fs::remove_file(ready);
    let mut child = start(ready)?;
    wait_ready(&mut child, ready, who, log, within).await?;
    Ok(child)
}

/// Waits until `child` touches its `ready` file (then removes it); an exit or a
/// timeout first is an error naming `who` and its `log`.
async fn wait_ready(
    child: &mut Child,
    ready: &Path,
    who: &str,
    log: &Path,
    within: Duration,
) -> Result<()> {
    let deadline = Instant::now() + within;
    while !ready.exists() {
        if let Some(st) = child.try_wait()? {
            bail!(
                "{who} exited ({st}) before it was ready; see {}",
                log.display()
            );
        }
        if Instant::now() > deadline {
            let _ = child.kill().await;
            bail!(
                "{who} was not ready within {within:?}; see {}",
                log.display()
            );
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let _ = std::fs::remove_file(ready);
    Ok(())
}

/// Ends a run early: the stop command to everyone, then the actors and the learner
/// killed; the recorder gets a moment to close its file, and the bridge (in a run
/// across hosts) to pass the stop on to the other hosts, which then end too.
async fn abort(
    watch: &Watch,
    actors: &mut Actors,
    learner: &mut Child,
    recorder: Option<&mut Child>,
    bridge: Option<&mut Child>,
) {
    watch.stop_everyone();
    actors.kill().await;
    let _ = learner.kill().await;
    if let Some(r) = recorder {
        wait_or_kill(r, Duration::from_secs(3)).await;
    }
    if let Some(b) = bridge {
        // It repeats the stop for 3 s (darl-bridge's LINGER), then exits.
        wait_or_kill(b, Duration::from_secs(6)).await;
    }
}

pub(super) async fn wait_or_kill(child: &mut Child, within: Duration) {
    let deadline = Instant::now() + within;
    while matches!(child.try_wait(), Ok(None)) && Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let _ = child.kill().await;
}

/// Runs the roles of this host: every role on one host (`host` None), or the
/// learner's host of a run across hosts (its bridge, the recorder, a reward
/// server, the learner and the actors placed there).
pub(super) async fn supervise(
    topo: &Topology,
    out: &Path,
    opts: RunOptions,
    resume: Option<u32>,
    host: Option<&str>,
) -> Result<RunSummary> {
    let t0 = Instant::now();
    let bus = BusDir::new();
    let exe = this_binary()?;
    let roles = Roles {
        topo,
        out,
        bus: &bus,
        resume,
        exe: &exe,
        payloads: opts.payloads,
    };
    let mut watch = Watch::new(&bus)?;
    bus.restrict();

    // The recorder subscribes before anyone publishes, so it misses nothing.
    let mcap_path = out.join(match resume {
        Some(r) => format!("run-from-{r}.mcap"),
        None => "run.mcap".into(),
    });
    let mut recorder = None;
    if topo.record {
        let (ready, log) = (out.join(".recorder.ready"), out.join("recorder.log"));
        let start = |ready: &Path| spawn_niced(&exe, roles.recorder(&mcap_path, ready), &log);
        let within = Duration::from_secs(20);
        recorder = Some(start_ready(start, &ready, "the recorder", &log, within).await?);
    }

    // The reward server (a frozen learned reward), before the learner needs it.
    let mut reward_server = None;
    if let Some(ens) = &topo.reward_ensemble {
        let (ready, log) = (
            out.join(".reward-server.ready"),
            out.join("reward-server.log"),
        );
        let start = |ready: &Path| spawn(&exe, roles.reward_server(ens, ready), &log);
        let within = Duration::from_secs(30);
        reward_server = Some(start_ready(start, &ready, "the reward server", &log, within).await?);
    }
    // The bridge to the other hosts, before the learner publishes its first policy.
    let mut bridge = match host {
        Some(h) => Some(start_bridge(topo, h, &bus, out).await?),
        None => None,
    };
    let metrics = out.join("metrics.jsonl");
    if resume.is_none() {
        // A fresh run must not show a previous run's rounds.
        let _ = std::fs::remove_file(&metrics);
    }
    let mut learner = spawn(&exe, roles.learner(), &out.join("learner.log"))?;
    let mut actors = Actors::start(&roles, topo.actors_on(host), out)?;
    write_pids(
        out,
        &bus,
        &learner,
        &actors.children,
        recorder.as_ref(),
        reward_server.as_ref(),
    )?;
    let bar = opts.progress.then(|| {
        let b = indicatif::ProgressBar::new(topo.rounds as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} it  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let first_round = resume.unwrap_or(0) as usize;
    let silence = Duration::from_secs_f64(topo.heartbeat_timeout_s);
    // The other hosts' actors, whose silence ends the run ([`silent_remote`]).
    let mut stopping = false;
    let remote: Vec<(usize, &str)> = match host {
        Some(h) => topo
            .actor_hosts()
            .into_iter()
            .enumerate()
            .filter_map(|(i, a)| a.filter(|&a| a != h).map(|a| (i, a)))
            .collect(),
        None => Vec::new(),
    };
    let mut signals = super::signals::Signals::new()?;
    let status = loop {
        if let Some(why) = signals.next().await {
            tracing::warn!("{why}: stopping every process");
            abort(
                &watch,
                &mut actors,
                &mut learner,
                recorder.as_mut(),
                bridge.as_mut(),
            )
            .await;
            return Err(super::Interrupted {
                why,
                detail: format!("partial results are in {}", out.display()),
            }
            .into());
        }
        bus.restrict();
        watch.drain();
        if let Some(st) = learner.try_wait()? {
            break st;
        }
        let restarted = match actors
            .tend(&mut watch, &roles, out, silence, topo.max_restarts)
            .await
        {
            Ok(r) => r,
            Err(e) => {
                let _ = learner.kill().await;
                return Err(e);
            }
        };
        if let Some(r) = recorder.as_mut()
            && let Some(st) = r.try_wait()?
        {
            // A clean exit is the learner's stop arriving before this tick saw the
            // learner end; anything else cut the recording short.
            if st.success() {
                tracing::debug!("the recorder finished on the learner's stop");
            } else {
                tracing::error!(%st, "the recorder died; {} is cut short (darl audit --repair)", mcap_path.display());
            }
            recorder = None;
        }
        // The learner would wait out its query timeout (minutes) on a dead server.
        if let Some(r) = reward_server.as_mut()
            && let Some(st) = r.try_wait()?
        {
            abort(
                &watch,
                &mut actors,
                &mut learner,
                recorder.as_mut(),
                bridge.as_mut(),
            )
            .await;
            bail!(
                "the reward server died ({st}); see {}",
                out.join("reward-server.log").display()
            );
        }
        // Without its bridge the learner would wait for the other hosts forever.
        if let Some(b) = bridge.as_mut()
            && let Some(st) = b.try_wait()?
        {
            abort(&watch, &mut actors, &mut learner, recorder.as_mut(), None).await;
            let log = out.join("bridge.log");
            bail!(
                "the bridge died ({st}){}; see {}",
                last_error(&log),
                log.display()
            );
        }
        // After the learner's stop the other hosts' actors end while the learner
        // still writes its files: their silence is then no failure.
        stopping |= watch.stop_heard();
        if !stopping && let Some(why) = silent_remote(&remote, &watch, t0, silence) {
            abort(
                &watch,
                &mut actors,
                &mut learner,
                recorder.as_mut(),
                bridge.as_mut(),
            )
            .await;
            bail!("{why}; {}", resume_hint(topo, out, host));
        }
        if restarted {
            write_pids(
                out,
                &bus,
                &learner,
                &actors.children,
                recorder.as_ref(),
                reward_server.as_ref(),
            )?;
        }
        if let Some(b) = &bar {
            let (n, ret) = read_progress(&metrics);
            b.set_position(n as u64);
            let done = n.saturating_sub(first_round);
            let sps = (done * topo.samples_per_round()) as f64 / t0.elapsed().as_secs_f64();
            b.set_message(format!(
                "return {}  {sps:.0} samples/s",
                ret.map_or("-".into(), |r| format!("{r:.0}"))
            ));
        }
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    // The learner's stop command reaches actors, recorder and bridge; make sure, then wait.
    watch.stop_everyone();
    actors.wait(Duration::from_secs(5)).await;
    if let Some(b) = bridge.as_mut() {
        // It repeats the stop to the other hosts for a few seconds, then exits.
        wait_or_kill(b, Duration::from_secs(15)).await;
    }
    if let Some(r) = recorder.as_mut() {
        wait_or_kill(r, Duration::from_secs(15)).await;
    }
    if let Some(mut r) = reward_server {
        // SIGINT: the server finishes and prints its stats into its log.
        if let Some(pid) = r.id() {
            let _ = Command::new("kill")
                .args(["-INT", &pid.to_string()])
                .status()
                .await;
        }
        wait_or_kill(&mut r, Duration::from_secs(5)).await;
    }
    if !status.success() {
        let hint = resume_hint(topo, out, host);
        if let Some(full) = disk_full(out) {
            bail!("the learner failed ({status}): {full}; {hint}");
        }
        let log = out.join("learner.log");
        bail!(
            "the learner failed ({status}){}; see {}; {hint}",
            last_error(&log),
            log.display()
        );
    }
    let (n, last) = read_progress(&metrics);
    drop(watch);
    drop(bus);
    let audit = if topo.record {
        let rep = darl_recorder::audit(&mcap_path)
            .with_context(|| format!("auditing {}", mcap_path.display()))?;
        Some(AuditBrief {
            file: rep.file,
            ok: rep.ok,
            messages: rep.messages,
            topics: rep.topics,
            violations: rep.violations,
        })
    } else {
        None
    };
    Ok(RunSummary {
        out: out.display().to_string(),
        rounds: n,
        last_return: last,
        actor_restarts: actors.restarts,
        resumed_from: resume,
        audit,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Why the run cannot go on, if an actor of another host (`remote`: ids and hosts)
/// has gone quiet: its own host restarts it after `silence`, so twice that without a
/// heartbeat means that host's run has ended (an actor out of step, say) or its
/// link is down, and one never heard from in 5 × `silence` (300 s by default, as
/// long as the other hosts' bridges wait for this one) that its host was never
/// started.
/// Without this the learner would wait for their chunks forever.
fn silent_remote(
    remote: &[(usize, &str)],
    watch: &Watch,
    start: Instant,
    silence: Duration,
) -> Option<String> {
    remote.iter().find_map(|&(i, h)| {
        match watch.last_beat.get(&(bus::role::ACTOR_BASE + i as u32)) {
            Some(t) if t.elapsed() > 2 * silence => Some(format!(
                "actor {i} on host {h} has sent no heartbeat for {:?}: that host's run has \
                 ended or the link to it is down (see its output and logs)",
                2 * silence
            )),
            None if start.elapsed() > 5 * silence => Some(format!(
                "actor {i} on host {h} has sent no heartbeat in the {:?} since this host \
                 started: is `darl run <topology> --host {h}` running there, and can it \
                 reach this host?",
                5 * silence
            )),
            _ => None,
        }
    })
}

/// How to continue a failed run from this host's complete checkpoints.
fn resume_hint(topo: &Topology, out: &Path, host: Option<&str>) -> String {
    let rounds = super::complete_on(topo, out, host);
    let dir = darl_learner::checkpoint::dir(out);
    match (rounds.last(), host) {
        (Some(r), None) => format!(
            "its last checkpoint is round {r} in {}; continue with `darl run <topology> --out {} --resume`",
            dir.display(),
            out.display(),
        ),
        // The other hosts may hold other rounds: their errors name the one to take.
        (Some(_), Some(_)) => format!(
            "this host's checkpoints in {} are complete at rounds {rounds:?}; continue with \
             `--resume` on every host, or `--resume-round <round>` on every host with a round \
             they all hold (an actor out of step names it)",
            dir.display()
        ),
        (None, _) => "it left no complete checkpoint".into(),
    }
}

/// Starts `host`'s bridge (logging to `bridge.log` in `out`) and waits until its
/// ports are open.
pub(super) async fn start_bridge(
    topo: &Topology,
    host: &str,
    bus: &BusDir,
    out: &Path,
) -> Result<Child> {
    let bin = cluster::bridge_binary()?;
    let (ready, log) = (out.join(".bridge.ready"), out.join("bridge.log"));
    let args = cluster::bridge_args(topo, host, bus, &ready)?;
    let start = |_: &Path| spawn(&bin, args.argv(), &log);
    start_ready(start, &ready, "the bridge", &log, Duration::from_secs(60)).await
}

/// `: <the last line of log that mentions an error>`, or nothing.
pub(super) fn last_error(log: &Path) -> String {
    std::fs::read_to_string(log)
        .ok()
        .and_then(|t| {
            t.lines()
                .rev()
                .find(|l| l.contains("error"))
                .map(|l| format!(": {}", l.trim()))
        })
        .unwrap_or_default()
}

/// `processes.json` in the run folder: the pids of the live children (for operators and tests).
fn write_pids(
    out: &Path,
    bus: &BusDir,
    learner: &Child,
    actors: &[Child],
    recorder: Option<&Child>,
    reward_server: Option<&Child>,
) -> Result<()> {
    let v = serde_json::json!({
        "bus_prefix": bus.prefix,
        "learner": learner.id(),
        "actors": actors.iter().map(|a| a.id()).collect::<Vec<_>>(),
        "recorder": recorder.and_then(|r| r.id()),
        "reward_server": reward_server.and_then(|r| r.id()),
    });
    std::fs::write(out.join("processes.json"), v.to_string()).context("writing processes.json")
}

/// Rounds done and the newest training return, from the learner's metrics file.
pub fn read_progress(path: &Path) -> (usize, Option<f64>) {
    let Ok(text) = std::fs::read_to_string(path) else {
        return (0, None);
    };
    let mut n = 0;
    let mut last = None;
    for line in text.lines() {
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(line) {
            n += 1;
            if let Some(r) = v["train_return"].as_f64() {
                last = Some(r);
            }
        }
    }
    (n, last)
}

/// Why a role's failure was probably the disk's, if it was: a probe write into the
/// run folder runs out of space. Its log may be cut short for the same reason, so the
/// launcher says it here.
fn disk_full(out: &Path) -> Option<String> {
    let probe = out.join(".space-probe");
    let r = std::fs::write(&probe, vec![0u8; 64 * 1024]);
    let _ = std::fs::remove_file(&probe);
    match r {
        Err(e) if e.kind() == std::io::ErrorKind::StorageFull => Some(format!(
            "the disk under {} is full (its logs may be cut short too); free space there \
             or give the run another folder",
            out.display()
        )),
        _ => None,
    }
}
