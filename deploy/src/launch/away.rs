//! A host of a run across hosts that is not the learner's: its bridge and its
//! actors. It restarts its own crashed or silent actors, and ends when the
//! learner's host says stop (through the bridge), or with an error naming the log
//! when its bridge fails.

use super::actors::Actors;
use super::bus_dir::BusDir;
use super::roles::Roles;
use super::supervise::{Watch, last_error, start_bridge, wait_or_kill};
use super::{Topology, this_binary};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::Path;
use std::time::{Duration, Instant};

/// What `darl run --host <name>` prints on a host other than the learner's.
#[derive(Debug, Serialize)]
pub struct HostSummary {
    /// This host.
    pub host: String,
    /// Its folder (logs, actor checkpoints, the bridge's report).
    pub out: String,
    /// The run-wide ids of the actors it ran.
    pub actors: Vec<usize>,
    /// Crashed or silent actors it restarted.
    pub actor_restarts: u32,
    /// The checkpoint round its actors resumed from.
    pub resumed_from: Option<u32>,
    /// What its bridge reported (chunks sent, resends, ...), if it printed it.
    pub bridge: Option<serde_json::Value>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// Runs this host's bridge and actors; `resume`: the checkpoint round its actors
/// start from (the one the learner's host resumed from, or they fail as out of step).
pub(super) async fn supervise_away(
    topo: &Topology,
    out: &Path,
    host: &str,
    resume: Option<u32>,
) -> Result<HostSummary> {
    let t0 = Instant::now();
    let bus = BusDir::new();
    let exe = this_binary()?;
    let roles = Roles {
        topo,
        out,
        bus: &bus,
        resume,
        exe: &exe,
        // No recorder here: the learner's host records the run.
        payloads: Default::default(),
    };
    let mut watch = Watch::new(&bus)?;
    bus.restrict();
    // The bridge subscribes to the trajectory service before any actor publishes.
    let mut bridge = start_bridge(topo, host, &bus, out).await?;
    let mut actors = Actors::start(&roles, topo.actors_on(Some(host)), out)?;
    write_pids(out, &bus, &bridge, &actors)?;
    tracing::info!(host, actors = ?actors.ids, "actors started; waiting for the learner's host");
    let silence = Duration::from_secs_f64(topo.heartbeat_timeout_s);
    let mut signals = super::signals::Signals::new()?;
    let log = out.join("bridge.log");
    let mut stopped = false;
    loop {
        if let Some(why) = signals.next().await {
            tracing::warn!("{why}: stopping this host's processes");
            watch.stop_everyone();
            actors.kill().await;
            wait_or_kill(&mut bridge, Duration::from_secs(2)).await;
            return Err(super::Interrupted {
                why,
                detail: format!("this host's logs are in {}", out.display()),
            }
            .into());
        }
        bus.restrict();
        watch.drain();
        stopped |= watch.stop_heard();
        if let Some(st) = bridge.try_wait()? {
            if st.success() {
                break;
            }
            actors.kill().await;
            bail!(
                "the bridge failed ({st}){}; see {}",
                last_error(&log),
                log.display()
            );
        }
        if stopped {
            // The actors heard it too; the bridge delivers their last chunks, then exits.
            continue;
        }
        match actors
            .tend(&mut watch, &roles, out, silence, topo.max_restarts)
            .await
        {
            Ok(true) => write_pids(out, &bus, &bridge, &actors)?,
            Ok(false) => {}
            Err(e) => {
                wait_or_kill(&mut bridge, Duration::from_secs(2)).await;
                return Err(e);
            }
        }
    }
    actors.wait(Duration::from_secs(5)).await;
    let bridge_report = std::fs::read_to_string(&log).ok().and_then(|t| {
        t.lines()
            .rev()
            .find_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
    });
    Ok(HostSummary {
        host: host.to_string(),
        out: out.display().to_string(),
        actors: actors.ids.clone(),
        actor_restarts: actors.restarts,
        resumed_from: resume,
        bridge: bridge_report,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// `processes.json` in this host's folder: the bridge's and the actors' pids (for
/// operators and tests).
fn write_pids(
    out: &Path,
    bus: &BusDir,
    bridge: &tokio::process::Child,
    actors: &Actors,
) -> Result<()> {
    let v = serde_json::json!({
        "bus_prefix": bus.prefix,
        "bridge": bridge.id(),
        "actor_ids": actors.ids,
        "actors": actors.children.iter().map(|a| a.id()).collect::<Vec<_>>(),
    });
    std::fs::write(out.join("processes.json"), v.to_string()).context("writing processes.json")
}
