//! The bus: service names (defined only here), the `#[repr(C)]` headers that lead
//! every message, and the layouts of the f32 payloads behind them.
//!
//! A message is self-describing: its header carries the wire version and every
//! dimension needed to read the payload, so it can cross a bridge unchanged.

use iceoryx2::prelude::IceoryxSend;
use iceoryx2::prelude::*;
use std::path::Path;
use thiserror::Error;

/// Version of the header and payload layouts below.
pub const WIRE_VERSION: u32 = 3;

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

/// Most hidden layers a policy message can describe.
pub const MAX_HIDDEN: usize = 4;

/// Header of a policy message. Payload: `[mean-net params | log_std (act_dim) |
/// obs mean (obs_dim) | obs var (obs_dim)]`.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::PolicyHeader")]
pub struct PolicyHeader {
    /// [`WIRE_VERSION`].
    pub wire_version: u32,
    /// Observation width.
    pub obs_dim: u32,
    /// Action width.
    pub act_dim: u32,
    /// Number of hidden layers used in `hidden`.
    pub n_hidden: u32,
    /// Hidden widths (ReLU layers; the output layer is Tanh).
    pub hidden: [u32; MAX_HIDDEN],
    /// Monotonic policy version (the learner's round).
    pub policy_version: u64,
    /// Number of mean-network parameters at the start of the payload.
    pub n_params: u64,
    /// Wall clock (ns since the Unix epoch) when it was sent: receivers measure the
    /// bus latency with it.
    pub sent_unix_ns: u64,
}

impl PolicyHeader {
    /// Total payload length in f32s.
    pub fn payload_len(&self) -> usize {
        self.n_params as usize + self.act_dim as usize + 2 * self.obs_dim as usize
    }
}

/// Header of a trajectory chunk: `steps` steps of envs `env_begin..env_begin + env_count`
/// of one actor, collected with policy `policy_version`.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::TrajectoryHeader")]
pub struct TrajectoryHeader {
    /// [`WIRE_VERSION`].
    pub wire_version: u32,
    /// Which actor sent it.
    pub actor_id: u32,
    /// First env index (global over all actors).
    pub env_begin: u32,
    /// Number of envs.
    pub env_count: u32,
    /// Steps per env.
    pub steps: u32,
    /// Observation width.
    pub obs_dim: u32,
    /// Action width.
    pub act_dim: u32,
    /// Floats of dynamics parameters per env.
    pub params_dim: u32,
    /// The policy the actions came from.
    pub policy_version: u64,
    /// Per-actor sequence number.
    pub seq: u64,
    /// Wall clock (ns since the Unix epoch) when it was sent.
    pub sent_unix_ns: u64,
    /// Nanoseconds the actor spent packing this chunk into shared memory and sending it.
    pub pack_ns: u64,
    /// Nanoseconds from the learner's send of this chunk's policy to the actor holding
    /// it unpacked (transit plus unpacking).
    pub policy_bus_ns: u64,
    /// Episodes that ended during this chunk (their starts may lie in earlier chunks).
    pub finished_episodes: u64,
    /// Sum of those episodes' true returns.
    pub finished_return_sum: f64,
    /// Sum of their lengths.
    pub finished_length_sum: u64,
}

/// Offsets (in f32s) of the arrays of a trajectory payload, all time-major:
/// `params [E, P] | obs [T, E, od] | actions [T, E, ad] | logp [T, E] | reward [T, E] |
/// terminated [T, E] | truncated [T, E] | next_obs [T, E, od]` (flags as 0.0 / 1.0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrajectoryLayout {
    /// Dynamics parameters.
    pub params: usize,
    /// Observations.
    pub obs: usize,
    /// Actions.
    pub actions: usize,
    /// Log-probabilities.
    pub logp: usize,
    /// True rewards.
    pub reward: usize,
    /// Terminal flags.
    pub terminated: usize,
    /// Truncation flags.
    pub truncated: usize,
    /// Next observations.
    pub next_obs: usize,
    /// Total length.
    pub len: usize,
}

