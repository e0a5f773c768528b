//! `darl-reward-server`: serves a frozen reward ensemble (same as `darl serve`).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    darl_protocol::logging::route_iceoryx2_logs_to_tracing();
    darl_reward_server::cli::main(darl_reward_server::cli::ServeArgs::parse())
}
