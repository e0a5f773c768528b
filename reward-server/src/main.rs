//! `darl-reward-server`: serves a frozen reward ensemble (same as `darl serve`).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    darl_protocol::logging::init();
    darl_reward_server::cli::main(darl_reward_server::cli::ServeArgs::parse())
}