impl TrajectoryLayout {
    /// The layout a header describes.
    pub fn new(h: &TrajectoryHeader) -> Self {
        let (t, e) = (h.steps as usize, h.env_count as usize);
        let (od, ad, p) = (
            h.obs_dim as usize,
            h.act_dim as usize,
            h.params_dim as usize,
        );
        let te = t * e;
        let params = 0;
        let obs = params + e * p;
        let actions = obs + te * od;
        let logp = actions + te * ad;
        let reward = logp + te;
        let terminated = reward + te;
        let truncated = terminated + te;
        let next_obs = truncated + te;
        Self {
            params,
            obs,
            actions,
            logp,
            reward,
            terminated,
            truncated,
            next_obs,
            len: next_obs + te * od,
        }
    }

    /// The arrays in payload order: name and float range.
    pub fn arrays(&self) -> [(&'static str, std::ops::Range<usize>); 8] {
        [
            ("params", self.params..self.obs),
            ("obs", self.obs..self.actions),
            ("actions", self.actions..self.logp),
            ("logp", self.logp..self.reward),
            ("reward", self.reward..self.terminated),
            ("terminated", self.terminated..self.truncated),
            ("truncated", self.truncated..self.next_obs),
            ("next_obs", self.next_obs..self.len),
        ]
    }
}

/// Control commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Command {
    /// Finish the current step and exit cleanly.
    Stop = 1,
}

impl Command {
    /// The command a control header carries, if it is one this build knows.
    pub fn from_u32(v: u32) -> Option<Self> {
        (v == Self::Stop as u32).then_some(Self::Stop)
    }

    /// Lower-case name (as recorded).
    pub fn name(self) -> &'static str {
        match self {
            Self::Stop => "stop",
        }
    }
}

/// Header of a control message (no payload).
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::ControlHeader")]
pub struct ControlHeader {
    /// [`WIRE_VERSION`].
    pub wire_version: u32,
    /// A [`Command`] as u32.
    pub command: u32,
}

/// Header of a heartbeat (no payload).
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::HeartbeatHeader")]
pub struct HeartbeatHeader {
    /// [`WIRE_VERSION`].
    pub wire_version: u32,
    /// Who sends it (see [`role`]).
    pub role: u32,
    /// Env steps done so far.
    pub env_steps: u64,
    /// Newest policy version seen.
    pub policy_version: u64,
}

/// Bits of [`RewardRequestHeader::flags`].
pub mod reward_flags {
    /// Also return each member's normalized output (`[N, members]` after the rewards).
    pub const PER_MEMBER: u32 = 1;
}

/// Header of a reward request. Payload: `obs [count, obs_dim] | act [count, act_dim]`.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::RewardRequestHeader")]
pub struct RewardRequestHeader {
    /// [`WIRE_VERSION`].
    pub wire_version: u32,
    /// Observation width.
    pub obs_dim: u32,
    /// Action width.
    pub act_dim: u32,
    /// State-action pairs.
    pub count: u32,
    /// [`reward_flags`].
    pub flags: u32,
    /// Padding (0).
    pub reserved: u32,
    /// The client's number for this request (echoed in the response).
    pub request_id: u64,
}

impl RewardRequestHeader {
    /// Payload length in f32s.
    pub fn payload_len(&self) -> usize {
        self.count as usize * (self.obs_dim as usize + self.act_dim as usize)
    }
}

/// Whether a request was answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum RewardStatus {
    /// Rewards follow.
    Ok = 0,
    /// Refused; see the reason.
    Error = 1,
}

/// Why a request was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum RewardReason {
    /// Not refused.
    None = 0,
    /// The header's wire version is not this build's.
    WireVersion = 1,
    /// `obs_dim` or `act_dim` differ from the ensemble's.
    Dims = 2,
    /// `count` is 0.
    Empty = 3,
    /// `count` is above the server's maximum.
    TooMany = 4,
    /// A value is NaN or infinite.
    NonFinite = 5,
    /// The payload length does not match the header.
    PayloadLength = 6,
    /// The server failed internally (logged on its side).
    Internal = 7,
}

impl RewardReason {
    /// All reasons, by code.
    pub const ALL: [RewardReason; 8] = [
        RewardReason::None,
        RewardReason::WireVersion,
        RewardReason::Dims,
        RewardReason::Empty,
        RewardReason::TooMany,
        RewardReason::NonFinite,
        RewardReason::PayloadLength,
        RewardReason::Internal,
    ];

