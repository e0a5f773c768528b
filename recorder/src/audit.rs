//! `darl audit`: reads a recorded run and checks it. CRCs of every chunk and of the
//! data and summary sections, messages per topic and per actor, policy versions
//! that only increase, trajectory chunks that all refer to a policy recorded
//! before them, and arrays that match their headers. A file cut short by a killed
//! recorder is reported as such; [`repair`] rewrites its readable part into a
//! valid file.

use crate::error::RecorderError;
use darl_protocol::bus::WIRE_VERSION;
use darl_protocol::record::{self, topic};
use mcap::records::{MessageHeader, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::io::Read;
use std::path::Path;

/// What an audit found. `ok` is false when anything is in `violations`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct AuditReport {
    /// The audited file.
    pub file: String,
    /// True when every check passed.
    pub ok: bool,
    /// The file has its footer (false: cut short, see `darl audit --repair`).
    pub complete: bool,
    /// Messages read.
    pub messages: u64,
    /// Messages per topic.
    pub topics: BTreeMap<String, u64>,
    /// Trajectory chunks per actor id.
    pub chunks_per_actor: BTreeMap<u32, u64>,
    /// Heartbeats recorded from each role, by role name.
    pub heartbeats_per_role: BTreeMap<String, u64>,
    /// Policy versions recorded: first and last.
    pub policy_versions: Option<(u64, u64)>,
    /// Chunks of a version an actor had already sent (a restarted actor may resend).
    pub duplicate_chunks: u64,
    /// Chunk-level CRCs that were verified.
    pub chunk_crcs_checked: bool,
    /// Reward-server requests recorded.
    pub reward_requests: u64,
    /// Reward-server responses recorded (answered or refused).
    pub reward_responses: u64,
    /// Trajectory chunks and reward-audit messages recorded as digests (their
    /// header fields and float counts, no floats: `--payloads digest`).
    pub digests: u64,
    /// Metadata records, by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Everything that failed a check (at most the first 50).
    pub violations: Vec<String>,
    /// Violations beyond the first 50.
    pub more_violations: u64,
}

impl AuditReport {
    fn violation(&mut self, v: String) {
        if self.violations.len() < 50 {
            self.violations.push(v);
        } else {
            self.more_violations += 1;
        }
    }
}

