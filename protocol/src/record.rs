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
    /// Trajectory chunks recorded as digests ([`Payloads::Digest`](super::Payloads)).
    pub const TRAJECTORY_DIGEST: &str = "/darl/trajectory/digest";
    /// Control commands.
    pub const CONTROL: &str = "/darl/control";
    /// Heartbeats.
    pub const HEARTBEAT: &str = "/darl/heartbeat";
    /// Learner metrics, one message per round.
    pub const METRICS: &str = "/darl/metrics";
    /// Reward-server request/response pairs.
    pub const REWARD_AUDIT: &str = "/darl/reward/audit";
    /// Reward-server request/response pairs recorded as digests.
    pub const REWARD_AUDIT_DIGEST: &str = "/darl/reward/audit/digest";
}

/// What the recorder keeps of the large float arrays (trajectory chunks and the
/// reward-audit pairs; policies are always recorded whole).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Payloads {
    /// Every float, so that a recording can be read back for analyses.
    #[default]
    Full,
    /// The message's header fields and a [`Digest`] of its floats: everything the
    /// audit checks, at a few hundred bytes a message instead of a round's samples
    /// (the Humanoid's 21 MB a round), for recordings that are deleted once audited.
    Digest,
}

impl Payloads {
    /// Its name on command lines: `full` or `digest`.
    pub fn name(self) -> &'static str {
        match self {
            Payloads::Full => "full",
            Payloads::Digest => "digest",
        }
    }

    /// The topic a trajectory chunk is recorded on, and its recorded bytes.
    pub fn trajectory(self, h: &TrajectoryHeader, payload: &[f32]) -> (&'static str, Vec<u8>) {
        match self {
            Payloads::Full => (topic::TRAJECTORY, encode_trajectory(h, payload)),
            Payloads::Digest => (
                topic::TRAJECTORY_DIGEST,
                encode_trajectory_digest(h, payload),
            ),
        }
    }

    /// The topic a reward-audit message is recorded on, and its recorded bytes.
    pub fn reward_audit(self, h: &RewardAuditHeader, payload: &[f32]) -> (&'static str, Vec<u8>) {
        match self {
            Payloads::Full => (topic::REWARD_AUDIT, encode_reward_audit(h, payload)),
            Payloads::Digest => (
                topic::REWARD_AUDIT_DIGEST,
                encode_reward_audit_digest(h, payload),
            ),
        }
    }
}

impl std::str::FromStr for Payloads {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "full" => Ok(Payloads::Full),
            "digest" => Ok(Payloads::Digest),
            _ => Err(format!("unknown payload recording {s:?} (full or digest)")),
        }
    }
}

impl std::fmt::Display for Payloads {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a digest message holds in place of a payload's arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Digest {
    /// Floats the payload held.
    pub floats: u64,
    /// Non-finite floats among them.
    pub non_finite: u64,
    /// CRC-32 (IEEE) of the payload as the bus carried it, each float little-endian:
    /// it can be checked against a copy of the data kept elsewhere.
    pub crc32: u32,
}

