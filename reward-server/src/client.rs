//! The Rust client of a reward server: connect to a service, send observations and
//! actions, get rewards. A request that gets no answer within the timeout (the
//! server died or is restarting) is an error; the next call reconnects.

use crate::error::ServeError;
use crate::server::node;
use darl_protocol::bus::{
    self, RewardReason, RewardRequestHeader, RewardResponseHeader, RewardStatus, WIRE_VERSION,
    reward_flags,
};
use iceoryx2::prelude::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};

type Factory = bus::RewardService;
type Port = iceoryx2::port::client::Client<
    ipc::Service,
    [f32],
    RewardRequestHeader,
    [f32],
    RewardResponseHeader,
>;

/// What a reply carried besides the rewards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reply {
    /// Which ensemble answered.
    pub ensemble_hash: u64,
    /// Its members.
    pub members: usize,
    /// Server-side time, µs.
    pub server_us: u64,
}

/// The ports of one connection.
struct Ports {
    /// Kept so that the service outlives the ports.
    _factory: Factory,
    port: Port,
    /// Wakes the server.
    notifier: iceoryx2::port::notifier::Notifier<ipc::Service>,
    /// Woken when the server has answered a batch; `None` (all listener slots taken)
    /// polls instead.
    done: Option<iceoryx2::port::listener::Listener<ipc::Service>>,
}

/// How long a client spins on its answer before it blocks (small queries are
/// answered in tens of µs; a spinning client of a long query would take a core from
/// the server, which uses them all).
const SPIN: Duration = Duration::from_micros(50);

/// Longest block between two polls: bounds the cost of a missed wake-up (a server
/// restarted under the client, one that predates the done event).
const WAIT_SLICE: Duration = Duration::from_millis(2);

/// A connection to one reward service.
pub struct RewardClient {
    service: String,
    node: Node<ipc::Service>,
    ports: Option<Ports>,
    next_id: u64,
    timeout: Duration,
}

impl RewardClient {
    /// Connects to `service` (iceoryx2's default config, or the given isolation).
    pub fn connect(
        service: &str,
        isolation: Option<(String, PathBuf)>,
        timeout: Duration,
    ) -> Result<Self, ServeError> {
        let node = node(&isolation)?;
        let mut c = Self {
            service: service.into(),
            node,
            ports: None,
            next_id: 1,
            timeout,
        };
        c.reconnect()?;
        Ok(c)
    }

    fn reconnect(&mut self) -> Result<(), ServeError> {
        self.ports = None;
        let factory = bus::open_reward(&self.node, &self.service, 16)?;
        let port = factory
            .client_builder()
            .initial_max_slice_len(1024)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(bus::ipc("client"))?;
        let notifier = bus::open_reward_event(&self.node, &self.service)?
            .notifier_builder()
            .create()
            .map_err(bus::ipc("notifier"))?;
        let done = bus::open_reward_done(&self.node, &self.service)
            .ok()
            .and_then(|f| f.listener_builder().create().ok());
        self.ports = Some(Ports {
            _factory: factory,
            port,
            notifier,
            done,
        });
        Ok(())
    }

    /// Rewards of `n` pairs (`obs [n, od]`, `act [n, ad]`) into `out` (resized to n).
    pub fn rewards(
        &mut self,
        obs: &[f32],
        act: &[f32],
        obs_dim: usize,
        act_dim: usize,
        out: &mut Vec<f32>,
    ) -> Result<Reply, ServeError> {
        self.query(obs, act, obs_dim, act_dim, false, out, None)
    }

    /// Rewards and each member's output (`per_member [n, members]`).
    pub fn rewards_per_member(
        &mut self,
        obs: &[f32],
        act: &[f32],
        obs_dim: usize,
        act_dim: usize,
        out: &mut Vec<f32>,
        per_member: &mut Vec<f32>,
    ) -> Result<Reply, ServeError> {
        self.query(obs, act, obs_dim, act_dim, true, out, Some(per_member))
    }

    /// Sends any header and payload (for tests of the server's input checks).
    pub fn raw(
        &mut self,
        header: RewardRequestHeader,
        payload: &[f32],
    ) -> Result<(RewardResponseHeader, Vec<f32>), ServeError> {
        if self.ports.is_none() {
            self.reconnect()?;
        }
        let Some(Ports {
            port,
            notifier,
            done,
            ..
        }) = self.ports.as_ref()
        else {
            return Err(ServeError::Protocol("not connected".into()));
        };
        let mut req = port
            .loan_slice_uninit(payload.len())
            .map_err(bus::ipc("loan"))?;
        *req.user_header_mut() = header;
        let pending = req
            .write_from_slice(payload)
            .send()
            .map_err(bus::ipc("send"))?;
        let _ = notifier.notify();
        let t0 = Instant::now();
        loop {
            match pending.receive() {
                Ok(Some(r)) => return Ok((*r.user_header(), r.payload().to_vec())),
                Ok(None) => {}
                Err(e) => {
                    self.ports = None;
                    return Err(bus::ipc("receive")(e).into());
                }
            }
            let waited = t0.elapsed();
            if waited > self.timeout {
                // Server gone or restarting: drop the ports, reconnect next time.
                drop(pending);
                self.ports = None;
                return Err(ServeError::Timeout {
                    service: self.service.clone(),
                    timeout_ms: self.timeout.as_millis() as u64,
                });
            }
            if waited < SPIN {
                std::hint::spin_loop();
                continue;
            }
            let slice = WAIT_SLICE.min(self.timeout - waited);
            match done {
                // Any batch's wake-up (other clients' too) sends it back to the check.
                Some(l) => {
                    let _ = l.timed_wait(|_| {}, slice);
                }
                None => std::thread::sleep(slice.min(Duration::from_micros(50))),
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn query(
        &mut self,
        obs: &[f32],
        act: &[f32],
        od: usize,
        ad: usize,
        members: bool,
        out: &mut Vec<f32>,
        per_member: Option<&mut Vec<f32>>,
    ) -> Result<Reply, ServeError> {
        if od == 0 || ad == 0 || !obs.len().is_multiple_of(od) || act.len() != obs.len() / od * ad {
            return Err(ServeError::Usage(format!(
                "{} obs floats and {} action floats are not pairs of {od} + {ad}",
                obs.len(),
                act.len()
            )));
        }
        let n = obs.len() / od;
        let id = self.next_id;
        self.next_id += 1;
        let header = RewardRequestHeader {
            wire_version: WIRE_VERSION,
            obs_dim: od as u32,
            act_dim: ad as u32,
            count: n as u32,
            flags: if members { reward_flags::PER_MEMBER } else { 0 },
            reserved: 0,
            request_id: id,
        };
        let payload: Vec<f32> = obs.iter().chain(act).copied().collect();
        let (h, p) = self.raw(header, &payload)?;
        if h.status != RewardStatus::Ok as u32 {
            return Err(ServeError::Refused(RewardReason::from_u32(h.reason)));
        }
        let m = h.members as usize;
        if h.request_id != id || h.count as usize != n || p.len() < n {
            return Err(ServeError::Protocol(format!(
                "response {} for {n} pairs of request {id} ({} floats)",
                h.request_id,
                p.len()
            )));
        }
        out.clear();
        out.extend_from_slice(&p[..n]);
        if let Some(pm) = per_member {
            pm.clear();
            pm.extend_from_slice(&p[n..(n + n * m).min(p.len())]);
        }
        Ok(Reply {
            ensemble_hash: h.ensemble_hash,
            members: m,
            server_us: h.server_us,
        })
    }
}
