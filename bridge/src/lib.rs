//! The bridge: one run's bus between hosts, over zenoh.
//!
//! iceoryx2 is shared memory, so each host of a run keeps its own bus; one bridge
//! process per host carries what must cross between them. The learner's host
//! ("home") sends policies and control commands and receives trajectory chunks and
//! heartbeats; every other host does the reverse. A role never knows which host its
//! peer is on: it sees one bus.
//!
//! - [`cli`]: the bridge's arguments (also what the launcher fills in).
//! - [`wire`]: the envelope around the unchanged messages.
//! - [`reliable`]: exactly-once chunks over a link that may drop.
//! - [`keys`]: the run's zenoh key expressions and its run key.
//! - [`credentials`]: the run's shared secret.
//! - `session` and `gateway` (feature `zenoh`): the zenoh session and the loop.
//! - `reward` (feature `zenoh`): a reward server's gateway for other hosts, and
//!   [`reward::RemoteRewardClient`].
//!
//! Without the `zenoh` feature the crate has no zenoh in it: the `darl` binary
//! depends on it that way, to start bridges without compiling zenoh itself.

pub mod cli;
pub mod credentials;
#[cfg(feature = "zenoh")]
pub mod gateway;
pub mod keys;
pub mod reliable;
#[cfg(feature = "zenoh")]
pub mod reward;
#[cfg(feature = "zenoh")]
pub mod session;
pub mod wire;

pub use cli::BridgeArgs;
pub use credentials::{Credentials, CredentialsError};
pub use keys::{Keys, run_key};

/// Why a bridge could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// A setting the bridge cannot use.
    #[error("bridge config: {0}")]
    Config(String),
    /// The credentials file.
    #[error(transparent)]
    Credentials(#[from] CredentialsError),
    /// zenoh refused something.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The local bus.
    #[error(transparent)]
    Bus(#[from] darl_protocol::bus::BusError),
    /// The learner's host has not been heard from.
    #[error(
        "the learner's host has been silent for {seconds} s (connecting to {endpoints}): is it up, and are the credentials the same?"
    )]
    PeerSilent {
        /// The timeout.
        seconds: f64,
        /// Where this bridge connects.
        endpoints: String,
    },
}
