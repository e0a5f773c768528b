//! What crosses a host boundary: an envelope (magic, kind, the sending bridge's
//! epoch and sequence number) around the same message the local bus carries.
//!
//! Policies and trajectory chunks travel as the CDR bytes the recorder writes to
//! MCAP (`darl_protocol::record`): every header field and every array, so the far
//! side republishes exactly what was sent. Heartbeats and control commands are a few
//! fixed little-endian fields.
//!
//! Layout: `b"DZB1"`, kind (u8), three zero bytes, epoch (u64 LE), seq (u64 LE),
//! then the body.

use darl_protocol::bus::{
    ControlHeader, HeartbeatHeader, PolicyHeader, RewardRequestHeader, RewardResponseHeader,
    TrajectoryHeader,
};
use darl_protocol::record;

/// First four bytes of every bridge message.
pub const MAGIC: [u8; 4] = *b"DZB1";
/// Bytes before the body.
pub const ENVELOPE_LEN: usize = 24;

/// What a bridge message carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// A policy (learner's host → the others; latest value).
    Policy = 1,
    /// A trajectory chunk (actors' host → learner's host; acknowledged).
    Trajectory = 2,
    /// A heartbeat (actors' host → learner's host, for the recording).
    Heartbeat = 3,
    /// A control command (learner's host → the others).
    Control = 4,
    /// The receipt of the trajectory chunk with the envelope's epoch and seq.
    Ack = 5,
    /// A reward query (a zenoh query to a reward gateway).
    RewardRequest = 6,
    /// Its answer.
    RewardResponse = 7,
}

impl Kind {
    fn from_u8(b: u8) -> Option<Self> {
        Some(match b {
            1 => Kind::Policy,
            2 => Kind::Trajectory,
            3 => Kind::Heartbeat,
            4 => Kind::Control,
            5 => Kind::Ack,
            6 => Kind::RewardRequest,
            7 => Kind::RewardResponse,
            _ => return None,
        })
    }
}

/// A message that is not a bridge message, or not the one its kind says.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    /// Shorter than the envelope, or the wrong magic.
    #[error("not a bridge message ({0})")]
    NotBridge(String),
    /// A kind this bridge does not know (a newer peer?).
    #[error("unknown message kind {0}")]
    UnknownKind(u8),
    /// The body does not decode as its kind.
    #[error("{kind:?} body: {detail}")]
    Body {
        /// The envelope's kind.
        kind: Kind,
        /// What was wrong.
        detail: String,
    },
}

/// The envelope of a received message; `body` borrows from the message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Envelope<'a> {
    /// What the body is.
    pub kind: Kind,
    /// The sending bridge's epoch: random per bridge process, so that a restarted
    /// bridge's sequence numbers never collide with its predecessor's.
    pub epoch: u64,
    /// The sending bridge's sequence number (per kind that needs one).
    pub seq: u64,
    /// The message after the envelope.
    pub body: &'a [u8],
}

/// Bytes of a message: envelope then `body`.
pub fn encode(kind: Kind, epoch: u64, seq: u64, body: &[u8]) -> Vec<u8> {
    let mut v = Vec::with_capacity(ENVELOPE_LEN + body.len());
    v.extend_from_slice(&MAGIC);
    v.extend_from_slice(&[kind as u8, 0, 0, 0]);
    v.extend_from_slice(&epoch.to_le_bytes());
    v.extend_from_slice(&seq.to_le_bytes());
    v.extend_from_slice(body);
    v
}

/// The envelope of `data`.
pub fn decode(data: &[u8]) -> Result<Envelope<'_>, WireError> {
    if data.len() < ENVELOPE_LEN {
        return Err(WireError::NotBridge(format!("{} bytes", data.len())));
    }
    if data[..4] != MAGIC {
        return Err(WireError::NotBridge(format!("magic {:?}", &data[..4])));
    }
    let kind = Kind::from_u8(data[4]).ok_or(WireError::UnknownKind(data[4]))?;
    Ok(Envelope {
        kind,
        epoch: u64_at(data, 8),
        seq: u64_at(data, 16),
        body: &data[ENVELOPE_LEN..],
    })
}

