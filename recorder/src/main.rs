//! `darl-recorder`: the recorder process (normally started by `darl run`).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    darl_protocol::logging::init();
    darl_recorder::cli::main(darl_recorder::cli::RecorderArgs::parse())
}
