//! How bus messages are written to MCAP: topic names, the schemas standard MCAP
//! readers decode (`ros2msg` + `cdr` for the f32 arrays, `json` + `jsonschema` for
//! small control, heartbeat and metric messages), and the CDR encoding and decoding
//! of the array messages.
//!
//! CDR here is plain little-endian XCDR1 as ROS 2 writes it: a 4-byte encapsulation
//! header `00 01 00 00`, then every field aligned to its own size counted from the
//! byte after that header; `float32[]` is a u32 element count followed by the values.

use crate::bus::{PolicyHeader, RewardAuditHeader, TrajectoryHeader, TrajectoryLayout};

/// MCAP topics (one per recorded service).
pub mod topic {
    /// Policy messages.
    pub const POLICY: &str = "/darl/policy";
    /// Trajectory chunks.
    pub const TRAJECTORY: &str = "/darl/trajectory";
    /// Control commands.
    pub const CONTROL: &str = "/darl/control";
    /// Heartbeats.
    pub const HEARTBEAT: &str = "/darl/heartbeat";
    /// Learner metrics, one message per round.
    pub const METRICS: &str = "/darl/metrics";
    /// Reward-server request/response pairs.
    pub const REWARD_AUDIT: &str = "/darl/reward/audit";
}

/// `ros2msg` schema name of policy messages.
pub const POLICY_SCHEMA_NAME: &str = "darl_msgs/msg/Policy";
/// `ros2msg` text of policy messages.
pub const POLICY_SCHEMA: &str = "\
uint32 wire_version
uint32 obs_dim
uint32 act_dim
uint32 n_hidden
uint32[4] hidden
uint64 policy_version
uint64 n_params
uint64 sent_unix_ns
float32[] params
float32[] log_std
float32[] obs_mean
float32[] obs_var
";

/// `ros2msg` schema name of trajectory chunks.
pub const TRAJECTORY_SCHEMA_NAME: &str = "darl_msgs/msg/TrajectoryChunk";
/// `ros2msg` text of trajectory chunks (arrays time-major, flags as 0.0 / 1.0).
pub const TRAJECTORY_SCHEMA: &str = "\
uint32 wire_version
uint32 actor_id
uint32 env_begin
uint32 env_count
uint32 steps
uint32 obs_dim
uint32 act_dim
uint32 params_dim
uint64 policy_version
uint64 seq
uint64 sent_unix_ns
uint64 pack_ns
uint64 policy_bus_ns
uint64 finished_episodes
float64 finished_return_sum
uint64 finished_length_sum
float32[] params
float32[] obs
float32[] actions
float32[] logp
float32[] reward
float32[] terminated
float32[] truncated
float32[] next_obs
";

/// `ros2msg` schema name of reward-audit messages.
pub const REWARD_AUDIT_SCHEMA_NAME: &str = "darl_msgs/msg/RewardAudit";
/// `ros2msg` text of reward-audit messages (kind 1: request, data = obs | act;
/// kind 2: response, data = rewards).
pub const REWARD_AUDIT_SCHEMA: &str = "\
uint32 wire_version
uint32 kind
uint32 obs_dim
uint32 act_dim
uint32 count
uint32 status
uint32 reason
uint32 reserved
uint64 seq
uint64 request_id
uint64 ensemble_hash
float32[] data
";

/// JSON schema of control messages.
pub const CONTROL_JSON_SCHEMA: &str = r#"{"type":"object","properties":{"wire_version":{"type":"integer"},"command":{"type":"string"}},"required":["wire_version","command"]}"#;
/// JSON schema of heartbeats.
pub const HEARTBEAT_JSON_SCHEMA: &str = r#"{"type":"object","properties":{"wire_version":{"type":"integer"},"role":{"type":"string"},"env_steps":{"type":"integer"},"policy_version":{"type":"integer"}},"required":["role","env_steps","policy_version"]}"#;
/// JSON schema of metric messages (one learner round; fields vary by algorithm).
pub const METRICS_JSON_SCHEMA: &str = r#"{"type":"object","properties":{"iteration":{"type":"integer"},"env_steps":{"type":"integer"}},"required":["iteration"]}"#;

