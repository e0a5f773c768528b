//! Wire types, service names and file formats shared by every DARL-rs process.
//!
//! Today: the file codec ([`codec`]) that every saved artifact (policies, demos,
//! checkpoints, ensembles) goes through. Bus headers and service names arrive with
//! the bus issue.

pub mod bus;
pub mod codec;

pub use codec::{CodecError, FileKind, read_file, write_file};
