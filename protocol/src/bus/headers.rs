//! The `#[repr(C)]` headers that lead every message, the layouts of the f32
//! payloads behind them, and the numbers they carry (commands, roles, reasons).

use iceoryx2::prelude::*;

/// Most hidden layers a policy message can describe.
pub const MAX_HIDDEN: usize = 4;

/// Header of a policy message. Payload: `[mean-net params | log_std (act_dim) |
/// obs mean (obs_dim) | obs var (obs_dim)]`.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::PolicyHeader")]
pub struct PolicyHeader {
    /// [`WIRE_VERSION`](super::WIRE_VERSION).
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
    ///
    /// Saturates instead of overflowing on a header from another process: a length
    /// no message can have then fails the receiver's length check.
    pub fn payload_len(&self) -> usize {
        (self.n_params as usize)
            .saturating_add(self.act_dim as usize)
            .saturating_add((self.obs_dim as usize).saturating_mul(2))
    }
}

/// Header of a trajectory chunk: `steps` steps of envs `env_begin..env_begin + env_count`
/// of one actor, collected with policy `policy_version`.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::TrajectoryHeader")]
pub struct TrajectoryHeader {
    /// [`WIRE_VERSION`](super::WIRE_VERSION).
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
    /// The layout a header describes. The arithmetic saturates (the header may come
    /// from another process): the offsets stay ordered, and a header no message can
    /// match has a `len` of `usize::MAX`, which every receiver's length check refuses.
    pub fn new(h: &TrajectoryHeader) -> Self {
        let (t, e) = (h.steps as usize, h.env_count as usize);
        let (od, ad, p) = (
            h.obs_dim as usize,
            h.act_dim as usize,
            h.params_dim as usize,
        );
        let te = t.saturating_mul(e);
        let params = 0;
        let obs = params + e.saturating_mul(p);
        let actions = obs.saturating_add(te.saturating_mul(od));
        let logp = actions.saturating_add(te.saturating_mul(ad));
        let reward = logp.saturating_add(te);
        let terminated = reward.saturating_add(te);
        let truncated = terminated.saturating_add(te);
        let next_obs = truncated.saturating_add(te);
        Self {
            params,
            obs,
            actions,
            logp,
            reward,
            terminated,
            truncated,
            next_obs,
            len: next_obs.saturating_add(te.saturating_mul(od)),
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
    /// [`WIRE_VERSION`](super::WIRE_VERSION).
    pub wire_version: u32,
    /// A [`Command`] as u32.
    pub command: u32,
}

/// Header of a heartbeat (no payload).
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("darl::HeartbeatHeader")]
pub struct HeartbeatHeader {
    /// [`WIRE_VERSION`](super::WIRE_VERSION).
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
    /// [`WIRE_VERSION`](super::WIRE_VERSION).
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
    /// [`WIRE_VERSION`](super::WIRE_VERSION).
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
    /// [`WIRE_VERSION`](super::WIRE_VERSION).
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
    /// [`WIRE_VERSION`](super::WIRE_VERSION).
    pub wire_version: u32,
    /// Who sent it (see [`role`]).
    pub role: u32,
}