/// Little-endian CDR writer that tracks alignment from the end of the 4-byte header.
struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    fn new(capacity: usize) -> Self {
        let mut buf = Vec::with_capacity(capacity + 4);
        buf.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
        Self { buf }
    }
    fn align(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn f32s(&mut self, v: &[f32]) {
        self.u32(v.len() as u32);
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }
}

/// Why a recorded message could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("CDR decode: {0}")]
pub struct CdrError(pub String);

/// Little-endian CDR reader over one message.
struct CdrReader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> CdrReader<'a> {
    fn new(data: &'a [u8]) -> Result<Self, CdrError> {
        if data.len() < 4 || data[..2] != [0x00, 0x01] {
            return Err(CdrError("missing little-endian CDR header".into()));
        }
        Ok(Self { data, pos: 4 })
    }
    fn align(&mut self, n: usize) {
        while !(self.pos - 4).is_multiple_of(n) {
            self.pos += 1;
        }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], CdrError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.data.len())
            .ok_or_else(|| {
                CdrError(format!(
                    "message ends at byte {}, needs {}",
                    self.data.len(),
                    self.pos + n
                ))
            })?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    /// `N` consecutive u32s (a header's leading fields).
    fn u32s<const N: usize>(&mut self) -> Result<[u32; N], CdrError> {
        let mut v = [0u32; N];
        for slot in v.iter_mut() {
            *slot = self.u32()?;
        }
        Ok(v)
    }
    fn u32(&mut self) -> Result<u32, CdrError> {
        self.align(4);
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&mut self) -> Result<u64, CdrError> {
        self.align(8);
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
    /// Element count of a `float32[]` and its raw bytes.
    fn f32s(&mut self) -> Result<&'a [u8], CdrError> {
        let n = self.u32()? as usize;
        self.take(n * 4)
    }
    fn done(&self) -> Result<(), CdrError> {
        // Trailing padding to 4 bytes is tolerated, anything more is not.
        if self.data.len() - self.pos < 4 {
            Ok(())
        } else {
            Err(CdrError(format!(
                "{} unread bytes after the last field",
                self.data.len() - self.pos
            )))
        }
    }
}

/// CDR bytes of a policy message (header fields, then its payload split into arrays).
pub fn encode_policy(h: &PolicyHeader, payload: &[f32]) -> Vec<u8> {
    let mut w = CdrWriter::new(64 + payload.len() * 4);
    for v in [h.wire_version, h.obs_dim, h.act_dim, h.n_hidden] {
        w.u32(v);
    }
    for v in h.hidden {
        w.u32(v);
    }
    w.u64(h.policy_version);
    w.u64(h.n_params);
    w.u64(h.sent_unix_ns);
    let (np, ad, od) = (h.n_params as usize, h.act_dim as usize, h.obs_dim as usize);
    let mut at = 0;
    for n in [np, ad, od, od] {
        let end = (at + n).min(payload.len());
        w.f32s(&payload[at.min(end)..end]);
        at = end;
    }
    w.buf
}

/// The header back from a recorded policy message; checks the array lengths match it.
pub fn decode_policy(data: &[u8]) -> Result<PolicyHeader, CdrError> {
    decode_policy_payload(data).map(|(h, _)| h)
}

/// A policy message's header and its payload as the bus carries it (params, log-std,
/// normalizer mean, normalizer var), each array's length checked against the header.
pub fn decode_policy_payload(data: &[u8]) -> Result<(PolicyHeader, Vec<f32>), CdrError> {
    let mut r = CdrReader::new(data)?;
    let mut h = PolicyHeader {
        wire_version: r.u32()?,
        obs_dim: r.u32()?,
        act_dim: r.u32()?,
        n_hidden: r.u32()?,
        ..Default::default()
    };
    for slot in h.hidden.iter_mut() {
        *slot = r.u32()?;
    }
    h.policy_version = r.u64()?;
    h.n_params = r.u64()?;
    h.sent_unix_ns = r.u64()?;
    let (od, ad) = (h.obs_dim as usize, h.act_dim as usize);
    // Reserve no more than the message holds: the header is another process's word.
    let mut payload = Vec::with_capacity(h.payload_len().min(data.len() / 4));
    for (name, want) in [
        ("params", h.n_params as usize),
        ("log_std", ad),
        ("obs_mean", od),
        ("obs_var", od),
    ] {
        let bytes = r.f32s()?;
        let got = bytes.len() / 4;
        if got != want {
            return Err(CdrError(format!(
                "policy {}: {name} has {got} floats, header says {want}",
                h.policy_version
            )));
        }
        payload.extend(
            bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        );
    }
    r.done()?;
    Ok((h, payload))
}

