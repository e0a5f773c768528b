//! The `darl` subcommands: each one's arguments (a clap `Args` struct or a
//! `Subcommand` enum) and what it runs, one module per subcommand. `main.rs` only
//! parses, sets up logging and dispatches.

// The doc comments below are clap's help text, where `<task>` and `<out>` are
// placeholders for the user, not HTML.
#![allow(rustdoc::invalid_html_tags)]

pub mod bench;
pub mod campaign;
pub mod compare;
pub mod demo;
pub mod demos;
pub mod dynamics_check;
pub mod ensemble;
pub mod eval_policy;
pub mod expert;
pub mod learn;
pub mod policy_dependency;
pub mod ppo_health;
pub mod render;
pub mod rollout;
pub mod run;
pub mod transfer;

/// Prints `v` as one line of JSON on stdout (the last line of every command).
pub fn print_json(v: &impl serde::Serialize) -> anyhow::Result<()> {
    Ok(darl_protocol::print_line(serde_json::to_string(v)?)?)
}

/// `label=path`.
pub fn parse_labelled(s: &str) -> Result<(String, std::path::PathBuf), String> {
    let (l, p) = s
        .split_once('=')
        .ok_or_else(|| format!("{s:?}: expected label=path"))?;
    Ok((l.to_string(), std::path::PathBuf::from(p)))
}

/// `run-folder:1,10,25`.
pub fn parse_data(s: &str) -> Result<(std::path::PathBuf, Vec<u64>), String> {
    let (run, rounds) = s
        .rsplit_once(':')
        .ok_or_else(|| format!("{s:?}: expected run-folder:round,round,..."))?;
    let rounds = rounds
        .split(',')
        .map(|r| {
            r.parse::<u64>()
                .map_err(|e| format!("{s:?}: round {r:?}: {e}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((std::path::PathBuf::from(run), rounds))
}
