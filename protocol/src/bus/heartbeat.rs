//! The heartbeat every role publishes, so that the launcher can tell a live role
//! from a hung one.

use super::{BusError, HeartbeatHeader, WIRE_VERSION, ipc, open_heartbeat};
use iceoryx2::prelude::*;

/// Publishes this role's heartbeat at most once per `period` (call [`Heartbeat::beat`]
/// as often as convenient).
pub struct Heartbeat {
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, [f32], HeartbeatHeader>,
    role: u32,
    period: std::time::Duration,
    last: Option<std::time::Instant>,
}

impl Heartbeat {
    /// A heartbeat publisher for `role` (see [`role`](super::role)).
    pub fn new(
        node: &Node<ipc::Service>,
        role: u32,
        period: std::time::Duration,
    ) -> Result<Self, BusError> {
        let publisher = open_heartbeat(node)?
            .publisher_builder()
            .create()
            .map_err(ipc("heartbeat publisher"))?;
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
        self.beat_now(env_steps, policy_version);
    }

    /// Sends a beat now, whatever the period (news the launcher should have at
    /// once, such as a new policy version taken).
    pub fn beat_now(&mut self, env_steps: u64, policy_version: u64) {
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
