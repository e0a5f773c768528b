//! One host's bridge between its iceoryx2 bus and zenoh.
//!
//! On the learner's host ("home") it sends every policy and control command the
//! local bus carries to the other hosts, and republishes on the local bus every
//! trajectory chunk and heartbeat they send, so that the learner and the recorder
//! see one bus. On any other host ("away") it does the reverse. What is republished
//! is the message as it was sent: same header, same payload.
//!
//! - Policies are latest-value: each new one goes at once, and the newest goes again
//!   every second (late joiners, a link that came back). The far side republishes a
//!   version only once.
//! - Trajectory chunks are exactly-once ([`crate::reliable`]): zenoh's reliable,
//!   blocking publication, plus acknowledgements and resends for a link that drops.
//!   Only chunks block; policies, control and acks drop when a link is congested
//!   (they are repeated), so one dead link cannot stall the learner's host.
//! - Control commands (stop) go like policies, and the home bridge lingers a few
//!   seconds after a stop so that every host hears it; a signal to the home bridge
//!   (Ctrl-C on the learner's host) sends a stop first.

use crate::credentials::Credentials;
use crate::keys::Keys;
use crate::reliable::{Inbox, Outbox};
use crate::session::{self, Endpoints};
use crate::{BridgeArgs, BridgeError, wire};
use darl_protocol::bus::{self, Command, ControlHeader, HeartbeatHeader, service};
use iceoryx2::node::NodeWaitFailure;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::*;
use serde_json::json;
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::handlers::FifoChannel;
use zenoh::qos::CongestionControl;

/// How often the newest policy and control command go again.
const REPEAT: Duration = Duration::from_secs(1);
/// How long an unacknowledged chunk waits before it goes again.
const RESEND_AFTER: Duration = Duration::from_secs(2);
/// How long the home bridge keeps repeating a stop before it exits.
const LINGER: Duration = Duration::from_secs(3);
/// How long an away bridge tries to deliver its last chunks after a stop.
const FLUSH: Duration = Duration::from_secs(10);
/// How often an away bridge offers its kept policy to new subscribers.
const UPDATE_CONNECTIONS: Duration = Duration::from_millis(50);
/// How long a republish may wait for a full local queue.
const LOCAL_BACKPRESSURE: Duration = Duration::from_secs(60);

/// What one bridge did, printed as JSON when it exits.
#[derive(Debug, Default, Clone, serde::Serialize)]
pub struct BridgeReport {
    /// This host.
    pub host: String,
    /// The learner's host (true) or another.
    pub home: bool,
    /// Policies sent (home) or republished (away).
    pub policies: u64,
    /// Chunks sent (away) or republished (home).
    pub chunks: u64,
    /// Chunk resends after a missing acknowledgement (away).
    pub resent: u64,
    /// Chunk copies dropped as already republished (home).
    pub duplicates: u64,
    /// Heartbeats carried.
    pub heartbeats: u64,
    /// Messages that did not decode (dropped with a warning).
    pub bad_messages: u64,
    /// Whether it ended on a stop command (false: a signal).
    pub stopped: bool,
}

/// Runs the bridge of `a` until the run stops, a signal, or an error.
pub fn run(a: &BridgeArgs) -> Result<BridgeReport, BridgeError> {
    let keys = Keys::new(&a.run_key).map_err(BridgeError::Config)?;
    let cred = Credentials::load(&a.credentials)?;
    let endpoints = Endpoints {
        listen: a.listen.clone(),
        connect: a.connect.clone(),
    };
    let config = session::config(&endpoints, &cred, &a.root.join("zenoh-peers"))?;
    let z = session::open(config)?;
    let node = bus::node(&a.prefix, &a.root)?;
    // Random enough per process: a restarted bridge must not reuse sequence numbers.
    let epoch = bus::unix_ns() ^ ((std::process::id() as u64) << 48);
    let mut report = BridgeReport {
        host: a.host.clone(),
        home: a.home,
        ..Default::default()
    };
    if a.home {
        home(a, &keys, &z, &node, epoch, &mut report)?;
    } else {
        away(a, &keys, &z, &node, epoch, &mut report)?;
    }
    let _ = z.close().wait();
    Ok(report)
}

fn zerr(what: &str) -> impl FnOnce(zenoh::Error) -> BridgeError + '_ {
    move |e| BridgeError::Zenoh(format!("{what}: {e}"))
}

fn ready(a: &BridgeArgs) -> Result<(), BridgeError> {
    if let Some(p) = &a.ready_file {
        std::fs::write(p, b"").map_err(|e| {
            BridgeError::Config(format!("writing the ready file {}: {e}", p.display()))
        })?;
    }
    tracing::info!(host = %a.host, home = a.home, "bridge ready");
    Ok(())
}