    /// The reason a code stands for (unknown codes read as `Internal`).
    pub fn from_u32(v: u32) -> Self {
        Self::ALL
            .get(v as usize)
            .copied()
            .unwrap_or(RewardReason::Internal)
    }

    /// Snake-case name.
    pub fn name(self) -> &'static str {
        match self {
            RewardReason::None => "none",
            RewardReason::WireVersion => "wire_version",
            RewardReason::Dims => "dims",
            RewardReason::Empty => "empty",
            RewardReason::TooMany => "too_many",
            RewardReason::NonFinite => "non_finite",
            RewardReason::PayloadLength => "payload_length",
            RewardReason::Internal => "internal",
        }
    }
}

/// Header of a reward response. Payload: `rewards [count]`, then with
/// [`reward_flags::PER_MEMBER`] `per_member [count, members]`; empty on an error.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::RewardResponseHeader")]
pub struct RewardResponseHeader {
    /// [`WIRE_VERSION`].
    pub wire_version: u32,
    /// A [`RewardStatus`] as u32.
    pub status: u32,
    /// A [`RewardReason`] as u32.
    pub reason: u32,
    /// Ensemble members.
    pub members: u32,
    /// Rewards in the payload.
    pub count: u32,
    /// The request's flags.
    pub flags: u32,
    /// The request's id.
    pub request_id: u64,
    /// Hash of the ensemble file's contents (which reward answered).
    pub ensemble_hash: u64,
    /// Microseconds between the server receiving the request and answering it.
    pub server_us: u64,
}

/// Kinds of [`RewardAuditHeader`].
pub mod audit_kind {
    /// A request: payload `obs | act`.
    pub const REQUEST: u32 = 1;
    /// Its response: payload `rewards` (empty on an error).
    pub const RESPONSE: u32 = 2;
}

/// Header of a reward-audit message (the server publishes every request and its
/// response, or a sample of them, so that the recorder can keep them).
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::RewardAuditHeader")]
pub struct RewardAuditHeader {
    /// [`WIRE_VERSION`].
    pub wire_version: u32,
    /// [`audit_kind`].
    pub kind: u32,
    /// Observation width of the request.
    pub obs_dim: u32,
    /// Action width of the request.
    pub act_dim: u32,
    /// Pairs.
    pub count: u32,
    /// A [`RewardStatus`] as u32 (responses).
    pub status: u32,
    /// A [`RewardReason`] as u32 (responses).
    pub reason: u32,
    /// Padding (0).
    pub reserved: u32,
    /// Server-wide sequence number of the request (pairs request and response).
    pub seq: u64,
    /// The client's request id.
    pub request_id: u64,
    /// Hash of the ensemble.
    pub ensemble_hash: u64,
}

/// Role numbers in heartbeats and metrics.
pub mod role {
    /// The learner.
    pub const LEARNER: u32 = 0;
    /// The recorder.
    pub const RECORDER: u32 = 1 << 16;
    /// A reward server.
    pub const REWARD_SERVER: u32 = 2 << 16;
    /// Actor `i` is `ACTOR_BASE + i`.
    pub const ACTOR_BASE: u32 = 1;

    /// A role number as a name (`learner`, `actor-3`, ...).
    pub fn name(role: u32) -> String {
        match role {
            LEARNER => "learner".into(),
            RECORDER => "recorder".into(),
            REWARD_SERVER => "reward-server".into(),
            r => format!("actor-{}", r - ACTOR_BASE),
        }
    }
}

/// Header of a metrics message. Payload: UTF-8 JSON.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::MetricsHeader")]
pub struct MetricsHeader {
    /// [`WIRE_VERSION`].
    pub wire_version: u32,
    /// Who sent it (see [`role`]).
    pub role: u32,
}

/// Now, in ns since the Unix epoch (0 if the clock is before it).
pub fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Why a bus could not be set up or a message could not be read.
#[derive(Debug, Error)]
pub enum BusError {
    /// The prefix or root folder is not acceptable to iceoryx2.
    #[error("bus isolation: {0}")]
    Isolation(String),
    /// A message header does not match this build or its payload.
    #[error("bad message on {service}: {why}")]
    BadMessage {
        /// Service name.
        service: &'static str,
        /// What was wrong.
        why: String,
    },
}

