//! `darl-actor`: one rollout actor process (normally started by `darl run`).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    darl_protocol::logging::route_iceoryx2_logs_to_tracing();
    darl_actor::cli::main(darl_actor::cli::ActorArgs::parse())
}
