//! This host's actor processes: started with their run-wide ids, restarted when
//! they crash or go silent, stopped at the end. The same on the learner's host and
//! on any other host of a run.

use super::roles::{Roles, spawn};
use super::supervise::{Watch, last_error, wait_or_kill};
use anyhow::{Result, bail};
use darl_protocol::bus::role;
use std::path::Path;
use std::time::{Duration, Instant};
use tokio::process::Child;

/// The actors of one host.
pub(super) struct Actors {
    /// Run-wide actor ids, in start order.
    pub ids: Vec<usize>,
    /// Their processes, in the same order.
    pub children: Vec<Child>,
    started: Vec<Instant>,
    /// Restarts so far.
    pub restarts: u32,
}

impl Actors {
    /// Starts actors `ids`, each logging to `actor-<id>.log` in `out`.
    pub fn start(roles: &Roles, ids: Vec<usize>, out: &Path) -> Result<Self> {
        let mut children = Vec::new();
        let mut started = Vec::new();
        for &i in &ids {
            children.push(spawn(roles.exe, roles.actor(i, false), &log(out, i))?);
            started.push(Instant::now());
        }
        Ok(Self {
            ids,
            children,
            started,
            restarts: 0,
        })
    }

    /// Kills actors silent for longer than `silence` and restarts crashed ones (at
    /// most `max_restarts` in all). Returns whether any was restarted.
    pub async fn tend(
        &mut self,
        watch: &mut Watch,
        roles: &Roles<'_>,
        out: &Path,
        silence: Duration,
        max_restarts: u32,
    ) -> Result<bool> {
        let mut restarted = false;
        for k in 0..self.children.len() {
            let i = self.ids[k];
            let role = role::ACTOR_BASE + i as u32;
            let a = &mut self.children[k];
            let last = watch
                .last_beat
                .get(&role)
                .copied()
                .unwrap_or(self.started[k]);
            if last.elapsed() > silence && matches!(a.try_wait(), Ok(None)) {
                tracing::warn!(actor = i, "no heartbeat for {silence:?}: killing it");
                let _ = a.kill().await;
            }
            if let Some(st) = a.try_wait()?
                && !st.success()
            {
                if st.code() == Some(i32::from(darl_actor::EXIT_OUT_OF_STEP)) {
                    // A restart would go on from the wrong state.
                    let log = log(out, i);
                    bail!(
                        "actor {i} cannot continue this run{}; see {}",
                        last_error(&log),
                        log.display()
                    );
                }
                self.restarts += 1;
                if self.restarts > max_restarts {
                    bail!(
                        "actors crashed {} times (see {}/actor-*.log); giving up",
                        self.restarts,
                        out.display()
                    );
                }
                // Until it takes a policy its state is its starting checkpoint's, so
                // it starts from that again, exactly and with the same check; after,
                // it takes whatever policy the learner is at.
                let start = u64::from(roles.resume.unwrap_or(0));
                let restart = watch.version.get(&role).is_some_and(|&v| v > start);
                tracing::warn!(actor = i, %st, restart, "actor crashed; restarting");
                *a = spawn(roles.exe, roles.actor(i, restart), &log(out, i))?;
                self.started[k] = Instant::now();
                watch.last_beat.remove(&role);
                restarted = true;
            }
        }
        Ok(restarted)
    }

    /// Kills every actor.
    pub async fn kill(&mut self) {
        for a in self.children.iter_mut() {
            let _ = a.kill().await;
        }
    }

    /// Waits for every actor up to `within` each, then kills what is left.
    pub async fn wait(&mut self, within: Duration) {
        for a in self.children.iter_mut() {
            wait_or_kill(a, within).await;
        }
    }
}

fn log(out: &Path, i: usize) -> std::path::PathBuf {
    out.join(format!("actor-{i}.log"))
}