/// An iceoryx2 config isolated to one run: its own prefix and root folder (created
/// with mode 0700 so that other users cannot read its shared-memory bookkeeping).
///
/// The prefix must be short ASCII without `/` (iceoryx2 panics on resource paths
/// over 255 bytes, so keep prefix and root short).
pub fn isolated_config(prefix: &str, root: &Path) -> Result<Config, BusError> {
    if prefix.is_empty()
        || prefix.len() > 40
        || !prefix
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
    {
        return Err(BusError::Isolation(format!(
            "prefix '{prefix}' must be 1-40 ASCII letters, digits, '_' or '-'"
        )));
    }
    let root_str = root
        .to_str()
        .ok_or_else(|| BusError::Isolation(format!("root {} is not UTF-8", root.display())))?;
    if root_str.len() > 100 {
        return Err(BusError::Isolation(format!(
            "root {root_str} is longer than 100 bytes"
        )));
    }
    std::fs::create_dir_all(root)
        .map_err(|e| BusError::Isolation(format!("creating {root_str}: {e}")))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(root, std::fs::Permissions::from_mode(0o700))
            .map_err(|e| BusError::Isolation(format!("chmod {root_str}: {e}")))?;
    }
    let mut cfg = Config::default();
    cfg.global.prefix = FileName::new(format!("{prefix}_").as_bytes())
        .map_err(|e| BusError::Isolation(format!("prefix: {e:?}")))?;
    let with_slash = if root_str.ends_with('/') {
        root_str.to_string()
    } else {
        format!("{root_str}/")
    };
    cfg.global.set_root_path(
        &iceoryx2::prelude::Path::new(with_slash.as_bytes())
            .map_err(|e| BusError::Isolation(format!("root: {e:?}")))?,
    );
    Ok(cfg)
}

/// Checks a header's wire version.
pub fn check_version(service: &'static str, found: u32) -> Result<(), BusError> {
    if found == WIRE_VERSION {
        Ok(())
    } else {
        Err(BusError::BadMessage {
            service,
            why: format!("wire version {found}, this build speaks {WIRE_VERSION}"),
        })
    }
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
    name: &'static str,
    q: Qos,
) -> Result<SliceService<T, H>, BusError>
where
    T: std::fmt::Debug + ZeroCopySend + IceoryxSend,
    H: std::fmt::Debug + ZeroCopySend,
{
    let sname = ServiceName::new(name).map_err(|e| BusError::Isolation(format!("{e:?}")))?;
    node.service_builder(&sname)
        .publish_subscribe::<[T]>()
        .user_header::<H>()
        .max_publishers(q.publishers)
        .max_subscribers(q.subscribers)
        .history_size(q.history)
        .subscriber_max_buffer_size(q.buffer)
        .enable_safe_overflow(q.safe_overflow)
        .open_or_create()
        .map_err(|e| BusError::Isolation(format!("opening {name}: {e:?}")))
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
    let sname =
        ServiceName::new(name).map_err(|e| BusError::Isolation(format!("{name}: {e:?}")))?;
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
        .map_err(|e| BusError::Isolation(format!("opening {name}: {e:?}")))
}

/// The reward server's audit topic `<service>/audit` (lossy beyond 64 queued
/// messages: an audit must never stall the server).
pub fn open_reward_audit(
    node: &Node<ipc::Service>,
    reward_service: &str,
) -> Result<SliceService<f32, RewardAuditHeader>, BusError> {
    let name = format!("{reward_service}{}", service::REWARD_AUDIT_SUFFIX);
    let sname =
        ServiceName::new(&name).map_err(|e| BusError::Isolation(format!("{name}: {e:?}")))?;
    node.service_builder(&sname)
        .publish_subscribe::<[f32]>()
        .user_header::<RewardAuditHeader>()
        .max_publishers(2)
        .max_subscribers(4)
        .history_size(0)
        .subscriber_max_buffer_size(64)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| BusError::Isolation(format!("opening {name}: {e:?}")))
}

