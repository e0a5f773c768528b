//! The reward server: a frozen ensemble answering request-response queries.
//!
//! One loop: take every request waiting (from any number of clients), check each
//! (wire version, dims, count, finite values, payload length) and refuse the bad
//! ones with a reason, evaluate all good ones as **one** batch on every core, answer
//! each with its slice, publish each request and response on the audit topic (or
//! every k-th), and publish stats about once a second. Bad input never ends the
//! loop; a client that died with a request in flight only costs a failed send.
//! A coalesced pair's reward is the same, bit for bit, as the pair's sent alone:
//! every sum of a row runs in one fixed order, whatever the other rows of its batch
//! (`darl_nn::matmul`).

use crate::error::ServeError;
use crate::evaluator::Evaluator;
use crate::stats::{Stats, StatsReport};
use darl_protocol::bus::{
    self, RewardAuditHeader, RewardReason, RewardRequestHeader, RewardResponseHeader, RewardStatus,
    WIRE_VERSION, audit_kind, reward_flags, role,
};
use darl_reward::Ensemble;
use iceoryx2::node::NodeWaitFailure;
use iceoryx2::prelude::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How to serve; built with [`ServerBuilder`].
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// The ensemble file.
    pub ensemble: PathBuf,
    /// Request-response service name.
    pub service: String,
    /// Isolation (prefix, root folder); `None`: iceoryx2's defaults, so that any
    /// agent with a default config finds the service.
    pub isolation: Option<(String, PathBuf)>,
    /// Most pairs one request may carry.
    pub max_pairs: usize,
    /// Most clients at once.
    pub max_clients: usize,
    /// Evaluation threads.
    pub threads: usize,
    /// Publish every k-th request/response pair on the audit topic (0: none).
    pub audit_every: u64,
    /// Stats period.
    pub stats_every: Duration,
    /// Stop after this long without requests (None: serve until a signal).
    pub idle_exit: Option<Duration>,
}

/// Builder of a [`ServerConfig`] with the defaults of `darl serve`.
pub struct ServerBuilder {
    cfg: ServerConfig,
}

impl ServerBuilder {
    /// Serving `ensemble` on the default service name.
    pub fn new(ensemble: impl Into<PathBuf>) -> Self {
        Self {
            cfg: ServerConfig {
                ensemble: ensemble.into(),
                service: bus::service::REWARD.into(),
                isolation: None,
                max_pairs: 65_536,
                max_clients: 16,
                threads: std::thread::available_parallelism().map_or(2, |n| n.get()),
                audit_every: 1,
                stats_every: Duration::from_secs(1),
                idle_exit: None,
            },
        }
    }
    /// Service name.
    pub fn service(mut self, s: impl Into<String>) -> Self {
        self.cfg.service = s.into();
        self
    }
    /// Bus prefix and root folder.
    pub fn isolation(mut self, prefix: impl Into<String>, root: impl Into<PathBuf>) -> Self {
        self.cfg.isolation = Some((prefix.into(), root.into()));
        self
    }
    /// Most pairs per request.
    pub fn max_pairs(mut self, n: usize) -> Self {
        self.cfg.max_pairs = n.max(1);
        self
    }
    /// Most clients.
    pub fn max_clients(mut self, n: usize) -> Self {
        self.cfg.max_clients = n.max(1);
        self
    }
    /// Evaluation threads.
    pub fn threads(mut self, n: usize) -> Self {
        self.cfg.threads = n.max(1);
        self
    }
    /// Audit sampling (0: no audit).
    pub fn audit_every(mut self, k: u64) -> Self {
        self.cfg.audit_every = k;
        self
    }
    /// Stop when idle this long.
    pub fn idle_exit(mut self, d: Option<Duration>) -> Self {
        self.cfg.idle_exit = d;
        self
    }
    /// The configuration.
    pub fn build(self) -> ServerConfig {
        self.cfg
    }
}