/// CDR bytes of a reward-audit message.
pub fn encode_reward_audit(h: &RewardAuditHeader, payload: &[f32]) -> Vec<u8> {
    let mut w = CdrWriter::new(64 + payload.len() * 4);
    for v in [
        h.wire_version,
        h.kind,
        h.obs_dim,
        h.act_dim,
        h.count,
        h.status,
        h.reason,
        h.reserved,
    ] {
        w.u32(v);
    }
    w.u64(h.seq);
    w.u64(h.request_id);
    w.u64(h.ensemble_hash);
    w.f32s(payload);
    w.buf
}

/// A recorded reward-audit message: its header and payload length in floats.
pub fn decode_reward_audit(data: &[u8]) -> Result<(RewardAuditHeader, usize), CdrError> {
    let mut r = CdrReader::new(data)?;
    let v = r.u32s::<8>()?;
    let h = RewardAuditHeader {
        wire_version: v[0],
        kind: v[1],
        obs_dim: v[2],
        act_dim: v[3],
        count: v[4],
        status: v[5],
        reason: v[6],
        reserved: v[7],
        seq: r.u64()?,
        request_id: r.u64()?,
        ensemble_hash: r.u64()?,
    };
    let n = r.f32s()?.len() / 4;
    r.done()?;
    Ok((h, n))
}

/// CDR bytes of a trajectory chunk: header fields, then the payload's arrays.
pub fn encode_trajectory(h: &TrajectoryHeader, payload: &[f32]) -> Vec<u8> {
    let mut w = CdrWriter::new(64 + payload.len() * 4 + 32);
    for v in [
        h.wire_version,
        h.actor_id,
        h.env_begin,
        h.env_count,
        h.steps,
        h.obs_dim,
        h.act_dim,
        h.params_dim,
    ] {
        w.u32(v);
    }
    w.u64(h.policy_version);
    w.u64(h.seq);
    w.u64(h.sent_unix_ns);
    w.u64(h.pack_ns);
    w.u64(h.policy_bus_ns);
    w.u64(h.finished_episodes);
    w.u64(h.finished_return_sum.to_bits());
    w.u64(h.finished_length_sum);
    for (_, range) in TrajectoryLayout::new(h).arrays() {
        let (a, b) = (range.start.min(payload.len()), range.end.min(payload.len()));
        w.f32s(&payload[a..b]);
    }
    w.buf
}

/// A recorded trajectory chunk: its header and, for checks, the true rewards.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedChunk {
    /// The chunk header.
    pub header: TrajectoryHeader,
    /// Non-finite floats anywhere in the arrays.
    pub non_finite: usize,
}

/// Decodes a recorded trajectory chunk and checks every array against its header.
pub fn decode_trajectory(data: &[u8]) -> Result<RecordedChunk, CdrError> {
    let (header, payload) = decode_trajectory_payload(data)?;
    Ok(RecordedChunk {
        header,
        non_finite: payload.iter().filter(|v| !v.is_finite()).count(),
    })
}

