//! The recorder role and the audit of its files.
//!
//! - [`recorder::run`]: subscribes to every topic of a run and writes `run.mcap`
//!   (schemas in `darl_protocol::record`), flushing chunks every second.
//! - [`audit::audit`]: validates a recorded file (CRCs, counts, policy versions,
//!   chunk-to-policy references); [`audit::repair`] rewrites the readable part of a
//!   truncated file.

pub mod audit;
pub mod cli;
mod error;
pub mod recorder;

pub use audit::{AuditReport, RepairReport, audit, for_each_chunk, repair};
pub use error::RecorderError;
pub use recorder::{RecordStats, RecorderConfig, run};