/// Puts control command `h` to the other hosts as message `seq` (then the next
/// number); returns the message, which the home bridge repeats.
fn put_control(
    z_control: &zenoh::pubsub::Publisher<'_>,
    epoch: u64,
    seq: &mut u64,
    h: &ControlHeader,
) -> Result<Vec<u8>, BridgeError> {
    let m = wire::control(epoch, *seq, h);
    *seq += 1;
    z_control
        .put(m.clone())
        .wait()
        .map_err(zerr("control put"))?;
    Ok(m)
}

/// Whether the process was asked to end (SIGINT, SIGTERM).
fn signalled(node: &Node<ipc::Service>) -> bool {
    matches!(
        node.wait(Duration::ZERO),
        Err(NodeWaitFailure::TerminationRequest | NodeWaitFailure::Interrupt)
    )
}

fn idle() {
    std::thread::sleep(Duration::from_micros(500));
}

/// The learner's host: policies and control out, chunks and heartbeats in.
fn home(
    a: &BridgeArgs,
    keys: &Keys,
    z: &zenoh::Session,
    node: &Node<ipc::Service>,
    epoch: u64,
    report: &mut BridgeReport,
) -> Result<(), BridgeError> {
    let policy_sub = bus::open_policy(node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("policy subscriber"))?;
    let control_sub = bus::open_control(node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("control subscriber"))?;
    let traj_pub = bus::open_trajectory(node)?
        .publisher_builder()
        .initial_max_slice_len(1024)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .set_backpressure_handler(|info: &BackpressureInfo| {
            if info.elapsed_time < LOCAL_BACKPRESSURE {
                BackpressureAction::Retry
            } else {
                BackpressureAction::DiscardDataAndFail
            }
        })
        .create()
        .map_err(bus::ipc("trajectory publisher"))?;
    let traj_note = bus::open_event(node, service::TRAJECTORY_EVENT)?
        .notifier_builder()
        .create()
        .map_err(bus::ipc("trajectory notifier"))?;
    let hb_pub = bus::open_heartbeat(node)?
        .publisher_builder()
        .create()
        .map_err(bus::ipc("heartbeat publisher"))?;
    // Latest-value messages drop rather than block: the newest goes again every
    // second, and a link that is down to one host must not stall the others.
    let z_policy = z
        .declare_publisher(keys.policy())
        .congestion_control(CongestionControl::Drop)
        .wait()
        .map_err(zerr("policy publisher"))?;
    let z_control = z
        .declare_publisher(keys.control())
        .congestion_control(CongestionControl::Drop)
        .wait()
        .map_err(zerr("control publisher"))?;
    let z_traj = z
        .declare_subscriber(keys.trajectory_all())
        .with(FifoChannel::new(4096))
        .wait()
        .map_err(zerr("trajectory subscriber"))?;
    let z_hb = z
        .declare_subscriber(keys.heartbeat_all())
        .with(FifoChannel::new(1024))
        .wait()
        .map_err(zerr("heartbeat subscriber"))?;
    ready(a)?;

    let mut inbox = Inbox::default();
    let (mut newest_policy, mut newest_control) = (None::<Vec<u8>>, None::<Vec<u8>>);
    let mut control_seq = 0u64;
    let mut last_repeat = Instant::now();
    let mut stop_at = None::<Instant>;
    let mut interrupted = false;
    loop {
        if !interrupted && signalled(node) {
            interrupted = true;
            if stop_at.is_none() {
                // Ctrl-C on the learner's host reaches this bridge as well as the
                // launcher: tell the other hosts to stop, as the learner's stop would,
                // so that they end now instead of after their wait for this host.
                tracing::info!("signal: telling every host to stop");
                let h = ControlHeader {
                    wire_version: bus::WIRE_VERSION,
                    command: Command::Stop as u32,
                };
                newest_control = Some(put_control(&z_control, epoch, &mut control_seq, &h)?);
                stop_at = Some(Instant::now());
            }
        }
        let mut busy = false;
        while let Some(s) = policy_sub.receive().map_err(bus::ipc("policy receive"))? {
            let m = wire::policy(epoch, s.user_header(), s.payload());
            z_policy.put(m.clone()).wait().map_err(zerr("policy put"))?;
            newest_policy = Some(m);
            report.policies += 1;
            busy = true;
        }
        while let Some(s) = control_sub.receive().map_err(bus::ipc("control receive"))? {
            let h = *s.user_header();
            newest_control = Some(put_control(&z_control, epoch, &mut control_seq, &h)?);
            if h.command == Command::Stop as u32 && stop_at.is_none() {
                tracing::info!("stop: telling every host");
                stop_at = Some(Instant::now());
            }
            busy = true;
        }
        if last_repeat.elapsed() >= REPEAT {
            last_repeat = Instant::now();
            for m in newest_policy.iter() {
                z_policy.put(m.clone()).wait().map_err(zerr("policy put"))?;
            }
            for m in newest_control.iter() {
                z_control
                    .put(m.clone())
                    .wait()
                    .map_err(zerr("control put"))?;
            }
        }
        while let Ok(Some(sample)) = z_traj.try_recv() {
            busy = true;
            let host = Keys::host_of(sample.key_expr().as_str()).to_string();
            let bytes = sample.payload().to_bytes();
            let e = match wire::decode(&bytes) {
                Ok(e) if e.kind == wire::Kind::Trajectory => e,
                Ok(e) => {
                    report.bad_messages += 1;
                    tracing::warn!(%host, kind = ?e.kind, "not a chunk on the trajectory key");
                    continue;
                }
                Err(err) => {
                    report.bad_messages += 1;
                    tracing::warn!(%host, %err, "dropped a message");
                    continue;
                }
            };
            if inbox.first_time(&host, e.epoch, e.seq) {
                let (h, payload) = match wire::trajectory_body(e.body) {
                    Ok(v) => v,
                    Err(err) => {
                        report.bad_messages += 1;
                        tracing::warn!(%host, %err, "dropped a chunk");
                        continue;
                    }
                };
                let s = traj_pub
                    .loan_slice_uninit(payload.len())
                    .map_err(bus::ipc("trajectory loan"))?;
                let mut s = s.write_from_slice(&payload);
                *s.user_header_mut() = h;
                s.send().map_err(bus::ipc("trajectory send"))?;
                traj_note.notify().map_err(bus::ipc("trajectory notify"))?;
                report.chunks += 1;
                tracing::debug!(%host, actor = h.actor_id, version = h.policy_version, seq = e.seq, "chunk in");
            }
            // A lost ack costs a resend, which is acknowledged again.
            z.put(keys.ack(&host), wire::ack(e.epoch, e.seq))
                .congestion_control(CongestionControl::Drop)
                .wait()
                .map_err(zerr("ack put"))?;
        }
        report.duplicates = inbox.duplicates();
        while let Ok(Some(sample)) = z_hb.try_recv() {
            busy = true;
            let bytes = sample.payload().to_bytes();
            let Ok(h) = wire::decode(&bytes).and_then(|e| wire::heartbeat_body(e.body)) else {
                report.bad_messages += 1;
                continue;
            };
            publish_heartbeat(&hb_pub, h);
            report.heartbeats += 1;
        }
        if stop_at.is_some_and(|t| t.elapsed() >= LINGER) {
            report.stopped = !interrupted;
            return Ok(());
        }
        if !busy {
            idle();
        }
    }
}