/// Decodes a recorded trajectory chunk into its header and the payload as the bus
/// carried it (arrays in [`TrajectoryLayout`] order), checking every array's length.
pub fn decode_trajectory_payload(data: &[u8]) -> Result<(TrajectoryHeader, Vec<f32>), CdrError> {
    let mut r = CdrReader::new(data)?;
    let v = r.u32s::<8>()?;
    let header = TrajectoryHeader {
        wire_version: v[0],
        actor_id: v[1],
        env_begin: v[2],
        env_count: v[3],
        steps: v[4],
        obs_dim: v[5],
        act_dim: v[6],
        params_dim: v[7],
        policy_version: r.u64()?,
        seq: r.u64()?,
        sent_unix_ns: r.u64()?,
        pack_ns: r.u64()?,
        policy_bus_ns: r.u64()?,
        finished_episodes: r.u64()?,
        finished_return_sum: f64::from_bits(r.u64()?),
        finished_length_sum: r.u64()?,
    };
    let l = TrajectoryLayout::new(&header);
    if l.len > data.len() {
        return Err(CdrError(format!(
            "chunk header promises {} floats in {} bytes",
            l.len,
            data.len()
        )));
    }
    let mut payload = Vec::with_capacity(l.len);
    for (name, range) in l.arrays() {
        let bytes = r.f32s()?;
        let want = range.len();
        if bytes.len() / 4 != want {
            return Err(CdrError(format!(
                "chunk actor {} seq {}: {name} has {} floats, header says {want}",
                header.actor_id,
                header.seq,
                bytes.len() / 4
            )));
        }
        payload.extend(
            bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        );
    }
    r.done()?;
    Ok((header, payload))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectory_round_trips_and_is_aligned() {
        let h = TrajectoryHeader {
            wire_version: 1,
            actor_id: 3,
            env_begin: 40,
            env_count: 2,
            steps: 3,
            obs_dim: 4,
            act_dim: 1,
            params_dim: 5,
            policy_version: 7,
            seq: 9,
            sent_unix_ns: 123,
            pack_ns: 4,
            policy_bus_ns: 5,
            finished_episodes: 2,
            finished_return_sum: 12.5,
            finished_length_sum: 300,
        };
        let l = TrajectoryLayout::new(&h);
        let payload: Vec<f32> = (0..l.len).map(|i| i as f32).collect();
        let bytes = encode_trajectory(&h, &payload);
        // 4 header + 8 u32 + 8 u64/f64 + 8 length prefixes + the floats.
        assert_eq!(bytes.len(), 4 + 32 + 64 + 8 * 4 + 4 * l.len);
        // The u64 policy_version sits 8-aligned right after the eight u32s.
        assert_eq!(&bytes[36..44], &7u64.to_le_bytes());
        // params array: length prefix then the first float.
        assert_eq!(&bytes[100..104], &10u32.to_le_bytes());
        let c = decode_trajectory(&bytes).expect("decodes");
        assert_eq!(c.header, h);
        assert_eq!(c.non_finite, 0);
        let (h2, p2) = decode_trajectory_payload(&bytes).expect("decodes");
        assert_eq!((h2, p2), (h, payload.clone()));
        // A cut message is refused, not misread.
        assert!(decode_trajectory(&bytes[..bytes.len() - 8]).is_err());
    }

    #[test]
    fn policy_round_trips_and_counts_are_checked() {
        let h = PolicyHeader {
            wire_version: 1,
            obs_dim: 2,
            act_dim: 1,
            n_hidden: 1,
            hidden: [4, 0, 0, 0],
            policy_version: 5,
            n_params: 17,
            sent_unix_ns: 99,
        };
        let payload = vec![0.5f32; h.payload_len()];
        let bytes = encode_policy(&h, &payload);
        assert_eq!(decode_policy(&bytes).expect("decodes"), h);
        let (h2, p2) = decode_policy_payload(&bytes).expect("decodes");
        assert_eq!((h2, p2), (h, payload.clone()));
        let short = encode_policy(&h, &payload[..10]);
        assert!(decode_policy(&short).is_err());
        // A header that promises more than any message holds (a peer's word) is
        // refused, not allocated for.
        let huge = PolicyHeader {
            n_params: 1 << 62,
            ..h
        };
        let mut bytes = encode_policy(&h, &payload);
        let n_params_at = 4 + 4 * (4 + crate::bus::MAX_HIDDEN) + 8;
        bytes[n_params_at..n_params_at + 8].copy_from_slice(&huge.n_params.to_le_bytes());
        let err = decode_policy_payload(&bytes).expect_err("must refuse");
        // Refused for the count patched in (so the offset above is n_params's).
        assert!(
            err.to_string().contains("header says 4611686018427387904"),
            "{err}"
        );
    }

    #[test]
    fn a_trajectory_header_past_any_message_saturates() {
        let h = TrajectoryHeader {
            steps: u32::MAX,
            env_count: u32::MAX,
            obs_dim: u32::MAX,
            act_dim: u32::MAX,
            params_dim: u32::MAX,
            ..Default::default()
        };
        let l = TrajectoryLayout::new(&h);
        assert_eq!(l.len, usize::MAX);
        // The arrays stay in order, so no range is reversed.
        assert!(l.arrays().iter().all(|(_, r)| r.start <= r.end));
        let bytes = encode_trajectory(&h, &[]);
        assert!(decode_trajectory(&bytes).is_err());
    }
}