/// Visits every record of an MCAP file in file order, decompressing chunks. Stops
/// at the first unreadable record and returns its error (the records before it
/// were visited).
fn walk(
    path: &Path,
    opts: LinearReaderOptions,
    mut on_record: impl FnMut(Record<'_>) -> Result<(), RecorderError>,
) -> Result<Option<mcap::McapError>, RecorderError> {
    let mut file = std::fs::File::open(path).map_err(|e| RecorderError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let mut reader = LinearReader::new_with_options(opts);
    while let Some(ev) = reader.next_event() {
        match ev {
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let buf = reader.insert(n);
                let k = file.read(buf).map_err(|e| RecorderError::Io {
                    path: path.to_path_buf(),
                    source: e,
                })?;
                reader.notify_read(k);
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                match mcap::parse_record(opcode, data) {
                    Ok(r) => on_record(r)?,
                    Err(e) => return Ok(Some(e)),
                }
            }
            Err(e) => return Ok(Some(e)),
        }
    }
    Ok(None)
}

/// Audits a recorded run.
pub fn audit(path: &Path) -> Result<AuditReport, RecorderError> {
    let mut rep = AuditReport {
        file: path.display().to_string(),
        chunk_crcs_checked: true,
        ..Default::default()
    };
    let opts = LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_validate_chunk_crcs(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true);
    let mut channels: HashMap<u16, String> = HashMap::new();
    let mut published: BTreeSet<u64> = BTreeSet::new();
    let mut last_policy: Option<u64> = None;
    let mut last_iteration: Option<u64> = None;
    let mut sent: BTreeSet<(u32, u64)> = BTreeSet::new();
    let mut stats_count: Option<u64> = None;
    // Reward audit: request seq -> its pair count, until its response arrives.
    let mut open_requests: HashMap<u64, u32> = HashMap::new();
    let mut in_summary = false;
    let err = walk(path, opts, |r| {
        match r {
            Record::Channel(c) => {
                channels.insert(c.id, c.topic.clone());
            }
            Record::DataEnd(_) => in_summary = true,
            Record::Footer(_) => rep.complete = true,
            Record::Statistics(s) => stats_count = Some(s.message_count),
            Record::Metadata(m) if !in_summary => {
                rep.metadata.insert(m.name.clone(), m.metadata.clone());
            }
            Record::Message { header, data } => {
                let Some(t) = channels.get(&header.channel_id).cloned() else {
                    rep.violation(format!(
                        "message on channel {} that was never declared",
                        header.channel_id
                    ));
                    return Ok(());
                };
                rep.messages += 1;
                *rep.topics.entry(t.clone()).or_default() += 1;
                if t == topic::REWARD_AUDIT || t == topic::REWARD_AUDIT_DIGEST {
                    let decoded = if t == topic::REWARD_AUDIT {
                        record::decode_reward_audit(&data)
                    } else {
                        rep.digests += 1;
                        record::decode_reward_audit_digest(&data)
                            .map(|(h, d)| (h, usize::try_from(d.floats).unwrap_or(usize::MAX)))
                    };
                    match decoded {
                        Ok((h, n)) => check_reward_audit(&mut rep, &h, n, &mut open_requests),
                        Err(e) => rep.violation(format!("reward audit: {e}")),
                    }
                    return Ok(());
                }
                check_message(
                    &mut rep,
                    &t,
                    &header,
                    &data,
                    &mut published,
                    &mut last_policy,
                    &mut last_iteration,
                    &mut sent,
                );
            }
            _ => {}
        }
        Ok(())
    })?;
    if let Some(e) = err {
        let what = match e {
            mcap::McapError::BadChunkCrc { .. }
            | mcap::McapError::BadDataCrc { .. }
            | mcap::McapError::BadSummaryCrc { .. } => format!("CRC mismatch: {e}"),
            _ if !rep.complete => format!(
                "file ends early after {} messages ({e}); `darl audit --repair` rewrites the readable part",
                rep.messages
            ),
            _ => format!("unreadable record: {e}"),
        };
        rep.violation(what);
    } else if !rep.complete {
        rep.violation("file has no footer (recorder killed?)".into());
    }
    if let Some(n) = stats_count
        && n != rep.messages
    {
        rep.violation(format!(
            "summary statistics count {n} messages, the data section holds {}",
            rep.messages
        ));
    }
    if rep.messages == 0 {
        rep.violation("no messages recorded".into());
    }
    let mut unanswered: Vec<u64> = open_requests.into_keys().collect();
    unanswered.sort_unstable();
    for seq in unanswered.iter().take(10) {
        rep.violation(format!("reward request {seq} has no recorded response"));
    }
    rep.policy_versions = published.first().copied().zip(published.last().copied());
    rep.ok = rep.violations.is_empty();
    Ok(rep)
}

/// Pairs reward-audit requests with their responses by sequence number (`n`: the
/// floats of the message's data).
fn check_reward_audit(
    rep: &mut AuditReport,
    h: &darl_protocol::bus::RewardAuditHeader,
    n: usize,
    open: &mut HashMap<u64, u32>,
) {
    use darl_protocol::bus::{RewardStatus, audit_kind};
    match h.kind {
        audit_kind::REQUEST => {
            rep.reward_requests += 1;
            if open.insert(h.seq, h.count).is_some() {
                rep.violation(format!("reward request {} recorded twice", h.seq));
            }
        }
        audit_kind::RESPONSE => {
            rep.reward_responses += 1;
            match open.remove(&h.seq) {
                None => rep.violation(format!(
                    "reward response {} without a recorded request",
                    h.seq
                )),
                Some(count) => {
                    let ok = h.status == RewardStatus::Ok as u32;
                    if ok && (h.count != count || n != count as usize) {
                        rep.violation(format!(
                            "reward response {} answers {} of {count} pairs",
                            h.seq, n
                        ));
                    }
                }
            }
        }
        k => rep.violation(format!("reward audit message of unknown kind {k}")),
    }
}

#[allow(clippy::too_many_arguments)]
fn check_message(
    rep: &mut AuditReport,
    t: &str,
    h: &MessageHeader,
    data: &[u8],
    published: &mut BTreeSet<u64>,
    last_policy: &mut Option<u64>,
    last_iteration: &mut Option<u64>,
    sent: &mut BTreeSet<(u32, u64)>,
) {
    let at = h.sequence;
    match t {
        topic::POLICY => match record::decode_policy(data) {
            Ok(p) => {
                if p.wire_version != WIRE_VERSION {
                    rep.violation(format!("policy #{at}: wire version {}", p.wire_version));
                }
                if last_policy.is_some_and(|l| p.policy_version <= l) {
                    rep.violation(format!(
                        "policy version {} recorded after version {}",
                        p.policy_version,
                        last_policy.unwrap_or(0)
                    ));
                }
                *last_policy = Some(p.policy_version);
                published.insert(p.policy_version);
            }
            Err(e) => rep.violation(format!("policy #{at}: {e}")),
        },
        topic::TRAJECTORY | topic::TRAJECTORY_DIGEST => match if t == topic::TRAJECTORY {
            record::decode_trajectory(data)
        } else {
            rep.digests += 1;
            record::decode_trajectory_digest(data)
        } {
            Ok(c) => {
                let ch = c.header;
                *rep.chunks_per_actor.entry(ch.actor_id).or_default() += 1;
                if ch.wire_version != WIRE_VERSION {
                    rep.violation(format!("chunk #{at}: wire version {}", ch.wire_version));
                }
                if !published.contains(&ch.policy_version) {
                    rep.violation(format!(
                        "chunk #{at} of actor {} refers to policy {}, which was not recorded before it",
                        ch.actor_id, ch.policy_version
                    ));
                }
                if !sent.insert((ch.actor_id, ch.policy_version)) {
                    rep.duplicate_chunks += 1;
                }
                if c.non_finite > 0 {
                    rep.violation(format!(
                        "chunk #{at} of actor {} holds {} non-finite floats",
                        ch.actor_id, c.non_finite
                    ));
                }
            }
            Err(e) => rep.violation(format!("chunk #{at}: {e}")),
        },
        topic::METRICS | topic::HEARTBEAT | topic::CONTROL => {
            match serde_json::from_slice::<serde_json::Value>(data) {
                Ok(v) => {
                    if t == topic::METRICS {
                        match v["iteration"].as_u64() {
                            Some(i) if last_iteration.is_none_or(|l| i > l) => {
                                *last_iteration = Some(i)
                            }
                            Some(i) => rep.violation(format!(
                                "metrics iteration {i} after {}",
                                last_iteration.unwrap_or(0)
                            )),
                            None => rep.violation(format!("metrics #{at} has no iteration")),
                        }
                    }
                    if t == topic::HEARTBEAT {
                        let r = v["role"].as_str().unwrap_or("?").to_string();
                        *rep.heartbeats_per_role.entry(r).or_default() += 1;
                    }
                }
                Err(e) => rep.violation(format!("{t} #{at}: not JSON ({e})")),
            }
        }
        _ => {}
    }
}

/// Calls `f` with every trajectory chunk of a recording, in file order: its header
/// and its payload in `TrajectoryLayout` order (for analyses of recorded data). A
/// recording of digests (`--payloads digest`) holds no payloads: refused, with why.
pub fn for_each_chunk(
    path: &Path,
    mut f: impl FnMut(&darl_protocol::bus::TrajectoryHeader, &[f32]),
) -> Result<u64, RecorderError> {
    let mut channels: HashMap<u16, String> = HashMap::new();
    let mut n = 0;
    let opts = LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_validate_chunk_crcs(true);
    let err = walk(path, opts, |r| {
        match r {
            Record::Channel(c) if c.topic == topic::TRAJECTORY_DIGEST => {
                return Err(RecorderError::Usage(format!(
                    "{} holds digests of its trajectory chunks, not their floats (it was \
                     recorded with `--payloads digest`, as `darl compare` and `darl campaign` \
                     record the runs whose recordings they delete once audited); record the \
                     run with `--payloads full` (`darl compare --keep-run-files`) to read it back",
                    path.display()
                )));
            }
            Record::Channel(c) => {
                channels.insert(c.id, c.topic.clone());
            }
            Record::Message { header, data }
                if channels.get(&header.channel_id).map(String::as_str)
                    == Some(topic::TRAJECTORY) =>
            {
                let (h, payload) = record::decode_trajectory_payload(&data)
                    .map_err(|e| RecorderError::Usage(format!("{}: {e}", path.display())))?;
                f(&h, &payload);
                n += 1;
            }
            _ => {}
        }
        Ok(())
    })?;
    match err {
        Some(e) => Err(RecorderError::Mcap(e)),
        None => Ok(n),
    }
}

/// What [`repair`] kept.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RepairReport {
    /// The repaired file.
    pub out: String,
    /// Messages copied.
    pub messages: u64,
    /// Metadata records copied.
    pub metadata: u64,
    /// Why reading stopped, if it did not reach the end.
    pub stopped: Option<String>,
}

