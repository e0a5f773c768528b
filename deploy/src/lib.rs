//! The `darl` command's library: each subcommand is a module with a `run`-style entry
//! point that `main.rs` calls after parsing arguments.

/// `eprintln!` that cannot panic: a note to the user on stderr is dropped, not a
/// panic, when stderr is closed or full (`darl ... 2>&1 | head`, a full disk under a
/// campaign's log), so a long run never dies of its own progress notes.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// [`say!`] for text that brings its own line ends (a plan's table).
pub fn say_text(text: &str) {
    use std::io::Write as _;
    let _ = std::io::stderr().write_all(text.as_bytes());
}

pub mod bench;
pub mod campaign;
pub mod cli;
pub mod compare;
pub mod consistency;
pub mod demo;
pub mod demos;
pub mod dynamics_check;
pub mod eval;
pub mod expert;
pub mod fonts;
pub mod launch;
pub mod learn;
pub mod members;
pub mod netns;
pub mod npz;
pub mod plot;
pub mod policy;
pub mod policy_dependency;
pub mod ppo_health;
pub mod recorded;
pub mod render;
pub mod rollout;
pub mod transfer;

/// The commit this binary was built from (`unknown` outside a git checkout).
pub const COMMIT: &str = env!("DARL_COMMIT");

/// Writes `value` as pretty JSON to `path` (atomically: a reader never sees half a file).
pub fn write_json(path: &std::path::Path, value: &impl serde::Serialize) -> anyhow::Result<()> {
    use anyhow::Context;
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, serde_json::to_string_pretty(value)?)
        .with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}
