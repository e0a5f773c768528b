//! `darl-actor`: one rollout actor process (normally started by `darl run`).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    darl_protocol::logging::init();
    darl_actor::cli::main(darl_actor::cli::ActorArgs::parse())
}
