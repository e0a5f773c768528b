//! Wire types, service names and file formats shared by every DARL-rs process.
//!
//! - [`argv`]: a role's command line, built from its argument struct.
//! - [`bus`]: service names, `#[repr(C)]` headers and payload layouts, isolated configs.
//! - [`codec`]: the file codec every saved artifact (policies, demos, checkpoints,
//!   ensembles) goes through.
//! - [`record`]: MCAP topics, schemas and the CDR encoding of recorded messages.

pub mod argv;
pub mod bus;
pub mod codec;
pub mod logging;
pub mod record;

pub use argv::Argv;
pub use codec::{CodecError, FileKind, read_file, write_file};
