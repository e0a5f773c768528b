//! The bus: service names (defined only here), the `#[repr(C)]` headers that lead
//! every message, and the layouts of the f32 payloads behind them.
//!
//! A message is self-describing: its header carries the wire version and every
//! dimension needed to read the payload, so it can cross a bridge unchanged.
//!
//! In four files: `headers` (the headers, payload layouts, commands and roles),
//! `services` (the names, each service's queueing, the `open_*` functions,
//! [`send_stop`] and [`publish_json`]), `isolation` ([`isolated_config`] and
//! [`node`]: one bus per run) and `heartbeat` ([`Heartbeat`]: liveness).

mod headers;
mod heartbeat;
mod isolation;
mod services;

pub use headers::*;
pub use heartbeat::Heartbeat;
pub use isolation::{isolated_config, node, node_for, shared_node};
pub use services::*;

use thiserror::Error;

/// Version of the header and payload layouts.
pub const WIRE_VERSION: u32 = 3;

/// Now, in ns since the Unix epoch (0 if the clock is before it).
pub fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Why a bus could not be set up, used, or a message could not be read.
#[derive(Debug, Error)]
pub enum BusError {
    /// The prefix or root folder is not acceptable to iceoryx2.
    #[error("bus isolation: {0}")]
    Isolation(String),
    /// An iceoryx2 call failed.
    #[error("iceoryx2 {what}: {detail}")]
    Ipc {
        /// What was being done ("policy subscriber", "opening darl/policy", ...).
        what: String,
        /// iceoryx2's error, as it prints it.
        detail: String,
    },
    /// A message header does not match this build or its payload.
    #[error("bad message on {service}: {why}")]
    BadMessage {
        /// Service name.
        service: &'static str,
        /// What was wrong.
        why: String,
    },
}

/// Maps an iceoryx2 error to [`BusError::Ipc`], saying what was being done:
/// `port_builder.create().map_err(bus::ipc("policy subscriber"))?`.
pub fn ipc<E: std::fmt::Debug>(what: impl Into<String>) -> impl FnOnce(E) -> BusError {
    let what = what.into();
    move |e| BusError::Ipc {
        what,
        detail: format!("{e:?}"),
    }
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
