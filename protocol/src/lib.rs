//! Wire types, service names and file formats shared by every DARL-rs process.
//!
//! - [`argv`]: a role's command line, built from its argument struct.
//! - [`bus`]: service names, `#[repr(C)]` headers and payload layouts, isolated configs.
//! - [`codec`]: the file codec every saved artifact (policies, demos, checkpoints,
//!   ensembles) goes through.
//! - [`record`]: MCAP topics, schemas and the CDR encoding of recorded messages.
//! - [`logging`], [`print_line`] and [`failure`]: how every binary logs, prints its
//!   report line and reports its final error.

pub mod argv;
pub mod bus;
pub mod codec;
pub mod logging;
pub mod record;

pub use argv::Argv;
pub use codec::{CodecError, FileKind, read_file, write_file};

/// An error and its causes on one line, `outer: cause: root`, as every binary prints
/// its final error: like anyhow's `{:#}`, but a cause whose text the line already
/// ends with is not repeated (our errors that wrap an I/O error say `<path>: <error>`
/// and also expose it as their source).
pub fn error_text(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let c_text = c.to_string();
        if !text.ends_with(&c_text) {
            text.push_str(": ");
            text.push_str(&c_text);
        }
        cause = c.source();
    }
    text
}

/// A binary's exit on error: `<program>: error: <error_text>` on stderr, then failure.
/// Not `eprintln!`: it panics when stderr (the role's log) cannot be written, e.g. on
/// a full disk, and the error would be lost in a panic.
pub fn failure(program: &str, e: &(dyn std::error::Error + 'static)) -> std::process::ExitCode {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "{}", failure_line(program, e));
    std::process::ExitCode::FAILURE
}

/// Writes `line` and a newline on stdout, every binary's report line: an error that
/// says so, not `println!`'s panic, when stdout is closed or full (`... | head`, a
/// full disk).
pub fn print_line(line: impl std::fmt::Display) -> std::io::Result<()> {
    use std::io::Write as _;
    writeln!(std::io::stdout(), "{line}")
        .map_err(|e| std::io::Error::new(e.kind(), format!("writing to stdout: {e}")))
}

/// The line [`failure`] prints.
fn failure_line(program: &str, e: &(dyn std::error::Error + 'static)) -> String {
    format!("{program}: error: {}", error_text(e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug)]
    struct Outer(std::io::Error);
    impl std::fmt::Display for Outer {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "/some/file: {}", self.0)
        }
    }
    impl std::error::Error for Outer {
        fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
            Some(&self.0)
        }
    }

    #[test]
    fn a_cause_already_in_the_message_is_not_repeated() {
        let io = || std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        assert_eq!(error_text(&Outer(io())), "/some/file: no such file");
        // A cause not in the message is appended, as anyhow's chain would.
        let e = anyhow::Error::new(io()).context("serving x");
        assert_eq!(error_text(&*e), "serving x: no such file");
        let e = anyhow::Error::new(Outer(io())).context("serving x");
        assert_eq!(error_text(&*e), "serving x: /some/file: no such file");
        assert_eq!(
            failure_line("darl-reward-server", &*e),
            "darl-reward-server: error: serving x: /some/file: no such file"
        );
    }
}