fn u64_at(d: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&d[at..at + 8]);
    u64::from_le_bytes(a)
}

fn u32_at(d: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([d[at], d[at + 1], d[at + 2], d[at + 3]])
}

fn body_err(kind: Kind, detail: impl ToString) -> WireError {
    WireError::Body {
        kind,
        detail: detail.to_string(),
    }
}

/// A policy message: the CDR of header and payload.
pub fn policy(epoch: u64, h: &PolicyHeader, payload: &[f32]) -> Vec<u8> {
    encode(
        Kind::Policy,
        epoch,
        h.policy_version,
        &record::encode_policy(h, payload),
    )
}

/// Header and payload of a policy body.
pub fn policy_body(body: &[u8]) -> Result<(PolicyHeader, Vec<f32>), WireError> {
    record::decode_policy_payload(body).map_err(|e| body_err(Kind::Policy, e.0))
}

/// A trajectory message: the CDR of header and payload, with the bridge's `seq`.
pub fn trajectory(epoch: u64, seq: u64, h: &TrajectoryHeader, payload: &[f32]) -> Vec<u8> {
    encode(
        Kind::Trajectory,
        epoch,
        seq,
        &record::encode_trajectory(h, payload),
    )
}

/// Header and payload of a trajectory body.
pub fn trajectory_body(body: &[u8]) -> Result<(TrajectoryHeader, Vec<f32>), WireError> {
    record::decode_trajectory_payload(body).map_err(|e| body_err(Kind::Trajectory, e.0))
}

/// A heartbeat message.
pub fn heartbeat(epoch: u64, h: &HeartbeatHeader) -> Vec<u8> {
    let mut b = Vec::with_capacity(24);
    b.extend_from_slice(&h.wire_version.to_le_bytes());
    b.extend_from_slice(&h.role.to_le_bytes());
    b.extend_from_slice(&h.env_steps.to_le_bytes());
    b.extend_from_slice(&h.policy_version.to_le_bytes());
    encode(Kind::Heartbeat, epoch, 0, &b)
}

/// The header of a heartbeat body.
pub fn heartbeat_body(body: &[u8]) -> Result<HeartbeatHeader, WireError> {
    if body.len() != 24 {
        return Err(body_err(
            Kind::Heartbeat,
            format!("{} bytes, not 24", body.len()),
        ));
    }
    Ok(HeartbeatHeader {
        wire_version: u32_at(body, 0),
        role: u32_at(body, 4),
        env_steps: u64_at(body, 8),
        policy_version: u64_at(body, 16),
    })
}

/// A control message; `seq` numbers the commands of one bridge.
pub fn control(epoch: u64, seq: u64, h: &ControlHeader) -> Vec<u8> {
    let mut b = Vec::with_capacity(8);
    b.extend_from_slice(&h.wire_version.to_le_bytes());
    b.extend_from_slice(&h.command.to_le_bytes());
    encode(Kind::Control, epoch, seq, &b)
}

/// The header of a control body.
pub fn control_body(body: &[u8]) -> Result<ControlHeader, WireError> {
    if body.len() != 8 {
        return Err(body_err(
            Kind::Control,
            format!("{} bytes, not 8", body.len()),
        ));
    }
    Ok(ControlHeader {
        wire_version: u32_at(body, 0),
        command: u32_at(body, 4),
    })
}

fn push_f32s(b: &mut Vec<u8>, v: &[f32]) {
    b.reserve(v.len() * 4);
    for x in v {
        b.extend_from_slice(&x.to_le_bytes());
    }
}

