//! Every binary's logging: [`init`] (tracing to stderr, filtered by `RUST_LOG`), and
//! iceoryx2's own log lines routed through `tracing`.
//!
//! iceoryx2 logs to stderr by default, and some of its warnings print whole internal
//! structs (kilobytes per line) into the role logs. Here each line becomes a
//! `tracing` event one level down (its warnings are about its internals, not about
//! the run: debug), cut to a readable length, under the target `iceoryx2`, so
//! `RUST_LOG=iceoryx2=debug` shows them when wanted.

use iceoryx2_log::{Log, LogLevel};

/// Longest message kept, in bytes (the rest is dropped with a note).
pub const MAX_MESSAGE: usize = 300;

struct ToTracing;

impl Log for ToTracing {
    fn log(&self, level: LogLevel, origin: std::fmt::Arguments, msg: std::fmt::Arguments) {
        let text = shorten(&format!("{origin}: {msg}"));
        match level_for(level) {
            tracing::Level::TRACE => tracing::trace!(target: "iceoryx2", "{text}"),
            tracing::Level::DEBUG => tracing::debug!(target: "iceoryx2", "{text}"),
            tracing::Level::INFO => tracing::info!(target: "iceoryx2", "{text}"),
            tracing::Level::WARN => tracing::warn!(target: "iceoryx2", "{text}"),
            _ => tracing::error!(target: "iceoryx2", "{text}"),
        }
    }
}

static LOGGER: ToTracing = ToTracing;

/// A binary's logging, set up once at the start of `main`: `tracing` events to stderr
/// (the role's log), filtered by `RUST_LOG`, and iceoryx2's lines routed through it.
pub fn init() {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    route_iceoryx2_logs_to_tracing();
}

/// Installs the route; call once at the start of a process (later calls, and calls
/// after iceoryx2 logged something, keep whichever logger came first).
pub fn route_iceoryx2_logs_to_tracing() {
    iceoryx2_log::set_logger(&LOGGER);
}

/// The `tracing` level of an iceoryx2 level: one step less severe, as its warnings
/// and errors describe its own bookkeeping (a failed cleanup of a dead peer, say),
/// which the run's own errors already report when they matter.
pub fn level_for(level: LogLevel) -> tracing::Level {
    match level {
        LogLevel::Trace | LogLevel::Debug => tracing::Level::TRACE,
        LogLevel::Info | LogLevel::Warn => tracing::Level::DEBUG,
        LogLevel::Error => tracing::Level::WARN,
        LogLevel::Fatal => tracing::Level::ERROR,
    }
}

/// `s` cut to [`MAX_MESSAGE`] bytes at a character boundary.
pub fn shorten(s: &str) -> String {
    if s.len() <= MAX_MESSAGE {
        return s.to_string();
    }
    let mut end = MAX_MESSAGE;
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    format!("{} ... ({} bytes cut)", &s[..end], s.len() - end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_go_one_step_down_and_long_dumps_are_cut() {
        assert_eq!(level_for(LogLevel::Warn), tracing::Level::DEBUG);
        assert_eq!(level_for(LogLevel::Fatal), tracing::Level::ERROR);
        let dump = "é".repeat(400);
        let s = shorten(&dump);
        assert!(
            s.len() < MAX_MESSAGE + 40 && s.ends_with("bytes cut)"),
            "{s}"
        );
        assert_eq!(shorten("short"), "short");
    }
}
