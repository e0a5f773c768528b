//! What the server counts: requests, pairs, refusals by reason, latency percentiles.

use darl_protocol::bus::RewardReason;
use serde::Serialize;
use std::collections::BTreeMap;

/// Latencies kept for the percentiles (the most recent ones).
const WINDOW: usize = 100_000;

/// Running counters of a server.
#[derive(Debug, Default)]
pub struct Stats {
    requests: u64,
    answered: u64,
    pairs: u64,
    batches: u64,
    refused: BTreeMap<&'static str, u64>,
    send_failures: u64,
    latencies_us: Vec<u32>,
    next: usize,
}

/// A snapshot of the server's running statistics (published as JSON and printed at exit).
#[derive(Debug, Clone, Serialize)]
pub struct StatsReport {
    /// Requests received.
    pub requests: u64,
    /// Requests answered with rewards.
    pub answered: u64,
    /// Pairs evaluated.
    pub pairs: u64,
    /// Batched evaluations (several requests are coalesced into one).
    pub batches: u64,
    /// Refused requests by reason.
    pub refused: BTreeMap<&'static str, u64>,
    /// Responses that could not be delivered (client gone).
    pub send_failures: u64,
    /// Server-side latency percentiles over the most recent requests, in ms.
    pub p50_ms: f64,
    /// 99th percentile.
    pub p99_ms: f64,
    /// Seconds since the server started.
    pub uptime_s: f64,
}

impl Stats {
    /// A request arrived.
    pub fn request(&mut self) {
        self.requests += 1;
    }

    /// A request was refused.
    pub fn refused(&mut self, r: RewardReason) {
        *self.refused.entry(r.name()).or_default() += 1;
    }

    /// A batch of `pairs` pairs was evaluated for `answered` requests.
    pub fn batch(&mut self, answered: u64, pairs: u64) {
        self.batches += 1;
        self.answered += answered;
        self.pairs += pairs;
    }

    /// A response could not be sent.
    pub fn send_failure(&mut self) {
        self.send_failures += 1;
    }

    /// One request's server-side latency.
    pub fn latency(&mut self, us: u64) {
        let v = us.min(u32::MAX as u64) as u32;
        if self.latencies_us.len() < WINDOW {
            self.latencies_us.push(v);
        } else {
            self.latencies_us[self.next] = v;
            self.next = (self.next + 1) % WINDOW;
        }
    }

    /// The counters now.
    pub fn report(&self, uptime_s: f64) -> StatsReport {
        let mut l = self.latencies_us.clone();
        l.sort_unstable();
        let pct = |p: f64| {
            if l.is_empty() {
                0.0
            } else {
                l[((l.len() - 1) as f64 * p).round() as usize] as f64 / 1000.0
            }
        };
        StatsReport {
            requests: self.requests,
            answered: self.answered,
            pairs: self.pairs,
            batches: self.batches,
            refused: self.refused.clone(),
            send_failures: self.send_failures,
            p50_ms: pct(0.5),
            p99_ms: pct(0.99),
            uptime_s,
        }
    }
}