fn publish_heartbeat(
    p: &iceoryx2::port::publisher::Publisher<ipc::Service, [f32], HeartbeatHeader>,
    h: HeartbeatHeader,
) {
    // Lossy like every heartbeat: a lost one is not an error.
    if let Ok(mut s) = p.loan_slice_uninit(0) {
        *s.user_header_mut() = h;
        let _ = s.write_from_slice(&[]).send();
    }
}

/// Any other host: chunks and heartbeats out, policies and control in.
fn away(
    a: &BridgeArgs,
    keys: &Keys,
    z: &zenoh::Session,
    node: &Node<ipc::Service>,
    epoch: u64,
    report: &mut BridgeReport,
) -> Result<(), BridgeError> {
    let traj_sub = bus::open_trajectory(node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("trajectory subscriber"))?;
    let hb_sub = bus::open_heartbeat(node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("heartbeat subscriber"))?;
    let policy_pub = bus::open_policy(node)?
        .publisher_builder()
        .initial_max_slice_len(1024)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(bus::ipc("policy publisher"))?;
    let policy_note = bus::open_event(node, service::POLICY_EVENT)?
        .notifier_builder()
        .create()
        .map_err(bus::ipc("policy notifier"))?;
    let control_pub = bus::open_control(node)?
        .publisher_builder()
        .create()
        .map_err(bus::ipc("control publisher"))?;
    let z_traj = z
        .declare_publisher(keys.trajectory(&a.host))
        .congestion_control(CongestionControl::Block)
        .wait()
        .map_err(zerr("trajectory publisher"))?;
    let z_hb = z
        .declare_publisher(keys.heartbeat(&a.host))
        .wait()
        .map_err(zerr("heartbeat publisher"))?;
    let z_policy = z
        .declare_subscriber(keys.policy())
        .with(FifoChannel::new(64))
        .wait()
        .map_err(zerr("policy subscriber"))?;
    let z_control = z
        .declare_subscriber(keys.control())
        .with(FifoChannel::new(64))
        .wait()
        .map_err(zerr("control subscriber"))?;
    let z_ack = z
        .declare_subscriber(keys.ack(&a.host))
        .with(FifoChannel::new(4096))
        .wait()
        .map_err(zerr("ack subscriber"))?;
    ready(a)?;

    let peer_timeout = Duration::from_secs_f64(a.peer_timeout_s);
    let mut outbox = Outbox::new(epoch, RESEND_AFTER);
    let mut last_heard = Instant::now();
    // The newest policy republished, as (sender's epoch, version).
    let mut newest = None::<(u64, u64)>;
    let mut controls = Inbox::default();
    let mut stop_at = None::<Instant>;
    let mut last_update = Instant::now();
    loop {
        if signalled(node) {
            return Ok(());
        }
        let mut busy = false;
        let now = Instant::now();
        while let Some(s) = traj_sub.receive().map_err(bus::ipc("trajectory receive"))? {
            let (h, payload) = (*s.user_header(), s.payload());
            let m = outbox.push(now, |seq| wire::trajectory(epoch, seq, &h, payload));
            z_traj.put(m.to_vec()).wait().map_err(zerr("chunk put"))?;
            report.chunks += 1;
            busy = true;
        }
        while let Some(s) = hb_sub.receive().map_err(bus::ipc("heartbeat receive"))? {
            // Best effort, as on the local bus.
            let _ = z_hb.put(wire::heartbeat(epoch, s.user_header())).wait();
            report.heartbeats += 1;
        }
        while let Ok(Some(sample)) = z_ack.try_recv() {
            if let Ok(e) = wire::decode(&sample.payload().to_bytes()) {
                outbox.ack(e.epoch, e.seq);
            }
        }
        for m in outbox.due(now) {
            z_traj
                .put(m.to_vec())
                .wait()
                .map_err(zerr("chunk resend"))?;
        }
        report.resent = outbox.resent();
        while let Ok(Some(sample)) = z_policy.try_recv() {
            busy = true;
            last_heard = Instant::now();
            let bytes = sample.payload().to_bytes();
            let decoded =
                wire::decode(&bytes).and_then(|e| Ok((e.epoch, wire::policy_body(e.body)?)));
            let (from, (h, payload)) = match decoded {
                Ok(v) => v,
                Err(err) => {
                    report.bad_messages += 1;
                    tracing::warn!(%err, "dropped a policy");
                    continue;
                }
            };
            let is_new = match newest {
                Some((e, v)) => from != e || h.policy_version > v,
                None => true,
            };
            if !is_new {
                continue;
            }
            newest = Some((from, h.policy_version));
            let s = policy_pub
                .loan_slice_uninit(payload.len())
                .map_err(bus::ipc("policy loan"))?;
            let mut s = s.write_from_slice(&payload);
            *s.user_header_mut() = h;
            s.send().map_err(bus::ipc("policy send"))?;
            policy_note.notify().map_err(bus::ipc("policy notify"))?;
            report.policies += 1;
        }
        // An actor restarted after the newest policy gets it (the kept history) only
        // when the publisher updates its connections.
        if last_update.elapsed() >= UPDATE_CONNECTIONS {
            last_update = Instant::now();
            policy_pub
                .update_connections()
                .map_err(bus::ipc("policy connections"))?;
        }
        while let Ok(Some(sample)) = z_control.try_recv() {
            last_heard = Instant::now();
            let bytes = sample.payload().to_bytes();
            let Ok((e, h)) =
                wire::decode(&bytes).and_then(|e| Ok((e, wire::control_body(e.body)?)))
            else {
                report.bad_messages += 1;
                continue;
            };
            if !controls.first_time("home", e.epoch, e.seq) {
                continue;
            }
            publish_control(&control_pub, h)?;
            if h.command == Command::Stop as u32 && stop_at.is_none() {
                tracing::info!("stop from the learner's host");
                stop_at = Some(Instant::now());
            }
        }
        if let Some(t) = stop_at {
            if outbox.pending() == 0 || t.elapsed() >= FLUSH {
                if outbox.pending() > 0 {
                    tracing::warn!(
                        pending = outbox.pending(),
                        "stopping with chunks unacknowledged"
                    );
                }
                report.stopped = true;
                return Ok(());
            }
        } else if last_heard.elapsed() > peer_timeout {
            return Err(BridgeError::PeerSilent {
                seconds: a.peer_timeout_s,
                endpoints: a.connect.join(", "),
            });
        }
        if !busy {
            idle();
        }
    }
}

fn publish_control(
    p: &iceoryx2::port::publisher::Publisher<ipc::Service, [f32], ControlHeader>,
    h: ControlHeader,
) -> Result<(), BridgeError> {
    let mut s = p.loan_slice_uninit(0).map_err(bus::ipc("control loan"))?;
    *s.user_header_mut() = h;
    s.write_from_slice(&[])
        .send()
        .map_err(bus::ipc("control send"))?;
    Ok(())
}

/// The report as one JSON line.
pub fn report_json(r: &BridgeReport) -> String {
    json!(r).to_string()
}
