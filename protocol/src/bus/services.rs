//! Service names (defined only here), the queueing of each service, and the
//! `open_*` functions every role uses to reach them; plus the two messages more
//! than one role sends: the stop command and a JSON object.

use super::{BusError, ControlHeader, MetricsHeader, WIRE_VERSION, headers::Command, ipc};
use super::{HeartbeatHeader, PolicyHeader, RewardAuditHeader, RewardRequestHeader};
use super::{RewardResponseHeader, TrajectoryHeader};
use iceoryx2::prelude::IceoryxSend;
use iceoryx2::prelude::*;

/// Service names. Each run isolates them further with its own prefix and root folder.
pub mod service {
    /// Learner → actors: the newest policy (latest kept).
    pub const POLICY: &str = "darl/policy";
    /// Wakes actors when a policy is published.
    pub const POLICY_EVENT: &str = "darl/policy/event";
    /// Actors → learner: trajectory chunks (lossless).
    pub const TRAJECTORY: &str = "darl/trajectory";
    /// Wakes the learner when a chunk is published.
    pub const TRAJECTORY_EVENT: &str = "darl/trajectory/event";
    /// Launcher → every role: control commands (stop).
    pub const CONTROL: &str = "darl/control";
    /// Every role → launcher: liveness and progress.
    pub const HEARTBEAT: &str = "darl/heartbeat";
    /// Learner → recorder: one JSON metrics object per round.
    pub const METRICS: &str = "darl/metrics";
    /// Reward server: request-response (the default name; `--service` overrides).
    pub const REWARD: &str = "darl/reward";
    /// Reward server → anyone: JSON stats about once a second (suffix of the service).
    pub const REWARD_STATS_SUFFIX: &str = "/stats";
    /// Reward server → recorder: each request and its response (suffix of the service).
    pub const REWARD_AUDIT_SUFFIX: &str = "/audit";
    /// Wakes the reward server when a request is sent (suffix of the service).
    pub const REWARD_EVENT_SUFFIX: &str = "/event";
    /// Wakes the reward server's clients when it has sent a batch's responses
    /// (suffix of the service).
    pub const REWARD_DONE_SUFFIX: &str = "/done";
}
/// Most actors (and other subscribers) a run may have on one service.
pub const MAX_PORTS: usize = 16;

/// The queueing of one publish-subscribe service.
#[derive(Debug, Clone, Copy)]
struct Qos {
    publishers: usize,
    subscribers: usize,
    history: usize,
    buffer: usize,
    /// On: the oldest queued message is overwritten (latest-wins topics). Off:
    /// publishers meet backpressure (lossless topics).
    safe_overflow: bool,
}

type SliceService<T, H> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [T], H>;

fn open_slices<T, H>(
    node: &Node<ipc::Service>,
    name: &str,
    q: Qos,
) -> Result<SliceService<T, H>, BusError>
where
    T: std::fmt::Debug + ZeroCopySend + IceoryxSend,
    H: std::fmt::Debug + ZeroCopySend,
{
    let sname = service_name(name)?;
    node.service_builder(&sname)
        .publish_subscribe::<[T]>()
        .user_header::<H>()
        .max_publishers(q.publishers)
        .max_subscribers(q.subscribers)
        .history_size(q.history)
        .subscriber_max_buffer_size(q.buffer)
        .enable_safe_overflow(q.safe_overflow)
        .open_or_create()
        .map_err(ipc(format!("opening {name}")))
}

/// The policy service: one publisher (the learner), latest policy kept for late joiners.
pub fn open_policy(node: &Node<ipc::Service>) -> Result<SliceService<f32, PolicyHeader>, BusError> {
    let q = Qos {
        publishers: 2,
        subscribers: MAX_PORTS,
        history: 1,
        // Actors take the newest; the recorder needs a few in case it polls late.
        buffer: 4,
        safe_overflow: true,
    };
    open_slices(node, service::POLICY, q)
}

/// The trajectory service: many publishers (actors), lossless (no safe overflow);
/// subscribers: the learner, the recorder, a bench.
pub fn open_trajectory(
    node: &Node<ipc::Service>,
) -> Result<SliceService<f32, TrajectoryHeader>, BusError> {
    let q = Qos {
        publishers: MAX_PORTS,
        subscribers: 4,
        history: 0,
        buffer: MAX_PORTS,
        safe_overflow: false,
    };
    open_slices(node, service::TRAJECTORY, q)
}

/// The control service: the launcher or learner publishes commands, every role listens.
pub fn open_control(
    node: &Node<ipc::Service>,
) -> Result<SliceService<f32, ControlHeader>, BusError> {
    let q = Qos {
        publishers: 4,
        subscribers: MAX_PORTS + 4,
        history: 1,
        buffer: 4,
        safe_overflow: true,
    };
    open_slices(node, service::CONTROL, q)
}

/// The heartbeat service: every role publishes about once a second (lossy: only
/// the newest beats matter).
pub fn open_heartbeat(
    node: &Node<ipc::Service>,
) -> Result<SliceService<f32, HeartbeatHeader>, BusError> {
    let q = Qos {
        publishers: MAX_PORTS + 4,
        subscribers: 4,
        history: 0,
        buffer: 2 * MAX_PORTS,
        safe_overflow: true,
    };
    open_slices(node, service::HEARTBEAT, q)
}