/// The reward server's stats topic `<service>/stats` (JSON bytes, latest kept).
pub fn open_reward_stats(
    node: &Node<ipc::Service>,
    reward_service: &str,
) -> Result<SliceService<u8, MetricsHeader>, BusError> {
    let name = format!("{reward_service}{}", service::REWARD_STATS_SUFFIX);
    let sname =
        ServiceName::new(&name).map_err(|e| BusError::Isolation(format!("{name}: {e:?}")))?;
    node.service_builder(&sname)
        .publish_subscribe::<[u8]>()
        .user_header::<MetricsHeader>()
        .max_publishers(2)
        .max_subscribers(8)
        .history_size(1)
        .subscriber_max_buffer_size(4)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| BusError::Isolation(format!("opening {name}: {e:?}")))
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
    let sname =
        ServiceName::new(name).map_err(|e| BusError::Isolation(format!("{name}: {e:?}")))?;
    node.service_builder(&sname)
        .event()
        .max_notifiers(notifiers)
        .max_listeners(listeners)
        .open_or_create()
        .map_err(|e| BusError::Isolation(format!("opening {name}: {e:?}")))
}

/// Publishes this role's heartbeat at most once per `period` (call [`Heartbeat::beat`]
/// as often as convenient).
pub struct Heartbeat {
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, [f32], HeartbeatHeader>,
    role: u32,
    period: std::time::Duration,
    last: Option<std::time::Instant>,
}

impl Heartbeat {
    /// A heartbeat publisher for `role` (see [`role`]).
    pub fn new(
        node: &Node<ipc::Service>,
        role: u32,
        period: std::time::Duration,
    ) -> Result<Self, BusError> {
        let publisher = open_heartbeat(node)?
            .publisher_builder()
            .create()
            .map_err(|e| BusError::Isolation(format!("heartbeat publisher: {e:?}")))?;
        Ok(Self {
            publisher,
            role,
            period,
            last: None,
        })
    }

    /// Sends a beat if the period has passed. A lost beat is not an error.
    pub fn beat(&mut self, env_steps: u64, policy_version: u64) {
        if self.last.is_some_and(|t| t.elapsed() < self.period) {
            return;
        }
        self.last = Some(std::time::Instant::now());
        if let Ok(mut s) = self.publisher.loan_slice_uninit(0) {
            *s.user_header_mut() = HeartbeatHeader {
                wire_version: WIRE_VERSION,
                role: self.role,
                env_steps,
                policy_version,
            };
            let _ = s.write_from_slice(&[]).send();
        }
    }
}

/// An event service (wake-ups for [`service::POLICY_EVENT`] or [`service::TRAJECTORY_EVENT`]).
pub fn open_event(
    node: &Node<ipc::Service>,
    name: &'static str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, BusError> {
    event_service(node, name, MAX_PORTS + 2, MAX_PORTS + 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectory_layout_is_contiguous_and_sized() {
        let h = TrajectoryHeader {
            steps: 3,
            env_count: 2,
            obs_dim: 5,
            act_dim: 2,
            params_dim: 4,
            ..Default::default()
        };
        let l = TrajectoryLayout::new(&h);
        assert_eq!(l.obs, 8);
        assert_eq!(l.actions, 8 + 30);
        assert_eq!(l.logp, 38 + 12);
        assert_eq!(l.next_obs, 50 + 4 * 6);
        assert_eq!(l.len, 74 + 30);
        // The named arrays tile the payload in order.
        let arrays = l.arrays();
        assert_eq!(arrays[0].1.start, 0);
        assert_eq!(arrays[7].1.end, l.len);
        assert!(arrays.windows(2).all(|w| w[0].1.end == w[1].1.start));
        assert_eq!(arrays[2], ("actions", 8 + 30..38 + 12));
    }

    #[test]
    fn isolation_refuses_bad_prefixes() {
        let root = std::env::temp_dir().join("darl-bus-test");
        assert!(isolated_config("a/b", &root).is_err());
        assert!(isolated_config("", &root).is_err());
        assert!(isolated_config("run_1", &root).is_ok());
    }
}
