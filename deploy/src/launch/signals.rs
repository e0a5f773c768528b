//! The beat of a launcher's loop: a tick every 200 ms, or the signal that ends it.

use anyhow::{Context, Result};
use std::future::Future;
use std::pin::Pin;
use std::time::Duration;
use tokio::signal::unix::{Signal, SignalKind, signal};
use tokio::time::Interval;

/// Ticks, Ctrl-C and SIGTERM (a killed launcher must not leave its role processes
/// running), shared by the learner's machine (`supervise`) and the others (`away`).
pub(super) struct Signals {
    tick: Interval,
    ctrl_c: Pin<Box<dyn Future<Output = std::io::Result<()>> + Send>>,
    term: Signal,
}

impl Signals {
    /// Installs the handlers; must run inside the tokio runtime.
    pub fn new() -> Result<Self> {
        Ok(Self {
            tick: tokio::time::interval(Duration::from_millis(200)),
            ctrl_c: Box::pin(tokio::signal::ctrl_c()),
            term: signal(SignalKind::terminate()).context("installing the SIGTERM handler")?,
        })
    }

    /// Waits for the next tick: `None`, or the signal that came first.
    pub async fn next(&mut self) -> Option<&'static str> {
        tokio::select! {
            _ = &mut self.ctrl_c => Some("Ctrl-C"),
            _ = self.term.recv() => Some("SIGTERM"),
            _ = self.tick.tick() => None,
        }
    }
}