/// The metrics service: the learner publishes one JSON object per round (UTF-8
/// bytes); the recorder writes them to MCAP.
pub fn open_metrics(
    node: &Node<ipc::Service>,
) -> Result<SliceService<u8, MetricsHeader>, BusError> {
    let q = Qos {
        publishers: 4,
        subscribers: 4,
        history: 0,
        buffer: 64,
        safe_overflow: true,
    };
    open_slices(node, service::METRICS, q)
}

fn service_name(name: &str) -> Result<ServiceName, BusError> {
    ServiceName::new(name).map_err(|e| BusError::Isolation(format!("service name {name}: {e:?}")))
}

/// The reward service's port factory.
pub type RewardService = iceoryx2::service::port_factory::request_response::PortFactory<
    ipc::Service,
    [f32],
    RewardRequestHeader,
    [f32],
    RewardResponseHeader,
>;

/// The reward service of `name`: request-response, any number of clients (up to
/// `max_clients`), requests never silently overwritten.
pub fn open_reward(
    node: &Node<ipc::Service>,
    name: &str,
    max_clients: usize,
) -> Result<RewardService, BusError> {
    let sname = service_name(name)?;
    node.service_builder(&sname)
        .request_response::<[f32], [f32]>()
        .request_user_header::<RewardRequestHeader>()
        .response_user_header::<RewardResponseHeader>()
        .max_servers(2)
        .max_clients(max_clients)
        .max_active_requests_per_client(4)
        .max_response_buffer_size(4)
        .enable_safe_overflow_for_requests(false)
        .open_or_create()
        .map_err(ipc(format!("opening {name}")))
}

/// The reward server's audit topic `<service>/audit` (lossy beyond 64 queued
/// messages: an audit must never stall the server).
pub fn open_reward_audit(
    node: &Node<ipc::Service>,
    reward_service: &str,
) -> Result<SliceService<f32, RewardAuditHeader>, BusError> {
    let q = Qos {
        publishers: 2,
        subscribers: 4,
        history: 0,
        buffer: 64,
        safe_overflow: true,
    };
    open_slices(
        node,
        &format!("{reward_service}{}", service::REWARD_AUDIT_SUFFIX),
        q,
    )
}

/// The reward server's stats topic `<service>/stats` (JSON bytes, latest kept).
pub fn open_reward_stats(
    node: &Node<ipc::Service>,
    reward_service: &str,
) -> Result<SliceService<u8, MetricsHeader>, BusError> {
    let q = Qos {
        publishers: 2,
        subscribers: 8,
        history: 1,
        buffer: 4,
        safe_overflow: true,
    };
    open_slices(
        node,
        &format!("{reward_service}{}", service::REWARD_STATS_SUFFIX),
        q,
    )
}

/// The event that wakes the reward server `<service>/event`.
pub fn open_reward_event(
    node: &Node<ipc::Service>,
    reward_service: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, BusError> {
    let name = format!("{reward_service}{}", service::REWARD_EVENT_SUFFIX);
    event_service(node, &name, 64, 4)
}

/// The event that wakes the reward server's clients `<service>/done` (one listener
/// per client, up to 64; a client without one polls).
pub fn open_reward_done(
    node: &Node<ipc::Service>,
    reward_service: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, BusError> {
    let name = format!("{reward_service}{}", service::REWARD_DONE_SUFFIX);
    event_service(node, &name, 4, 64)
}

fn event_service(
    node: &Node<ipc::Service>,
    name: &str,
    notifiers: usize,
    listeners: usize,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, BusError> {
    let sname = service_name(name)?;
    node.service_builder(&sname)
        .event()
        .max_notifiers(notifiers)
        .max_listeners(listeners)
        .open_or_create()
        .map_err(ipc(format!("opening {name}")))
}

/// An event service (wake-ups for [`service::POLICY_EVENT`] or [`service::TRAJECTORY_EVENT`]).
pub fn open_event(
    node: &Node<ipc::Service>,
    name: &'static str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, BusError> {
    event_service(node, name, MAX_PORTS + 2, MAX_PORTS + 2)
}

/// A publisher of commands on [`service::CONTROL`].
pub type ControlPublisher =
    iceoryx2::port::publisher::Publisher<ipc::Service, [f32], ControlHeader>;

/// A publisher of JSON objects (metrics, server stats).
pub type JsonPublisher = iceoryx2::port::publisher::Publisher<ipc::Service, [u8], MetricsHeader>;

/// Sends [`Command::Stop`] to every role listening on the control service.
pub fn send_stop(control: &ControlPublisher) -> Result<(), BusError> {
    let mut s = control.loan_slice_uninit(0).map_err(ipc("control loan"))?;
    *s.user_header_mut() = ControlHeader {
        wire_version: WIRE_VERSION,
        command: Command::Stop as u32,
    };
    s.write_from_slice(&[])
        .send()
        .map_err(ipc("control send"))?;
    Ok(())
}

/// Publishes `value` as one UTF-8 JSON message from `role` (see [`super::role`]).
pub fn publish_json(
    publisher: &JsonPublisher,
    role: u32,
    value: &impl serde::Serialize,
) -> Result<(), BusError> {
    let json = serde_json::to_vec(value).map_err(|e| BusError::Ipc {
        what: "JSON message".into(),
        detail: e.to_string(),
    })?;
    let mut s = publisher
        .loan_slice_uninit(json.len())
        .map_err(ipc("JSON loan"))?;
    *s.user_header_mut() = MetricsHeader {
        wire_version: WIRE_VERSION,
        role,
    };
    s.write_from_slice(&json).send().map_err(ipc("JSON send"))?;
    Ok(())
}
