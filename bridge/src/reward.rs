//! A reward server for other hosts: a zenoh queryable next to the iceoryx2 reward
//! service (iceoryx2's own gateway does not bridge request-response), and the
//! client that queries it from anywhere the credentials reach.
//!
//! A query carries the request header and `obs | act` ([`wire::reward_request`]);
//! the gateway hands it to the local server unchanged ([`RewardClient::raw`]) and
//! replies with the server's header and rewards ([`wire::reward_response`]).
//! Refusals (bad dims, too many pairs) come back as the server's status and reason.

use crate::credentials::Credentials;
use crate::session::{self, Endpoints};
use crate::{BridgeError, wire};
use darl_protocol::bus::{
    RewardReason, RewardRequestHeader, RewardResponseHeader, RewardStatus, WIRE_VERSION,
};
use darl_reward_server::RewardClient;
use std::path::{Path, PathBuf};
use std::time::Duration;
use zenoh::Wait;

/// The zenoh key of reward service `service` (e.g. `darl/reward` →
/// `darl/serve/darl/reward`).
pub fn key(service: &str) -> String {
    format!("darl/serve/{service}")
}

/// Serves the local reward service `service` (on iceoryx2's default bus, or the
/// given isolation) on zenoh until a signal; `ready` is touched once it listens.
pub fn serve(
    service: &str,
    isolation: Option<(String, PathBuf)>,
    endpoints: &Endpoints,
    cred: &Credentials,
    dictionary: &Path,
    ready: Option<&Path>,
) -> Result<u64, BridgeError> {
    // A node of our own on the same bus, for SIGINT and SIGTERM.
    let node =
        darl_protocol::bus::node_for(isolation.as_ref().map(|(p, r)| (p.as_str(), r.as_path())))?;
    let mut local = RewardClient::connect(service, isolation.clone(), Duration::from_secs(30))
        .map_err(|e| BridgeError::Config(format!("the local reward service '{service}': {e}")))?;
    let z = session::open(session::config(endpoints, cred, dictionary)?)?;
    let queryable = z
        .declare_queryable(key(service))
        .wait()
        .map_err(|e| BridgeError::Zenoh(format!("reward queryable: {e}")))?;
    if let Some(p) = ready {
        std::fs::write(p, b"")
            .map_err(|e| BridgeError::Config(format!("writing {}: {e}", p.display())))?;
    }
    tracing::info!(
        service,
        key = key(service),
        "serving rewards to other hosts"
    );
    let mut answered = 0u64;
    loop {
        use iceoryx2::node::NodeWaitFailure;
        if let Err(NodeWaitFailure::TerminationRequest | NodeWaitFailure::Interrupt) =
            node.wait(Duration::ZERO)
        {
            break;
        }
        let Ok(Some(query)) = queryable.recv_timeout(Duration::from_millis(100)) else {
            continue;
        };
        let bytes = query.payload().map(|p| p.to_bytes().into_owned());
        let answer = match bytes.as_deref().map(wire::decode) {
            Some(Ok(e)) if e.kind == wire::Kind::RewardRequest => {
                match wire::reward_request_body(e.body) {
                    Ok((h, payload)) => match local.raw(h, &payload) {
                        Ok((rh, rp)) => wire::reward_response(&rh, rp.as_slice()),
                        Err(err) => {
                            tracing::warn!(%err, "the local reward server did not answer");
                            refusal(&h, RewardReason::Internal)
                        }
                    },
                    Err(err) => {
                        tracing::warn!(%err, "a malformed reward query");
                        refusal(&RewardRequestHeader::default(), RewardReason::PayloadLength)
                    }
                }
            }
            _ => refusal(&RewardRequestHeader::default(), RewardReason::PayloadLength),
        };
        if let Err(e) = query.reply(query.key_expr().clone(), answer).wait() {
            tracing::warn!(%e, "a reply did not go out");
        }
        answered += 1;
    }
    let _ = z.close().wait();
    Ok(answered)
}

fn refusal(h: &RewardRequestHeader, reason: RewardReason) -> Vec<u8> {
    wire::reward_response(
        &RewardResponseHeader {
            wire_version: WIRE_VERSION,
            status: RewardStatus::Error as u32,
            reason: reason as u32,
            request_id: h.request_id,
            flags: h.flags,
            ..Default::default()
        },
        &[],
    )
}

