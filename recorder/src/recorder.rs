//! The recorder role: one more subscriber on every topic of a run, writing each
//! message to an MCAP file as it arrives. Chunks are closed at least once a
//! second so that a killed recorder loses at most about a second of messages
//! (`darl audit --repair` recovers the rest).

use crate::error::RecorderError;
use darl_protocol::bus::{self, Command, role, service};
use darl_protocol::record::{self, Payloads, topic};
use iceoryx2::node::NodeWaitFailure;
use mcap::records::{MessageHeader, Metadata};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime};

/// What the recorder needs to know.
#[derive(Debug, Clone)]
pub struct RecorderConfig {
    /// Bus prefix and root folder of the run (None: iceoryx2's default config, as a
    /// standalone `darl serve` uses).
    pub isolation: Option<(String, PathBuf)>,
    /// The MCAP file to write.
    pub out: PathBuf,
    /// Written as MCAP metadata record `config` (the run's resolved config).
    pub metadata: BTreeMap<String, String>,
    /// Touched once every subscriber exists (the launcher waits for it).
    pub ready_file: Option<PathBuf>,
    /// Longest time a finished message may sit in an open chunk.
    pub flush_every: Duration,
    /// How long to keep draining after the stop command.
    pub linger: Duration,
    /// Reward services whose audit topics to record.
    pub reward_services: Vec<String>,
    /// Trajectory chunks and reward-audit pairs whole, or as digests.
    pub payloads: Payloads,
}

/// Messages written per topic, returned when the recorder stops.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RecordStats {
    /// Topic → messages written.
    pub messages: BTreeMap<String, u64>,
    /// Bytes of message data written (before compression).
    pub bytes: u64,
    /// Why it stopped: "stop" or "signal".
    pub reason: String,
}

struct Channel {
    id: u16,
    seq: u32,
}

/// The MCAP writer with one channel per topic.
pub(crate) struct Mcap {
    pub(crate) w: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<&'static str, Channel>,
    stats: RecordStats,
}

impl Mcap {
    pub(crate) fn create(cfg: &RecorderConfig) -> Result<Self, RecorderError> {
        let file = File::create(&cfg.out).map_err(|e| RecorderError::Io {
            path: cfg.out.clone(),
            source: e,
        })?;
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // zstd's own worker threads would compete with the actors for the cores.
            .compression_threads(0)
            // Level 1: float arrays compress about as well as at the default level, at
            // a fraction of the CPU the actors and learner need.
            .compression_level(1)
            .chunk_size(Some(4 << 20))
            .profile("darl")
            .create(BufWriter::new(file))?;
        let mut channels = BTreeMap::new();
        let (trajectory, reward_audit) = match cfg.payloads {
            Payloads::Full => (
                (
                    topic::TRAJECTORY,
                    record::TRAJECTORY_SCHEMA_NAME,
                    record::TRAJECTORY_SCHEMA.to_string(),
                ),
                (
                    topic::REWARD_AUDIT,
                    record::REWARD_AUDIT_SCHEMA_NAME,
                    record::REWARD_AUDIT_SCHEMA.to_string(),
                ),
            ),
            Payloads::Digest => (
                (
                    topic::TRAJECTORY_DIGEST,
                    record::TRAJECTORY_DIGEST_SCHEMA_NAME,
                    record::trajectory_digest_schema(),
                ),
                (
                    topic::REWARD_AUDIT_DIGEST,
                    record::REWARD_AUDIT_DIGEST_SCHEMA_NAME,
                    record::reward_audit_digest_schema(),
                ),
            ),
        };
        let policy = (
            topic::POLICY,
            record::POLICY_SCHEMA_NAME,
            record::POLICY_SCHEMA.to_string(),
        );
        for (t, name, text) in [policy, trajectory, reward_audit] {
            let schema = w.add_schema(name, "ros2msg", text.as_bytes())?;
            let id = w.add_channel(schema, t, "cdr", &BTreeMap::new())?;
            channels.insert(t, Channel { id, seq: 0 });
        }
        let json = [
            (topic::CONTROL, "darl.Control", record::CONTROL_JSON_SCHEMA),
            (
                topic::HEARTBEAT,
                "darl.Heartbeat",
                record::HEARTBEAT_JSON_SCHEMA,
            ),
            (topic::METRICS, "darl.Metrics", record::METRICS_JSON_SCHEMA),
        ];
        for (t, name, text) in json {
            let schema = w.add_schema(name, "jsonschema", text.as_bytes())?;
            let id = w.add_channel(schema, t, "json", &BTreeMap::new())?;
            channels.insert(t, Channel { id, seq: 0 });
        }
        w.write_metadata(&Metadata {
            name: "config".into(),
            metadata: cfg.metadata.clone(),
        })?;
        Ok(Self {
            w,
            channels,
            stats: RecordStats::default(),
        })
    }

    pub(crate) fn write(&mut self, topic: &'static str, data: &[u8]) -> Result<(), RecorderError> {
        let now = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let ch = self
            .channels
            .get_mut(topic)
            .ok_or_else(|| RecorderError::Usage(format!("no MCAP channel for topic {topic}")))?;
        self.w.write_to_known_channel(
            &MessageHeader {
                channel_id: ch.id,
                sequence: ch.seq,
                log_time: now,
                publish_time: now,
            },
            data,
        )?;
        ch.seq = ch.seq.wrapping_add(1);
        *self.stats.messages.entry(topic.to_string()).or_default() += 1;
        self.stats.bytes += data.len() as u64;
        Ok(())
    }
}

