//! `darl-learner`: the learner process (normally started by `darl run`).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    darl_protocol::logging::init();
    darl_learner::cli::main(darl_learner::cli::LearnerArgs::parse())
}