/// FNV-1a of a file's bytes: which ensemble answered (in every response).
pub fn ensemble_hash(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The node of a server or client: on an isolated bus, or on iceoryx2's shared one.
pub fn node(isolation: &Option<(String, PathBuf)>) -> Result<Node<ipc::Service>, ServeError> {
    let isolation = isolation.as_ref().map(|(p, r)| (p.as_str(), r.as_path()));
    Ok(bus::node_for(isolation)?)
}

/// Checks one request; the reason to refuse it, if any.
fn check(
    h: &RewardRequestHeader,
    payload: &[f32],
    od: usize,
    ad: usize,
    max_pairs: usize,
) -> RewardReason {
    if h.wire_version != WIRE_VERSION {
        RewardReason::WireVersion
    } else if h.obs_dim as usize != od || h.act_dim as usize != ad {
        RewardReason::Dims
    } else if h.count == 0 {
        RewardReason::Empty
    } else if h.count as usize > max_pairs {
        RewardReason::TooMany
    } else if payload.len() != h.payload_len() {
        RewardReason::PayloadLength
    } else if payload.iter().any(|v| !v.is_finite()) {
        RewardReason::NonFinite
    } else {
        RewardReason::None
    }
}

/// Serves until SIGINT/SIGTERM (or `idle_exit`); returns the final stats.
/// `on_ready` runs once the service is open (launchers and tests wait for it).
pub fn run(cfg: &ServerConfig, on_ready: impl FnOnce()) -> Result<StatsReport, ServeError> {
    let bytes = std::fs::read(&cfg.ensemble).map_err(|e| ServeError::Io {
        path: cfg.ensemble.clone(),
        source: e,
    })?;
    let hash = ensemble_hash(&bytes);
    drop(bytes);
    let ensemble = Ensemble::load(&cfg.ensemble)?;
    let (od, ad, m) = (ensemble.obs_dim(), ensemble.act_dim(), ensemble.len());
    tracing::info!(
        task = ensemble.task(),
        algo = ensemble.algo(),
        members = m,
        hash = format!("{hash:016x}"),
        service = cfg.service,
        "ensemble loaded"
    );
    let mut eval = Evaluator::new(ensemble, cfg.threads);

    let node = node(&cfg.isolation)?;
    let service = bus::open_reward(&node, &cfg.service, cfg.max_clients)?;
    let server = service
        .server_builder()
        .initial_max_slice_len(1024)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(bus::ipc("server"))?;
    let listener = bus::open_reward_event(&node, &cfg.service)?
        .listener_builder()
        .create()
        .map_err(bus::ipc("listener"))?;
    let done = bus::open_reward_done(&node, &cfg.service)?
        .notifier_builder()
        .create()
        .map_err(bus::ipc("done notifier"))?;
    let audit = bus::open_reward_audit(&node, &cfg.service)?
        .publisher_builder()
        .initial_max_slice_len(1024)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(bus::ipc("audit publisher"))?;
    let stats_pub = bus::open_reward_stats(&node, &cfg.service)?
        .publisher_builder()
        .initial_max_slice_len(1024)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(bus::ipc("stats publisher"))?;
    on_ready();

    let t0 = Instant::now();
    let mut stats = Stats::default();
    let (mut last_stats, mut last_request) = (Instant::now(), Instant::now());
    let mut seq = 0u64;
    // The batch: every good request's rows, back to back.
    let (mut obs, mut act, mut out, mut per_member) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut pending = Vec::new();
    loop {
        if let Err(NodeWaitFailure::TerminationRequest | NodeWaitFailure::Interrupt) =
            node.wait(Duration::ZERO)
        {
            break;
        }
        pending.clear();
        while let Some(req) = server.receive().map_err(bus::ipc("receive"))? {
            pending.push((req, Instant::now()));
            if pending.len() >= 64 {
                break;
            }
        }
        if last_stats.elapsed() >= cfg.stats_every {
            publish_stats(&stats_pub, &stats.report(t0.elapsed().as_secs_f64()));
            last_stats = Instant::now();
        }
        if pending.is_empty() {
            if cfg.idle_exit.is_some_and(|d| last_request.elapsed() > d) {
                break;
            }
            // Clients notify after sending; the timeout bounds the delay for those
            // that do not.
            let _ = listener.timed_wait(|_| {}, Duration::from_millis(2));
            continue;
        }
        last_request = Instant::now();
        obs.clear();
        act.clear();
        let mut want_members = false;
        let mut plan = Vec::with_capacity(pending.len());
        for (req, _) in &pending {
            stats.request();
            let h = *req.user_header();
            let reason = check(&h, req.payload(), od, ad, cfg.max_pairs);
            seq += 1;
            let audit_this = cfg.audit_every > 0 && seq.is_multiple_of(cfg.audit_every);
            if audit_this {
                audit_request(&audit, &h, req.payload(), seq, hash);
            }
            if reason != RewardReason::None {
                stats.refused(reason);
                plan.push((seq, audit_this, reason, 0..0));
                continue;
            }
            let n = h.count as usize;
            let start = act.len() / ad;
            let p = req.payload();
            obs.extend_from_slice(&p[..n * od]);
            act.extend_from_slice(&p[n * od..]);
            want_members |= h.flags & reward_flags::PER_MEMBER != 0;
            plan.push((seq, audit_this, RewardReason::None, start..start + n));
        }
        let rows = act.len() / ad;
        let mut failed = None;
        if rows > 0 {
            out.resize(rows, 0.0);
            per_member.resize(if want_members { rows * m } else { 0 }, 0.0);
            let pm = want_members.then_some(&mut per_member[..]);
            if let Err(e) = eval.evaluate(&obs, &act, &mut out, pm) {
                tracing::error!(error = %e, "evaluation failed");
                failed = Some(RewardReason::Internal);
            }
            let answered = plan.iter().filter(|p| p.2 == RewardReason::None).count() as u64;
            stats.batch(answered, rows as u64);
        }
        for ((req, t_in), (seq, audit_this, reason, range)) in pending.drain(..).zip(plan.drain(..))
        {
            let h = *req.user_header();
            let reason = if reason == RewardReason::None {
                failed.unwrap_or(RewardReason::None)
            } else {
                reason
            };
            let ok = reason == RewardReason::None;
            let members_out = ok && h.flags & reward_flags::PER_MEMBER != 0;
            let n = if ok { range.len() } else { 0 };
            let len = n + if members_out { n * m } else { 0 };
            let resp = RewardResponseHeader {
                wire_version: WIRE_VERSION,
                status: if ok {
                    RewardStatus::Ok
                } else {
                    RewardStatus::Error
                } as u32,
                reason: reason as u32,
                members: m as u32,
                count: n as u32,
                flags: h.flags,
                request_id: h.request_id,
                ensemble_hash: hash,
                server_us: t_in.elapsed().as_micros() as u64,
            };
            let sent = req.loan_slice_uninit(len).map(|mut r| {
                *r.user_header_mut() = resp;
                let rewards = &out[range.clone()];
                let members = &per_member;
                r.write_from_fn(|i| {
                    if i < n {
                        rewards[i]
                    } else {
                        let j = i - n;
                        members[(range.start + j / m) * m + j % m]
                    }
                })
                .send()
            });
            match sent {
                Ok(Ok(())) => stats.latency(resp.server_us),
                // The client died or dropped its request: nothing to answer.
                _ => stats.send_failure(),
            }
            if audit_this {
                audit_response(&audit, &h, &resp, if ok { &out[range] } else { &[] }, seq);
            }
        }
        // Wakes the clients blocked on their answers (each checks its own); one that
        // misses it finds its answer on its next poll.
        let _ = done.notify();
    }
    let report = stats.report(t0.elapsed().as_secs_f64());
    publish_stats(&stats_pub, &report);
    Ok(report)
}

type AuditPublisher = iceoryx2::port::publisher::Publisher<ipc::Service, [f32], RewardAuditHeader>;

fn audit_request(
    p: &AuditPublisher,
    h: &RewardRequestHeader,
    payload: &[f32],
    seq: u64,
    hash: u64,
) {
    let header = RewardAuditHeader {
        wire_version: WIRE_VERSION,
        kind: audit_kind::REQUEST,
        obs_dim: h.obs_dim,
        act_dim: h.act_dim,
        count: h.count,
        seq,
        request_id: h.request_id,
        ensemble_hash: hash,
        ..Default::default()
    };
    if let Ok(mut s) = p.loan_slice_uninit(payload.len()) {
        *s.user_header_mut() = header;
        let _ = s.write_from_slice(payload).send();
    }
}

fn audit_response(
    p: &AuditPublisher,
    req: &RewardRequestHeader,
    resp: &RewardResponseHeader,
    rewards: &[f32],
    seq: u64,
) {
    let header = RewardAuditHeader {
        wire_version: WIRE_VERSION,
        kind: audit_kind::RESPONSE,
        obs_dim: req.obs_dim,
        act_dim: req.act_dim,
        count: resp.count,
        status: resp.status,
        reason: resp.reason,
        seq,
        request_id: req.request_id,
        ensemble_hash: resp.ensemble_hash,
        ..Default::default()
    };
    if let Ok(mut s) = p.loan_slice_uninit(rewards.len()) {
        *s.user_header_mut() = header;
        let _ = s.write_from_slice(rewards).send();
    }
}

fn publish_stats(p: &bus::JsonPublisher, r: &StatsReport) {
    // Stats are advisory: a lost message is not an error.
    let _ = bus::publish_json(p, role::REWARD_SERVER, r);
}