impl Digest {
    /// The digest of a payload.
    pub fn of(payload: &[f32]) -> Self {
        let mut crc = crc32fast::Hasher::new();
        let mut non_finite = 0u64;
        // Blocks of floats as bytes: one hasher call per block, not per float.
        let mut bytes = [0u8; 4096];
        for block in payload.chunks(bytes.len() / 4) {
            for (b, x) in bytes.chunks_exact_mut(4).zip(block) {
                b.copy_from_slice(&x.to_le_bytes());
                non_finite += u64::from(!x.is_finite());
            }
            crc.update(&bytes[..block.len() * 4]);
        }
        Self {
            floats: payload.len() as u64,
            non_finite,
            crc32: crc.finalize(),
        }
    }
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

/// The fields of a digest message after its header's: floats, non-finite floats
/// and the CRC-32 of the payload ([`Digest`]).
const DIGEST_FIELDS: &str = "\
uint64 payload_floats
uint64 payload_non_finite
uint32 payload_crc32
";

/// `ros2msg` schema name of trajectory digests.
pub const TRAJECTORY_DIGEST_SCHEMA_NAME: &str = "darl_msgs/msg/TrajectoryChunkDigest";

/// `ros2msg` text of trajectory digests: a chunk's header fields and its [`Digest`].
pub fn trajectory_digest_schema() -> String {
    let header = TRAJECTORY_SCHEMA
        .lines()
        .take_while(|l| !l.starts_with("float32[]"))
        .fold(String::new(), |s, l| s + l + "\n");
    header + DIGEST_FIELDS
}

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

/// `ros2msg` schema name of reward-audit digests.
pub const REWARD_AUDIT_DIGEST_SCHEMA_NAME: &str = "darl_msgs/msg/RewardAuditDigest";

/// `ros2msg` text of reward-audit digests: the header fields and a [`Digest`] of `data`.
pub fn reward_audit_digest_schema() -> String {
    REWARD_AUDIT_SCHEMA.replace("float32[] data\n", DIGEST_FIELDS)
}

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
    fn digest(&mut self, d: Digest) {
        self.u64(d.floats);
        self.u64(d.non_finite);
        self.u32(d.crc32);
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
    fn digest(&mut self) -> Result<Digest, CdrError> {
        Ok(Digest {
            floats: self.u64()?,
            non_finite: self.u64()?,
            crc32: self.u32()?,
        })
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
    write_reward_audit_header(&mut w, h);
    w.f32s(payload);
    w.buf
}

/// CDR bytes of a reward-audit digest: the header fields and the payload's [`Digest`].
pub fn encode_reward_audit_digest(h: &RewardAuditHeader, payload: &[f32]) -> Vec<u8> {
    let mut w = CdrWriter::new(96);
    write_reward_audit_header(&mut w, h);
    w.digest(Digest::of(payload));
    w.buf
}

fn write_reward_audit_header(w: &mut CdrWriter, h: &RewardAuditHeader) {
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
}

/// A recorded reward-audit message: its header and payload length in floats.
pub fn decode_reward_audit(data: &[u8]) -> Result<(RewardAuditHeader, usize), CdrError> {
    let mut r = CdrReader::new(data)?;
    let h = read_reward_audit_header(&mut r)?;
    let n = r.f32s()?.len() / 4;
    r.done()?;
    Ok((h, n))
}

/// A recorded reward-audit digest: its header and the payload's [`Digest`].
pub fn decode_reward_audit_digest(data: &[u8]) -> Result<(RewardAuditHeader, Digest), CdrError> {
    let mut r = CdrReader::new(data)?;
    let h = read_reward_audit_header(&mut r)?;
    let d = r.digest()?;
    r.done()?;
    Ok((h, d))
}

fn read_reward_audit_header(r: &mut CdrReader<'_>) -> Result<RewardAuditHeader, CdrError> {
    let v = r.u32s::<8>()?;
    Ok(RewardAuditHeader {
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
    })
}

/// CDR bytes of a trajectory chunk: header fields, then the payload's arrays.
pub fn encode_trajectory(h: &TrajectoryHeader, payload: &[f32]) -> Vec<u8> {
    let mut w = CdrWriter::new(64 + payload.len() * 4 + 32);
    write_trajectory_header(&mut w, h);
    for (_, range) in TrajectoryLayout::new(h).arrays() {
        let (a, b) = (range.start.min(payload.len()), range.end.min(payload.len()));
        w.f32s(&payload[a..b]);
    }
    w.buf
}

/// CDR bytes of a trajectory digest: the chunk's header fields and its payload's
/// [`Digest`] (the floats as the bus carried them, [`TrajectoryLayout`] order).
pub fn encode_trajectory_digest(h: &TrajectoryHeader, payload: &[f32]) -> Vec<u8> {
    let mut w = CdrWriter::new(128);
    write_trajectory_header(&mut w, h);
    w.digest(Digest::of(payload));
    w.buf
}

fn write_trajectory_header(w: &mut CdrWriter, h: &TrajectoryHeader) {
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

/// Decodes a recorded trajectory digest and checks its float count against the
/// header, as [`decode_trajectory`] checks the arrays.
pub fn decode_trajectory_digest(data: &[u8]) -> Result<RecordedChunk, CdrError> {
    let mut r = CdrReader::new(data)?;
    let header = read_trajectory_header(&mut r)?;
    let d = r.digest()?;
    r.done()?;
    let want = TrajectoryLayout::new(&header).len;
    if usize::try_from(d.floats).ok() != Some(want) {
        return Err(CdrError(format!(
            "chunk actor {} seq {}: its payload had {} floats, header says {want}",
            header.actor_id, header.seq, d.floats
        )));
    }
    Ok(RecordedChunk {
        header,
        non_finite: usize::try_from(d.non_finite).unwrap_or(usize::MAX),
    })
}

/// Decodes a recorded trajectory chunk into its header and the payload as the bus
/// carried it (arrays in [`TrajectoryLayout`] order), checking every array's length.
pub fn decode_trajectory_payload(data: &[u8]) -> Result<(TrajectoryHeader, Vec<f32>), CdrError> {
    let mut r = CdrReader::new(data)?;
    let header = read_trajectory_header(&mut r)?;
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

fn read_trajectory_header(r: &mut CdrReader<'_>) -> Result<TrajectoryHeader, CdrError> {
    let v = r.u32s::<8>()?;
    Ok(TrajectoryHeader {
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
    })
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
    fn a_digest_keeps_the_header_and_checks_the_count() {
        let h = TrajectoryHeader {
            wire_version: 1,
            actor_id: 2,
            env_count: 2,
            steps: 3,
            obs_dim: 4,
            act_dim: 1,
            params_dim: 5,
            policy_version: 7,
            seq: 9,
            finished_return_sum: -3.25,
            ..Default::default()
        };
        let l = TrajectoryLayout::new(&h);
        let mut payload: Vec<f32> = (0..l.len).map(|i| i as f32 * 0.5).collect();
        let bytes = encode_trajectory_digest(&h, &payload);
        // Header (4 + 32 + 64) and the digest (8 + 8 + 4): no floats.
        assert_eq!(bytes.len(), 4 + 32 + 64 + 20);
        let c = decode_trajectory_digest(&bytes).expect("decodes");
        assert_eq!((c.header, c.non_finite), (h, 0));
        // The CRC is of the floats' little-endian bytes, whatever their number
        // (more than one of `Digest::of`'s blocks here).
        let long: Vec<f32> = (0..2500).map(|i| (i as f32).sin()).collect();
        let le: Vec<u8> = long.iter().flat_map(|x| x.to_le_bytes()).collect();
        assert_eq!(Digest::of(&long).crc32, crc32fast::hash(&le));
        assert_eq!(Digest::of(&long).floats, 2500);
        // Non-finite floats are counted; a payload short of its header is refused.
        payload[3] = f32::NAN;
        payload[5] = f32::INFINITY;
        let c = decode_trajectory_digest(&encode_trajectory_digest(&h, &payload)).expect("decodes");
        assert_eq!(c.non_finite, 2);
        let short = encode_trajectory_digest(&h, &payload[1..]);
        let e = decode_trajectory_digest(&short).expect_err("must refuse");
        assert!(
            e.to_string()
                .contains(&format!("had {} floats, header says {}", l.len - 1, l.len)),
            "{e}"
        );
        // A full chunk is not a digest, nor the other way round.
        assert!(decode_trajectory_digest(&encode_trajectory(&h, &payload)).is_err());
        assert!(decode_trajectory(&bytes).is_err());
        // The schemas name the header's fields and the digest's, no arrays.
        let schema = trajectory_digest_schema();
        assert!(schema.starts_with("uint32 wire_version\n"), "{schema}");
        assert!(schema.contains("uint64 finished_length_sum\nuint64 payload_floats\n"));
        assert!(!schema.contains("float32[]"), "{schema}");
        let schema = reward_audit_digest_schema();
        assert!(
            schema.ends_with(&format!("uint64 ensemble_hash\n{DIGEST_FIELDS}")),
            "{schema}"
        );
        assert!(!schema.contains("float32[]"), "{schema}");
    }

    #[test]
    fn a_reward_audit_digest_round_trips() {
        let h = RewardAuditHeader {
            wire_version: 1,
            kind: 2,
            count: 3,
            seq: 11,
            ensemble_hash: 0xfeed,
            ..Default::default()
        };
        let data = [1.0f32, 2.0, 3.0];
        let (h2, d) =
            decode_reward_audit_digest(&encode_reward_audit_digest(&h, &data)).expect("decodes");
        assert_eq!((h2, d), (h, Digest::of(&data)));
        assert_eq!(
            decode_reward_audit(&encode_reward_audit(&h, &data)).expect("decodes"),
            (h, 3)
        );
    }

    #[test]
    fn payloads_parse_by_name() {
        for p in [Payloads::Full, Payloads::Digest] {
            assert_eq!(p.name().parse::<Payloads>(), Ok(p));
        }
        assert!("some".parse::<Payloads>().is_err());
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