fn f32s(kind: Kind, d: &[u8]) -> Result<Vec<f32>, WireError> {
    if !d.len().is_multiple_of(4) {
        return Err(body_err(
            kind,
            format!("{} payload bytes are not whole f32s", d.len()),
        ));
    }
    Ok(d.chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

/// Bytes of a reward request's header before its payload.
const REQUEST_HEAD: usize = 32;
/// Bytes of a reward response's header before its payload.
const RESPONSE_HEAD: usize = 48;

/// A reward query: the request header's fields, then `obs | act` as f32 LE.
pub fn reward_request(h: &RewardRequestHeader, payload: &[f32]) -> Vec<u8> {
    let mut b = Vec::with_capacity(REQUEST_HEAD + payload.len() * 4);
    for v in [
        h.wire_version,
        h.obs_dim,
        h.act_dim,
        h.count,
        h.flags,
        h.reserved,
    ] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&h.request_id.to_le_bytes());
    push_f32s(&mut b, payload);
    encode(Kind::RewardRequest, 0, h.request_id, &b)
}

/// Header and payload of a reward-query body (the payload's length checked).
pub fn reward_request_body(body: &[u8]) -> Result<(RewardRequestHeader, Vec<f32>), WireError> {
    let k = Kind::RewardRequest;
    if body.len() < REQUEST_HEAD {
        return Err(body_err(
            k,
            format!("{} bytes, shorter than its header", body.len()),
        ));
    }
    let h = RewardRequestHeader {
        wire_version: u32_at(body, 0),
        obs_dim: u32_at(body, 4),
        act_dim: u32_at(body, 8),
        count: u32_at(body, 12),
        flags: u32_at(body, 16),
        reserved: u32_at(body, 20),
        request_id: u64_at(body, 24),
    };
    let p = f32s(k, &body[REQUEST_HEAD..])?;
    if p.len() != h.payload_len() {
        return Err(body_err(
            k,
            format!("{} floats, the header says {}", p.len(), h.payload_len()),
        ));
    }
    Ok((h, p))
}

/// A reward answer: the response header's fields, then the rewards (and each
/// member's output with the per-member flag) as f32 LE.
pub fn reward_response(h: &RewardResponseHeader, payload: &[f32]) -> Vec<u8> {
    let mut b = Vec::with_capacity(RESPONSE_HEAD + payload.len() * 4);
    for v in [
        h.wire_version,
        h.status,
        h.reason,
        h.members,
        h.count,
        h.flags,
    ] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for v in [h.request_id, h.ensemble_hash, h.server_us] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    push_f32s(&mut b, payload);
    encode(Kind::RewardResponse, 0, h.request_id, &b)
}

/// Header and payload of a reward-answer body.
pub fn reward_response_body(body: &[u8]) -> Result<(RewardResponseHeader, Vec<f32>), WireError> {
    let k = Kind::RewardResponse;
    if body.len() < RESPONSE_HEAD {
        return Err(body_err(
            k,
            format!("{} bytes, shorter than its header", body.len()),
        ));
    }
    let h = RewardResponseHeader {
        wire_version: u32_at(body, 0),
        status: u32_at(body, 4),
        reason: u32_at(body, 8),
        members: u32_at(body, 12),
        count: u32_at(body, 16),
        flags: u32_at(body, 20),
        request_id: u64_at(body, 24),
        ensemble_hash: u64_at(body, 32),
        server_us: u64_at(body, 40),
    };
    Ok((h, f32s(k, &body[RESPONSE_HEAD..])?))
}

/// The receipt of trajectory chunk `(epoch, seq)`.
pub fn ack(epoch: u64, seq: u64) -> Vec<u8> {
    encode(Kind::Ack, epoch, seq, &[])
}

#[cfg(test)]
mod tests {
    use super::*;
    use darl_protocol::bus::{TrajectoryLayout, WIRE_VERSION};

    #[test]
    fn every_kind_round_trips_with_its_envelope() {
        let t = TrajectoryHeader {
            wire_version: WIRE_VERSION,
            actor_id: 2,
            env_begin: 20,
            env_count: 10,
            steps: 3,
            obs_dim: 11,
            act_dim: 3,
            params_dim: 4,
            policy_version: 7,
            seq: 5,
            sent_unix_ns: 1,
            pack_ns: 2,
            policy_bus_ns: 3,
            finished_episodes: 4,
            finished_return_sum: -1.5,
            finished_length_sum: 30,
        };
        let payload: Vec<f32> = (0..TrajectoryLayout::new(&t).len)
            .map(|i| i as f32 * 0.25)
            .collect();
        let m = trajectory(0xfeed, 41, &t, &payload);
        let e = decode(&m).expect("envelope");
        assert_eq!((e.kind, e.epoch, e.seq), (Kind::Trajectory, 0xfeed, 41));
        assert_eq!(trajectory_body(e.body).expect("body"), (t, payload));

        let p = PolicyHeader {
            wire_version: WIRE_VERSION,
            obs_dim: 2,
            act_dim: 1,
            n_hidden: 1,
            hidden: [3, 0, 0, 0],
            policy_version: 9,
            n_params: 13,
            sent_unix_ns: 4,
        };
        let pp: Vec<f32> = (0..p.payload_len()).map(|i| i as f32).collect();
        let m = policy(3, &p, &pp);
        let e = decode(&m).expect("envelope");
        assert_eq!((e.kind, e.seq), (Kind::Policy, 9));
        assert_eq!(policy_body(e.body).expect("body"), (p, pp));

        let h = HeartbeatHeader {
            wire_version: WIRE_VERSION,
            role: 102,
            env_steps: 1 << 40,
            policy_version: 77,
        };
        let e = decode(&heartbeat(1, &h)).map(|e| heartbeat_body(e.body));
        assert_eq!(e, Ok(Ok(h)));
        let c = ControlHeader {
            wire_version: WIRE_VERSION,
            command: 1,
        };
        let m = control(5, 2, &c);
        let e = decode(&m).expect("envelope");
        assert_eq!((e.kind, e.epoch, e.seq), (Kind::Control, 5, 2));
        assert_eq!(control_body(e.body), Ok(c));
        let a = ack(8, 9);
        let e = decode(&a).expect("ack");
        assert_eq!((e.kind, e.epoch, e.seq, e.body.len()), (Kind::Ack, 8, 9, 0));
    }

    #[test]
    fn reward_queries_and_answers_round_trip_and_bad_lengths_are_refused() {
        let h = RewardRequestHeader {
            wire_version: WIRE_VERSION,
            obs_dim: 2,
            act_dim: 1,
            count: 2,
            flags: 1,
            reserved: 0,
            request_id: 77,
        };
        let p = vec![0.5, -1.0, 2.0, 3.0, 4.0, -5.5];
        let m = reward_request(&h, &p);
        let e = decode(&m).expect("envelope");
        assert_eq!((e.kind, e.seq), (Kind::RewardRequest, 77));
        assert_eq!(reward_request_body(e.body).expect("body"), (h, p.clone()));
        let cut = reward_request(&h, &p[..5]);
        assert!(reward_request_body(decode(&cut).expect("env").body).is_err());
        let r = RewardResponseHeader {
            wire_version: WIRE_VERSION,
            status: 0,
            reason: 0,
            members: 100,
            count: 2,
            flags: 1,
            request_id: 77,
            ensemble_hash: 0xabcdef,
            server_us: 12,
        };
        let m = reward_response(&r, &[0.25, 0.75]);
        let e = decode(&m).expect("envelope");
        assert_eq!(e.kind, Kind::RewardResponse);
        assert_eq!(
            reward_response_body(e.body).expect("body"),
            (r, vec![0.25, 0.75])
        );
        assert!(reward_response_body(&e.body[..40]).is_err());
    }

    #[test]
    fn foreign_short_unknown_and_cut_messages_are_refused() {
        assert!(matches!(decode(b"DZB1"), Err(WireError::NotBridge(_))));
        let mut m = ack(1, 1);
        m[0] = b'X';
        assert!(matches!(decode(&m), Err(WireError::NotBridge(_))));
        let mut m = ack(1, 1);
        m[4] = 99;
        assert_eq!(decode(&m), Err(WireError::UnknownKind(99)));
        let h = HeartbeatHeader::default();
        let m = heartbeat(1, &h);
        let e = decode(&m[..m.len() - 1]).expect("envelope");
        assert!(heartbeat_body(e.body).is_err());
        let p = PolicyHeader {
            n_params: 4,
            obs_dim: 1,
            act_dim: 1,
            ..Default::default()
        };
        let m = policy(1, &p, &[0.0; 7]);
        let e = decode(&m[..m.len() - 8]).expect("envelope");
        assert!(policy_body(e.body).is_err(), "a cut policy is refused");
    }
}