/// A client of a reward gateway on another host.
pub struct RemoteRewardClient {
    session: zenoh::Session,
    key: String,
    timeout: Duration,
    next_id: u64,
}

/// What an answer carried besides the rewards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RemoteReply {
    /// Which ensemble answered.
    pub ensemble_hash: u64,
    /// Its members.
    pub members: usize,
    /// Server-side time, µs.
    pub server_us: u64,
}

impl RemoteRewardClient {
    /// Connects to the gateway at `endpoint` serving `service`.
    pub fn connect(
        endpoint: &str,
        cred: &Credentials,
        dictionary: &Path,
        service: &str,
        timeout: Duration,
    ) -> Result<Self, BridgeError> {
        let endpoints = Endpoints {
            listen: None,
            connect: vec![endpoint.to_string()],
        };
        let session = session::open(session::config(&endpoints, cred, dictionary)?)?;
        Ok(Self {
            session,
            key: key(service),
            timeout,
            next_id: 1,
        })
    }

    /// Rewards of `n` pairs (`obs [n, od]`, `act [n, ad]`) into `out`.
    pub fn rewards(
        &mut self,
        obs: &[f32],
        act: &[f32],
        obs_dim: usize,
        act_dim: usize,
        out: &mut Vec<f32>,
    ) -> Result<RemoteReply, BridgeError> {
        let n = obs.len() / obs_dim.max(1);
        if obs.len() != n * obs_dim || act.len() != n * act_dim {
            return Err(BridgeError::Config(format!(
                "{} obs floats and {} action floats are not {n} pairs of {obs_dim} + {act_dim}",
                obs.len(),
                act.len()
            )));
        }
        let h = RewardRequestHeader {
            wire_version: WIRE_VERSION,
            obs_dim: obs_dim as u32,
            act_dim: act_dim as u32,
            count: n as u32,
            flags: 0,
            reserved: 0,
            request_id: self.next_id,
        };
        self.next_id += 1;
        let mut payload = Vec::with_capacity(obs.len() + act.len());
        payload.extend_from_slice(obs);
        payload.extend_from_slice(act);
        let (rh, rp) = self.raw(h, &payload)?;
        if rh.status != RewardStatus::Ok as u32 {
            return Err(BridgeError::Zenoh(format!(
                "the reward server refused the query: {}",
                RewardReason::from_u32(rh.reason).name()
            )));
        }
        if rh.request_id != h.request_id || rp.len() < n {
            return Err(BridgeError::Zenoh(format!(
                "the answer (request {}, {} rewards) does not answer request {} of {n} pairs",
                rh.request_id,
                rp.len(),
                h.request_id
            )));
        }
        out.clear();
        out.extend_from_slice(&rp[..n]);
        Ok(RemoteReply {
            ensemble_hash: rh.ensemble_hash,
            members: rh.members as usize,
            server_us: rh.server_us,
        })
    }

    /// Sends any header and payload; the gateway's answer.
    pub fn raw(
        &mut self,
        h: RewardRequestHeader,
        payload: &[f32],
    ) -> Result<(RewardResponseHeader, Vec<f32>), BridgeError> {
        let replies = self
            .session
            .get(&self.key)
            .payload(wire::reward_request(&h, payload))
            .timeout(self.timeout)
            .wait()
            .map_err(|e| BridgeError::Zenoh(format!("query {}: {e}", self.key)))?;
        match replies.recv() {
            Ok(reply) => match reply.result() {
                Ok(sample) => {
                    let bytes = sample.payload().to_bytes();
                    let e = wire::decode(&bytes).map_err(|e| BridgeError::Zenoh(e.to_string()))?;
                    wire::reward_response_body(e.body)
                        .map_err(|e| BridgeError::Zenoh(e.to_string()))
                }
                Err(e) => Err(BridgeError::Zenoh(format!(
                    "the gateway answered with an error: {}",
                    e.payload().try_to_string().unwrap_or_default()
                ))),
            },
            Err(_) => Err(BridgeError::Zenoh(format!(
                "no answer from {} within {:?}: is the gateway up and are the credentials right?",
                self.key, self.timeout
            ))),
        }
    }
}