/// Records until a stop command (plus `linger`) or SIGINT/SIGTERM, then writes the
/// MCAP summary and returns the message counts.
pub fn run(cfg: &RecorderConfig) -> Result<RecordStats, RecorderError> {
    let node = bus::node_for(
        cfg.isolation
            .as_ref()
            .map(|(p, r)| (p.as_str(), r.as_path())),
    )?;
    let policy = bus::open_policy(&node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("policy subscriber"))?;
    let traj = bus::open_trajectory(&node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("trajectory subscriber"))?;
    let control = bus::open_control(&node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("control subscriber"))?;
    let heartbeat = bus::open_heartbeat(&node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("heartbeat subscriber"))?;
    let metrics = bus::open_metrics(&node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("metrics subscriber"))?;
    let traj_listener = bus::open_event(&node, service::TRAJECTORY_EVENT)?
        .listener_builder()
        .create()
        .map_err(bus::ipc("trajectory listener"))?;
    let audits = cfg
        .reward_services
        .iter()
        .map(|name| {
            bus::open_reward_audit(&node, name)?
                .subscriber_builder()
                .create()
                .map_err(bus::ipc("reward audit subscriber"))
        })
        .collect::<Result<Vec<_>, bus::BusError>>()?;
    let mut mcap = Mcap::create(cfg)?;
    if let Some(f) = &cfg.ready_file {
        std::fs::write(f, b"ready\n").map_err(|e| RecorderError::Io {
            path: f.clone(),
            source: e,
        })?;
    }
    tracing::info!(out = %cfg.out.display(), "recorder ready");

    let mut last_flush = Instant::now();
    let mut stop_at: Option<Instant> = None;
    let mut last_policy: Option<u64> = None;
    let reason = loop {
        if let Err(NodeWaitFailure::TerminationRequest | NodeWaitFailure::Interrupt) =
            node.wait(Duration::ZERO)
        {
            break "signal";
        }
        let mut any = false;
        // Policies before the chunks that use them: an actor can only send a chunk of
        // a version published before it, but that version may reach the policy queue
        // after this pass drained it (the chunk then arrives in the same pass), so a
        // chunk of a newer version than recorded drains the policies again first.
        let drain_policies =
            |mcap: &mut Mcap, last: &mut Option<u64>| -> Result<bool, RecorderError> {
                let mut got = false;
                while let Some(s) = policy.receive().map_err(bus::ipc("policy receive"))? {
                    got = true;
                    *last = Some(s.user_header().policy_version);
                    mcap.write(
                        topic::POLICY,
                        &record::encode_policy(s.user_header(), s.payload()),
                    )?;
                }
                Ok(got)
            };
        any |= drain_policies(&mut mcap, &mut last_policy)?;
        while let Some(s) = traj.receive().map_err(bus::ipc("trajectory receive"))? {
            any = true;
            if last_policy.is_none_or(|v| s.user_header().policy_version > v) {
                drain_policies(&mut mcap, &mut last_policy)?;
            }
            let (t, bytes) = cfg.payloads.trajectory(s.user_header(), s.payload());
            mcap.write(t, &bytes)?;
        }
        while let Some(s) = heartbeat.receive().map_err(bus::ipc("heartbeat receive"))? {
            any = true;
            let h = s.user_header();
            let v = serde_json::json!({
                "wire_version": h.wire_version,
                "role": role::name(h.role),
                "env_steps": h.env_steps,
                "policy_version": h.policy_version,
            });
            mcap.write(topic::HEARTBEAT, v.to_string().as_bytes())?;
        }
        for sub in &audits {
            while let Some(s) = sub.receive().map_err(bus::ipc("reward audit receive"))? {
                any = true;
                let (t, bytes) = cfg.payloads.reward_audit(s.user_header(), s.payload());
                mcap.write(t, &bytes)?;
            }
        }
        while let Some(s) = metrics.receive().map_err(bus::ipc("metrics receive"))? {
            any = true;
            mcap.write(topic::METRICS, s.payload())?;
        }
        while let Some(s) = control.receive().map_err(bus::ipc("control receive"))? {
            any = true;
            let h = s.user_header();
            let cmd = Command::from_u32(h.command);
            let v = serde_json::json!({
                "wire_version": h.wire_version,
                "command": cmd.map_or_else(|| format!("unknown-{}", h.command), |c| c.name().to_string()),
            });
            mcap.write(topic::CONTROL, v.to_string().as_bytes())?;
            if cmd == Some(Command::Stop) && stop_at.is_none() {
                stop_at = Some(Instant::now() + cfg.linger);
            }
        }
        if last_flush.elapsed() >= cfg.flush_every {
            mcap.w.flush()?;
            last_flush = Instant::now();
        }
        if stop_at.is_some_and(|t| Instant::now() >= t) {
            break "stop";
        }
        if !any {
            // Trajectories wake us; everything else is picked up within 20 ms.
            let _ = traj_listener.timed_wait(|_| {}, Duration::from_millis(20));
        }
    };
    mcap.stats.reason = reason.into();
    mcap.w.finish()?;
    tracing::info!(?mcap.stats.messages, reason, "recorder finished");
    Ok(mcap.stats)
}