/// Copies every readable schema, channel, message and metadata record of `input`
/// (for example a file cut short by a killed recorder) into a new valid `out`.
pub fn repair(input: &Path, out: &Path) -> Result<RepairReport, RecorderError> {
    if input == out {
        return Err(RecorderError::Usage(
            "repair writes a new file: give an output path other than the input".into(),
        ));
    }
    let tmp = out.with_extension("mcap.partial");
    let file = std::fs::File::create(&tmp).map_err(|e| RecorderError::Io {
        path: tmp.clone(),
        source: e,
    })?;
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .profile("darl")
        .create(std::io::BufWriter::new(file))?;
    let mut rep = RepairReport {
        out: out.display().to_string(),
        ..Default::default()
    };
    let (mut schemas, mut chans) = (BTreeSet::new(), BTreeSet::new());
    let mut in_summary = false;
    let opts = LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_validate_chunk_crcs(true);
    let stopped = walk(input, opts, |r| {
        match r {
            Record::DataEnd(_) => in_summary = true,
            _ if in_summary => {}
            Record::Schema { header, data } if schemas.insert(header.id) => {
                w.add_schema_with_id(header.id, &header.name, &header.encoding, &data)?;
            }
            Record::Channel(c) if chans.insert(c.id) => {
                w.add_channel_with_id(
                    c.id,
                    c.schema_id,
                    &c.topic,
                    &c.message_encoding,
                    &c.metadata,
                )?;
            }
            Record::Message { header, data } => {
                w.write_to_known_channel(&header, &data)?;
                rep.messages += 1;
            }
            Record::Metadata(m) => {
                w.write_metadata(&m)?;
                rep.metadata += 1;
            }
            _ => {}
        }
        Ok(())
    })?;
    w.finish()?;
    drop(w);
    std::fs::rename(&tmp, out).map_err(|e| RecorderError::Io {
        path: out.to_path_buf(),
        source: e,
    })?;
    rep.stopped = stopped.map(|e| e.to_string());
    Ok(rep)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recorder::{Mcap, RecorderConfig};
    use darl_protocol::bus::{PolicyHeader, TrajectoryHeader, TrajectoryLayout};
    use darl_protocol::record::Payloads;
    use std::path::PathBuf;
    use std::time::Duration;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("darl-audit-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("tmp dir");
        d.join(name)
    }

    fn policy(v: u64) -> Vec<u8> {
        let h = PolicyHeader {
            wire_version: WIRE_VERSION,
            obs_dim: 2,
            act_dim: 1,
            n_hidden: 1,
            hidden: [3, 0, 0, 0],
            policy_version: v,
            n_params: 13,
            sent_unix_ns: 0,
        };
        record::encode_policy(&h, &vec![0.1; h.payload_len()])
    }

    fn chunk(actor: u32, v: u64, fill: f32) -> Vec<u8> {
        let (h, payload) = chunk_parts(actor, v, fill);
        record::encode_trajectory(&h, &payload)
    }

    fn chunk_parts(actor: u32, v: u64, fill: f32) -> (TrajectoryHeader, Vec<f32>) {
        let h = TrajectoryHeader {
            wire_version: WIRE_VERSION,
            actor_id: actor,
            env_count: 2,
            steps: 50,
            obs_dim: 2,
            act_dim: 1,
            params_dim: 4,
            policy_version: v,
            seq: v,
            ..Default::default()
        };
        // Varying values so that zstd chunks are not all alike.
        let payload: Vec<f32> = (0..TrajectoryLayout::new(&h).len)
            .map(|i| fill + (i as f32).sin())
            .collect();
        (h, payload)
    }

    /// Writes a run: `rounds` policies, 2 actors per round, metrics; `extra` last.
    fn write_run(path: &Path, rounds: u64, extra: &[(&'static str, Vec<u8>)], finish: bool) {
        write_run_as(path, rounds, extra, finish, Payloads::Full);
    }

    /// [`write_run`] with its chunks recorded as `payloads` says.
    fn write_run_as(
        path: &Path,
        rounds: u64,
        extra: &[(&'static str, Vec<u8>)],
        finish: bool,
        payloads: Payloads,
    ) {
        let cfg = RecorderConfig {
            isolation: None,
            out: path.to_path_buf(),
            metadata: BTreeMap::from([("text".to_string(), "task = \"hopper\"".to_string())]),
            ready_file: None,
            flush_every: Duration::from_secs(1),
            linger: Duration::ZERO,
            reward_services: Vec::new(),
            payloads,
        };
        let mut m = Mcap::create(&cfg).expect("create");
        for v in 1..=rounds {
            m.write(topic::POLICY, &policy(v)).expect("write");
            for a in 0..2 {
                let (h, p) = chunk_parts(a, v, v as f32);
                let (t, bytes) = payloads.trajectory(&h, &p);
                m.write(t, &bytes).expect("write");
            }
            let line = format!("{{\"iteration\":{v},\"env_steps\":{}}}", v * 200);
            m.write(topic::METRICS, line.as_bytes()).expect("write");
            // One chunk per round, as the one-second flush would give.
            m.w.flush().expect("flush");
        }
        for (t, d) in extra {
            m.write(t, d).expect("write");
        }
        if finish {
            m.w.finish().expect("finish");
        } else {
            m.w.flush().expect("flush");
            std::mem::forget(m); // no summary, like a killed recorder
        }
    }

    #[test]
    fn a_clean_run_passes_with_counts_per_topic_and_actor() {
        let p = tmp("clean.mcap");
        write_run(&p, 4, &[], true);
        let r = audit(&p).expect("audit");
        assert!(r.ok, "{:?}", r.violations);
        assert!(r.complete);
        assert_eq!(r.messages, 16);
        assert_eq!(r.topics[topic::POLICY], 4);
        assert_eq!(r.topics[topic::TRAJECTORY], 8);
        assert_eq!(r.chunks_per_actor[&0], 4);
        assert_eq!(r.chunks_per_actor[&1], 4);
        assert_eq!(r.policy_versions, Some((1, 4)));
        assert_eq!(r.metadata["config"]["text"], "task = \"hopper\"");
    }

    #[test]
    fn a_digest_recording_passes_the_same_checks_and_cannot_be_read_back() {
        let (full, digest) = (tmp("as-full.mcap"), tmp("as-digest.mcap"));
        write_run(&full, 4, &[], true);
        // A digest of a chunk holding a NaN, and one whose payload fell short of
        // its header, are the same violations a full recording shows.
        let (h, mut p) = chunk_parts(0, 4, 0.0);
        p[7] = f32::NAN;
        let nan = record::encode_trajectory_digest(&TrajectoryHeader { seq: 40, ..h }, &p);
        let short =
            record::encode_trajectory_digest(&TrajectoryHeader { actor_id: 1, ..h }, &p[1..]);
        write_run_as(
            &digest,
            4,
            &[
                (topic::TRAJECTORY_DIGEST, nan),
                (topic::TRAJECTORY_DIGEST, short),
            ],
            true,
            Payloads::Digest,
        );
        let (a, b) = (audit(&full).expect("audit"), audit(&digest).expect("audit"));
        assert!(a.ok && a.digests == 0, "{:?}", a.violations);
        assert_eq!(b.messages, a.messages + 2);
        assert_eq!(b.topics[topic::TRAJECTORY_DIGEST], 10);
        assert!(!b.topics.contains_key(topic::TRAJECTORY));
        assert_eq!(b.digests, 10);
        assert_eq!(b.chunks_per_actor[&0], 5);
        assert_eq!(b.policy_versions, a.policy_versions);
        assert_eq!(b.violations.len(), 2, "{:?}", b.violations);
        assert!(
            b.violations[0].contains("holds 1 non-finite floats"),
            "{:?}",
            b.violations
        );
        assert!(
            b.violations[1].contains("had 907 floats, header says 908"),
            "{:?}",
            b.violations
        );
        // A 908-float chunk is about 120 bytes as a digest.
        let size = |p: &Path| std::fs::metadata(p).expect("size").len();
        assert!(
            size(&digest) < size(&full) / 3,
            "{} vs {}",
            size(&digest),
            size(&full)
        );
        // Analyses that read the floats back say why they cannot.
        let mut seen = 0;
        assert_eq!(for_each_chunk(&full, |_, _| seen += 1).expect("reads"), 8);
        let e = for_each_chunk(&digest, |_, _| seen += 1).expect_err("no floats");
        assert!(e.to_string().contains("--payloads digest"), "{e}");
        assert_eq!(seen, 8);
    }

    #[test]
    fn a_chunk_of_an_unpublished_policy_and_a_version_going_back_are_violations() {
        let p = tmp("bad.mcap");
        write_run(
            &p,
            3,
            &[
                (topic::TRAJECTORY, chunk(0, 9, 0.0)),
                (topic::POLICY, policy(2)),
            ],
            true,
        );
        let r = audit(&p).expect("audit");
        assert!(!r.ok);
        assert_eq!(r.violations.len(), 2, "{:?}", r.violations);
        assert!(r.violations[0].contains("refers to policy 9"));
        assert!(r.violations[1].contains("policy version 2 recorded after version 3"));
    }

    #[test]
    fn a_flipped_byte_fails_the_crc_check() {
        let p = tmp("crc.mcap");
        write_run(&p, 3, &[], true);
        let mut bytes = std::fs::read(&p).expect("read");
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x55;
        std::fs::write(&p, &bytes).expect("write");
        let r = audit(&p).expect("audit");
        assert!(!r.ok);
        assert!(
            r.violations
                .iter()
                .any(|v| v.contains("CRC") || v.contains("unreadable")),
            "{:?}",
            r.violations
        );
    }

    #[test]
    fn a_truncated_file_is_reported_and_repaired_into_a_valid_one() {
        let p = tmp("cut.mcap");
        write_run(&p, 5, &[], false);
        let full = std::fs::read(&p).expect("read");
        // Cut inside the last round's chunk.
        std::fs::write(&p, &full[..full.len() - 300]).expect("write");
        let r = audit(&p).expect("audit");
        assert!(!r.ok);
        assert!(!r.complete);
        assert!(r.violations[0].contains("--repair"), "{:?}", r.violations);
        let fixed = tmp("cut-repaired.mcap");
        let rep = repair(&p, &fixed).expect("repair");
        // Rounds 1-4 were in closed chunks (4 messages each); round 5 was cut.
        assert_eq!(rep.messages, 16);
        assert_eq!(rep.metadata, 1);
        let r2 = audit(&fixed).expect("audit");
        assert!(r2.ok, "{:?}", r2.violations);
        assert!(r2.complete);
        assert_eq!(r2.policy_versions, Some((1, 4)));
        assert!(repair(&fixed, &fixed).is_err());
    }
}
